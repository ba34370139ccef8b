#include "raster.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <ft2build.h>
#include FT_FREETYPE_H
#include <png.h>

namespace render {

double dot(Vec3 a, Vec3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(Vec3 a, Vec3 b)
{
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 normalized(Vec3 a)
{
    double n = std::sqrt(dot(a, a));
    return n > 0 ? a * (1.0 / n) : a;
}

Camera Camera::perspective(Vec3 eye, Vec3 target, double vfov_deg, int w, int h)
{
    Camera c;
    c.eye = eye;
    c.forward = normalized(target - eye);
    c.right = normalized(cross(c.forward, {0, 0, 1}));
    c.up = cross(c.right, c.forward);
    c.focal = 0.5 * h / std::tan(0.5 * vfov_deg * M_PI / 180.0);
    c.width = w;
    c.height = h;
    return c;
}

Camera Camera::top_down(Vec3 centre, double metres_wide, int w, int h)
{
    Camera c;
    c.ortho = true;
    c.centre = centre;
    c.eye = {centre[0], centre[1], 10.0};
    c.forward = {0, 0, -1};
    c.right = {1, 0, 0};
    c.up = {0, 1, 0};
    c.ortho_scale = w / metres_wide;
    c.width = w;
    c.height = h;
    return c;
}

bool Camera::project(Vec3 p, double &sx, double &sy, double &depth) const
{
    Vec3 d = p - eye;
    depth = dot(d, forward);
    if (ortho) {
        Vec3 q = p - centre;
        sx = 0.5 * width + dot(q, right) * ortho_scale;
        sy = 0.5 * height - dot(q, up) * ortho_scale;
    } else {
        if (!(depth >= 0.05))
            return false;
        sx = 0.5 * width + focal * dot(d, right) / depth;
        sy = 0.5 * height - focal * dot(d, up) / depth;
    }
    // A position far off screen (or NaN, from a corrupt but well-formed message)
    // is not drawn: pixel loops convert these to int.
    const double lim = 1e5;
    return std::fabs(sx) < lim && std::fabs(sy) < lim && std::isfinite(depth);
}

Image::Image(int w, int h) : w_(w), h_(h), rgb_(static_cast<size_t>(w) * h * 3), z_(static_cast<size_t>(w) * h) {}

void Image::clear(Rgb top, Rgb bottom)
{
    for (int y = 0; y < h_; ++y) {
        double t = h_ > 1 ? double(y) / (h_ - 1) : 0;
        Rgb c{uint8_t(top.r + (bottom.r - top.r) * t), uint8_t(top.g + (bottom.g - top.g) * t),
              uint8_t(top.b + (bottom.b - top.b) * t)};
        for (int x = 0; x < w_; ++x)
            set(x, y, c);
    }
    std::fill(z_.begin(), z_.end(), 1e30f);
}

Rgb Image::at(int x, int y) const
{
    const uint8_t *p = &rgb_[(static_cast<size_t>(y) * w_ + x) * 3];
    return {p[0], p[1], p[2]};
}

void Image::set(int x, int y, Rgb c)
{
    uint8_t *p = &rgb_[(static_cast<size_t>(y) * w_ + x) * 3];
    p[0] = c.r, p[1] = c.g, p[2] = c.b;
}

void Image::blend(int x, int y, Rgb c, double a)
{
    if (x < 0 || y < 0 || x >= w_ || y >= h_)
        return;
    Rgb o = at(x, y);
    set(x, y, {uint8_t(o.r + (c.r - o.r) * a), uint8_t(o.g + (c.g - o.g) * a), uint8_t(o.b + (c.b - o.b) * a)});
}

void Image::fill_rect(int x0, int y0, int x1, int y1, Rgb c, double alpha)
{
    for (int y = std::max(0, y0); y < std::min(h_, y1); ++y)
        for (int x = std::max(0, x0); x < std::min(w_, x1); ++x)
            blend(x, y, c, alpha);
}

Rgb shade(Rgb c, Vec3 n)
{
    static const Vec3 light = normalized({0.4, -0.5, 1.0});
    double k = 0.45 + 0.55 * std::max(0.0, dot(normalized(n), light));
    return {uint8_t(std::min(255.0, c.r * k)), uint8_t(std::min(255.0, c.g * k)), uint8_t(std::min(255.0, c.b * k))};
}

void Image::triangle(const Camera &cam, Vec3 a, Vec3 b, Vec3 c, Rgb colour)
{
    double x[3], y[3], z[3];
    const Vec3 *v[3] = {&a, &b, &c};
    for (int i = 0; i < 3; ++i)
        if (!cam.project(*v[i], x[i], y[i], z[i]))
            return;  // clipped whole: the cameras keep the cell in front of the eye
    double area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
    if (std::fabs(area) < 1e-12)
        return;
    int x0 = std::max(0, int(std::floor(std::min({x[0], x[1], x[2]}))));
    int x1 = std::min(w_ - 1, int(std::ceil(std::max({x[0], x[1], x[2]}))));
    int y0 = std::max(0, int(std::floor(std::min({y[0], y[1], y[2]}))));
    int y1 = std::min(h_ - 1, int(std::ceil(std::max({y[0], y[1], y[2]}))));
    // Perspective-correct depth: interpolate 1/z in screen space.
    double iz[3] = {1 / z[0], 1 / z[1], 1 / z[2]};
    if (cam.ortho)
        iz[0] = -z[0], iz[1] = -z[1], iz[2] = -z[2];
    for (int py = y0; py <= y1; ++py) {
        double sy = py + 0.5;
        for (int px = x0; px <= x1; ++px) {
            double sx = px + 0.5;
            double w0 = ((x[1] - sx) * (y[2] - sy) - (x[2] - sx) * (y[1] - sy)) / area;
            double w1 = ((x[2] - sx) * (y[0] - sy) - (x[0] - sx) * (y[2] - sy)) / area;
            double w2 = 1 - w0 - w1;
            if (w0 < 0 || w1 < 0 || w2 < 0)
                continue;
            double q = w0 * iz[0] + w1 * iz[1] + w2 * iz[2];
            float depth = float(cam.ortho ? -q : 1 / q);
            size_t k = static_cast<size_t>(py) * w_ + px;
            if (depth < z_[k]) {
                z_[k] = depth;
                set(px, py, colour);
            }
        }
    }
}

void Image::sphere(const Camera &cam, Vec3 centre, double radius, Rgb colour, Rgb ring, double ring_px)
{
    double cx, cy, cz;
    if (!cam.project(centre, cx, cy, cz))
        return;
    double rpx = cam.ortho ? radius * cam.ortho_scale : cam.focal * radius / cz;
    if (!(rpx > 0.01 && rpx < 1e4))
        return;
    double outer = rpx + ring_px;
    int x0 = std::max(0, int(cx - outer - 1)), x1 = std::min(w_ - 1, int(cx + outer + 1));
    int y0 = std::max(0, int(cy - outer - 1)), y1 = std::min(h_ - 1, int(cy + outer + 1));
    for (int py = y0; py <= y1; ++py)
        for (int px = x0; px <= x1; ++px) {
            double dx = (px + 0.5 - cx) / rpx, dy = (py + 0.5 - cy) / rpx;
            double d2 = dx * dx + dy * dy;
            double dist = std::sqrt(d2) * rpx;
            if (dist > outer)
                continue;
            size_t k = static_cast<size_t>(py) * w_ + px;
            bool in_ring = dist > rpx;
            double nz = in_ring ? 0 : std::sqrt(1 - d2);
            float depth = float(cz - radius * nz);
            if (depth >= z_[k])
                continue;
            z_[k] = depth;
            if (in_ring) {
                set(px, py, ring);
                continue;
            }
            // Normal in world coordinates from the screen offset (y down on screen).
            Vec3 n = cam.right * dx + cam.up * (-dy) + cam.forward * (-nz);
            set(px, py, shade(colour, n));
        }
}

void Image::box(const Camera &cam, Vec3 c, Vec3 ax, Vec3 ay, Vec3 az, Rgb colour)
{
    const Vec3 axes[3] = {ax, ay, az};
    for (int i = 0; i < 3; ++i)
        for (int s = -1; s <= 1; s += 2) {
            Vec3 n = axes[i] * s, u = axes[(i + 1) % 3], v = axes[(i + 2) % 3];
            Vec3 fc = c + n;
            // Back faces are hidden by the depth test; skipping them halves the work.
            Vec3 to_eye = cam.ortho ? cam.forward * -1.0 : cam.eye - fc;
            if (dot(n, to_eye) <= 0)
                continue;
            Rgb col = shade(colour, n);
            Vec3 p0 = fc - u - v, p1 = fc + u - v, p2 = fc + u + v, p3 = fc - u + v;
            triangle(cam, p0, p1, p2, col);
            triangle(cam, p0, p2, p3, col);
        }
}

void Image::beam(const Camera &cam, Vec3 a, Vec3 b, double hw, Rgb colour)
{
    Vec3 d = b - a;
    Vec3 axis = normalized(d);
    Vec3 side = std::fabs(axis[2]) < 0.9 ? normalized(cross(axis, {0, 0, 1})) : Vec3{1, 0, 0};
    Vec3 up = cross(side, axis);
    box(cam, (a + b) * 0.5, d * 0.5, side * hw, up * hw, colour);
}

Font::~Font() = default;

bool Font::load(const std::string &path, int pixel_height, std::string &err)
{
    FT_Library lib;
    if (FT_Init_FreeType(&lib)) {
        err = "FreeType cannot start";
        return false;
    }
    FT_Face face;
    if (FT_New_Face(lib, path.c_str(), 0, &face)) {
        FT_Done_FreeType(lib);
        err = "cannot load font " + path + " (apt-get install fonts-dejavu-core, or give --font FILE)";
        return false;
    }
    FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(pixel_height));
    ascent_ = int(face->size->metrics.ascender >> 6);
    line_ = int(face->size->metrics.height >> 6);
    for (int ch = 32; ch < 127; ++ch) {
        if (FT_Load_Char(face, static_cast<FT_ULong>(ch), FT_LOAD_RENDER))
            continue;
        const FT_GlyphSlot g = face->glyph;
        Glyph &gl = glyphs_[ch];
        gl.w = int(g->bitmap.width);
        gl.h = int(g->bitmap.rows);
        gl.left = g->bitmap_left;
        gl.top = g->bitmap_top;
        gl.advance = int(g->advance.x >> 6);
        gl.alpha.resize(static_cast<size_t>(gl.w) * gl.h);
        for (int y = 0; y < gl.h; ++y)
            std::memcpy(&gl.alpha[static_cast<size_t>(y) * gl.w], g->bitmap.buffer + y * g->bitmap.pitch,
                        static_cast<size_t>(gl.w));
    }
    FT_Done_Face(face);
    FT_Done_FreeType(lib);
    loaded_ = true;
    return true;
}

int Font::draw(Image &img, int x, int y, const std::string &text, Rgb colour) const
{
    int pen = x;
    for (unsigned char ch : text) {
        if (ch >= 128)
            ch = '?';
        const Glyph &g = glyphs_[ch];
        for (int gy = 0; gy < g.h; ++gy)
            for (int gx = 0; gx < g.w; ++gx) {
                uint8_t a = g.alpha[static_cast<size_t>(gy) * g.w + gx];
                if (a)
                    img.blend(pen + g.left + gx, y + ascent_ - g.top + gy, colour, a / 255.0);
            }
        pen += g.advance;
    }
    return pen - x;
}

bool write_png(const std::string &path, const Image &img, std::string &err)
{
    FILE *f = std::fopen(path.c_str(), "wb");
    if (!f) {
        err = "cannot create " + path + ": " + std::strerror(errno);
        return false;
    }
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        std::fclose(f);
        err = "libpng failed writing " + path;
        return false;
    }
    png_init_io(png, f);
    // Fast zlib level: frames are many and mostly flat colour.
    png_set_compression_level(png, 3);
    png_set_IHDR(png, info, static_cast<png_uint_32>(img.width()), static_cast<png_uint_32>(img.height()), 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < img.height(); ++y)
        png_write_row(png, const_cast<png_bytep>(img.rgb() + static_cast<size_t>(y) * img.width() * 3));
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    if (std::fclose(f) != 0) {
        err = "writing " + path + " failed";
        return false;
    }
    return true;
}

}  // namespace render
