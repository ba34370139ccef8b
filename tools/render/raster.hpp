// A small software rasterizer for memtirl-render: depth-buffered flat-shaded
// triangles, shaded sphere impostors and FreeType text into an RGB image. Own
// code rather than OSMesa/EGL so rendering needs no GL driver, no display and
// no GPU, and gives the same pixels on every machine (the tests check pixels).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace render {

using Vec3 = std::array<double, 3>;
struct Rgb {
    uint8_t r, g, b;
};

inline Vec3 operator+(Vec3 a, Vec3 b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 operator*(Vec3 a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(Vec3 a, Vec3 b);
Vec3 cross(Vec3 a, Vec3 b);
Vec3 normalized(Vec3 a);

// A pinhole (perspective) or orthographic camera looking from eye at target, z up.
struct Camera {
    Vec3 eye{}, forward{}, right{}, up{};
    bool ortho = false;
    double focal = 1.0;      // perspective: pixels per unit of tan(angle)
    double ortho_scale = 1;  // orthographic: pixels per metre
    int width = 0, height = 0;
    Vec3 centre{};           // orthographic: world point at the image centre

    static Camera perspective(Vec3 eye, Vec3 target, double vfov_deg, int w, int h);
    // Looking straight down (-z) at centre; +x to the right, +y up in the image.
    static Camera top_down(Vec3 centre, double metres_wide, int w, int h);
    // Screen position (x right, y down, pixels) and view depth; false behind the eye.
    bool project(Vec3 p, double &sx, double &sy, double &depth) const;
};

class Image {
public:
    Image(int w, int h);
    int width() const { return w_; }
    int height() const { return h_; }
    void clear(Rgb top, Rgb bottom);
    const uint8_t *rgb() const { return rgb_.data(); }
    Rgb at(int x, int y) const;
    void set(int x, int y, Rgb c);
    void blend(int x, int y, Rgb c, double alpha);

    // Flat triangle, colour already shaded; depth-tested.
    void triangle(const Camera &cam, Vec3 a, Vec3 b, Vec3 c, Rgb colour);
    // A shaded sphere; ring (if ring_px > 0) drawn around its silhouette.
    void sphere(const Camera &cam, Vec3 centre, double radius, Rgb colour, Rgb ring, double ring_px);
    // An oriented box: centre, three half-axis vectors; faces shaded by a fixed light.
    void box(const Camera &cam, Vec3 c, Vec3 ax, Vec3 ay, Vec3 az, Rgb colour);
    // A square-section beam from a to b, half width hw.
    void beam(const Camera &cam, Vec3 a, Vec3 b, double hw, Rgb colour);
    void fill_rect(int x0, int y0, int x1, int y1, Rgb c, double alpha);

private:
    int w_, h_;
    std::vector<uint8_t> rgb_;
    std::vector<float> z_;
};

Rgb shade(Rgb c, Vec3 normal);

// Text through FreeType from a TrueType file; ASCII only.
class Font {
public:
    Font() = default;
    ~Font();
    Font(const Font &) = delete;
    Font &operator=(const Font &) = delete;
    // False with err filled when the font cannot be loaded.
    bool load(const std::string &path, int pixel_height, std::string &err);
    // Draws text with its top-left at (x, y); returns the advance in pixels.
    int draw(Image &img, int x, int y, const std::string &text, Rgb colour) const;
    int line_height() const { return line_; }

private:
    struct Glyph {
        int w = 0, h = 0, left = 0, top = 0, advance = 0;
        std::vector<uint8_t> alpha;
    };
    std::array<Glyph, 128> glyphs_{};
    int line_ = 0, ascent_ = 0;
    bool loaded_ = false;
};

// Writes an RGB PNG; false with err on failure.
bool write_png(const std::string &path, const Image &img, std::string &err);

}  // namespace render
