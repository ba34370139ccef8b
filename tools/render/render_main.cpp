// memtirl-render: draws the work cell from a recorded LCM log (launch.sh
// --log-world records WORLD_STATE into memtirl.lcmlog) as PNG frames and one
// video per episode (simulator run), a still at one time, or the latest
// workspace map as a PNG. Every event passes the bus auth layer and the
// generated wire check before it is decoded, as in a live receiver. The log is
// read once, front to back, holding only the current state: memory does not
// grow with the log.
#include <getopt.h>
#include <lcm/eventlog.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "memtirl/bus_auth.h"
#include "memtirl/proc/exit.h"
#include "memtirl/wire_check.h"
#include "scene.hpp"

using namespace render;

namespace {

struct Options {
    std::string log, out = "render", camera = "perspective", video = "mp4", font, at_output, map_png;
    std::string key_file;
    int width = 640, height = 480, episode = 0;
    double fps = 10, at = -1, max_seconds = 0;
    bool frames = false, voxels = true, no_auth = false;
};

void usage(FILE *f)
{
    std::fprintf(f,
        "Usage: memtirl-render [options] LOGFILE\n"
        "Draws the work cell of a recorded log (needs WORLD_STATE: record with launch.sh --log-world):\n"
        "belt, onions (fill = true quality from GROUND_TRUTH/BATCH_RESULT: dark red blemished, gold good,\n"
        "grey not yet known; ring = the camera's prediction: red blemished, green unblemished, thin black\n"
        "unknown), bin, the arm's links (reconstructed from the gripper position with the documented link\n"
        "lengths, elbow up) and palm, the latest WORKSPACE_OCTOMAP voxels (small cyan cubes), and per frame\n"
        "the macro-action (ARM_COMMAND/ARM_RESULT), the MDP state and the TP/FP/FN/TN of ended batches.\n"
        "An episode is one simulator run (run_id); frames are at --fps per simulated second.\n"
        "  --out DIR          episode videos DIR/episode-K.mp4 (or .gif) [render]\n"
        "  --video mp4|gif|none  video format, encoded by ffmpeg (apt-get install ffmpeg) [mp4]\n"
        "  --frames           also write DIR/episode-K/frame-NNNNN.png\n"
        "  --episode K        only the K-th run of the log (1-based); 0 = all [0]\n"
        "  --max-seconds S    only the first S simulated seconds of each episode; 0 = all [0]\n"
        "  --at TIME          one still at simulated time TIME (s) of the episode (first if none given)\n"
        "  --output FILE      the still's PNG file [DIR/still.png]\n"
        "  --octomap-png FILE the latest workspace map alone (voxels coloured by height) as PNG\n"
        "  --camera top|perspective  top: orthographic from above, image centre (0, -0.25), 1.6 m wide,\n"
        "                     +x right, +y up; perspective: from (1.15, -1.75, 1.75) at (-0.05, -0.25, 0.85),\n"
        "                     42 degrees vertical field of view [perspective]\n"
        "  --size WxH         image size [640x480]\n"
        "  --fps N            frames per simulated second [10]\n"
        "  --no-voxels        do not draw the map in the cell frames\n"
        "  --font FILE        TrueType font [/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf]\n"
        "  --key-file FILE    the run's bus key (default $MEMTIRL_KEY_FILE); --no-auth strips trailers unchecked\n"
        "Exit codes: 0 done; 1 nothing to draw (no WORLD_STATE in the episode, no map for --octomap-png, or\n"
        "--at beyond the episode); 64 bad command line; 65 a refused event (named with its event number);\n"
        "66 the log cannot be opened; 70 ffmpeg failed; 73 an output cannot be created; 78 no bus key.\n"
        "%s\n", MT_EXIT_SEE_README);
}

int parse(int argc, char **argv, Options &o)
{
    enum { OUT = 1000, VIDEO, FRAMES, EPISODE, MAXS, AT, OUTPUT, MAP, CAMERA, SIZE, FPS, NOVOX, FONT, KEY, NOAUTH, HELP };
    static const struct option opts[] = {
        {"out", required_argument, nullptr, OUT}, {"video", required_argument, nullptr, VIDEO},
        {"frames", no_argument, nullptr, FRAMES}, {"episode", required_argument, nullptr, EPISODE},
        {"max-seconds", required_argument, nullptr, MAXS}, {"at", required_argument, nullptr, AT},
        {"output", required_argument, nullptr, OUTPUT}, {"octomap-png", required_argument, nullptr, MAP},
        {"camera", required_argument, nullptr, CAMERA}, {"size", required_argument, nullptr, SIZE},
        {"fps", required_argument, nullptr, FPS}, {"no-voxels", no_argument, nullptr, NOVOX},
        {"font", required_argument, nullptr, FONT}, {"key-file", required_argument, nullptr, KEY},
        {"no-auth", no_argument, nullptr, NOAUTH}, {"help", no_argument, nullptr, HELP},
        {nullptr, 0, nullptr, 0}};
    auto number = [](const char *opt, const char *s, double lo, double hi, double &v) {
        char *end;
        errno = 0;
        v = std::strtod(s, &end);
        if (errno || end == s || *end || !(v >= lo && v <= hi)) {
            std::fprintf(stderr, "memtirl-render: %s '%s': not a number in [%g, %g]\n", opt, s, lo, hi);
            return false;
        }
        return true;
    };
    int c;
    double v;
    while ((c = getopt_long(argc, argv, "h", opts, nullptr)) != -1) {
        switch (c) {
        case OUT: o.out = optarg; break;
        case VIDEO: o.video = optarg; break;
        case FRAMES: o.frames = true; break;
        case EPISODE: if (!number("--episode", optarg, 0, 1e9, v)) return MT_EXIT_USAGE; o.episode = int(v); break;
        case MAXS: if (!number("--max-seconds", optarg, 0, 1e9, o.max_seconds)) return MT_EXIT_USAGE; break;
        case AT: if (!number("--at", optarg, 0, 1e9, o.at)) return MT_EXIT_USAGE; break;
        case OUTPUT: o.at_output = optarg; break;
        case MAP: o.map_png = optarg; break;
        case CAMERA: o.camera = optarg; break;
        case SIZE:
            if (std::sscanf(optarg, "%dx%d", &o.width, &o.height) != 2 || o.width < 64 || o.height < 64 ||
                o.width > 8192 || o.height > 8192 || o.width % 2 || o.height % 2) {
                std::fprintf(stderr, "memtirl-render: --size '%s': want WxH, even, 64..8192\n", optarg);
                return MT_EXIT_USAGE;
            }
            break;
        case FPS: if (!number("--fps", optarg, 0.1, 1000, o.fps)) return MT_EXIT_USAGE; break;
        case NOVOX: o.voxels = false; break;
        case FONT: o.font = optarg; break;
        case KEY: o.key_file = optarg; break;
        case NOAUTH: o.no_auth = true; break;
        case HELP: case 'h': usage(stdout); std::exit(MT_EXIT_OK);
        default: usage(stderr); return MT_EXIT_USAGE;
        }
    }
    if (optind != argc - 1) {
        usage(stderr);
        return MT_EXIT_USAGE;
    }
    if (o.video != "mp4" && o.video != "gif" && o.video != "none") {
        std::fprintf(stderr, "memtirl-render: --video '%s': want mp4, gif or none\n", o.video.c_str());
        return MT_EXIT_USAGE;
    }
    o.log = argv[optind];
    return MT_EXIT_OK;
}

// One episode's output: PNG frames and/or a video through an ffmpeg pipe.
struct Sink {
    FILE *ffmpeg = nullptr;
    std::string dir;
    long frames = 0;
    ~Sink() { close(); }
    int close()
    {
        int rc = 0;
        if (ffmpeg)
            rc = pclose(ffmpeg);
        ffmpeg = nullptr;
        return rc;
    }
};

int open_sink(const Options &o, int episode, Sink &s)
{
    if (mkdir(o.out.c_str(), 0777) != 0 && errno != EEXIST) {
        std::fprintf(stderr, "memtirl-render: cannot create %s: %s\n", o.out.c_str(), std::strerror(errno));
        return MT_EXIT_CANTCREAT;
    }
    s.frames = 0;
    s.dir.clear();
    std::string base = o.out + "/episode-" + std::to_string(episode);
    if (o.frames) {
        s.dir = base;
        if (mkdir(s.dir.c_str(), 0777) != 0 && errno != EEXIST) {
            std::fprintf(stderr, "memtirl-render: cannot create %s: %s\n", s.dir.c_str(), std::strerror(errno));
            return MT_EXIT_CANTCREAT;
        }
    }
    if (o.video == "none")
        return MT_EXIT_OK;
    // popen succeeds without ffmpeg (the shell reports 127 at the end): look first.
    if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0) {
        std::fprintf(stderr, "memtirl-render: ffmpeg not found for --video %s: apt-get install ffmpeg "
                             "(or run tools/install-deps.sh), or use --video none --frames\n", o.video.c_str());
        return MT_EXIT_SOFTWARE;
    }
    char cmd[1024];
    // The GIF palette is computed from the stream itself (palettegen/paletteuse) so colours stay true.
    const char *enc = o.video == "mp4" ? "-c:v libx264 -preset veryfast -crf 23 -pix_fmt yuv420p"
                                       : "-vf \"split[a][b];[a]palettegen=max_colors=128[p];[b][p]paletteuse\"";
    std::snprintf(cmd, sizeof cmd,
                  "ffmpeg -nostdin -loglevel error -y -f rawvideo -pix_fmt rgb24 -s %dx%d -r %g -i - %s '%s.%s'",
                  o.width, o.height, o.fps, enc, base.c_str(), o.video.c_str());
    s.ffmpeg = popen(cmd, "w");
    if (!s.ffmpeg) {
        std::fprintf(stderr, "memtirl-render: cannot start ffmpeg (apt-get install ffmpeg): %s\n", std::strerror(errno));
        return MT_EXIT_SOFTWARE;
    }
    return MT_EXIT_OK;
}

int emit(const Options &o, Sink &s, const Image &img)
{
    if (o.frames) {
        char name[64];
        std::snprintf(name, sizeof name, "/frame-%05ld.png", s.frames);
        std::string err;
        if (!write_png(s.dir + name, img, err)) {
            std::fprintf(stderr, "memtirl-render: %s\n", err.c_str());
            return MT_EXIT_CANTCREAT;
        }
    }
    if (s.ffmpeg && std::fwrite(img.rgb(), 3, size_t(img.width()) * img.height(), s.ffmpeg) !=
                        size_t(img.width()) * img.height()) {
        std::fprintf(stderr, "memtirl-render: ffmpeg stopped reading frames\n");
        return MT_EXIT_SOFTWARE;
    }
    ++s.frames;
    return MT_EXIT_OK;
}

}  // namespace

int run(const Options &o);

int main(int argc, char **argv)
{
    Options o;
    int rc = parse(argc, argv, o);
    if (rc != MT_EXIT_OK)
        return rc;
    return run(o);
}

namespace {

struct Run {
    const Options &o;
    Camera cam;
    Font font;
    CellState st;
    Image img;
    DrawOptions draw;
    Sink sink;
    int episode = 0;
    bool selected = false, still_done = false;
    int64_t t0 = 0, next_t = 0, dt = 100000;
    long total_frames = 0;
    explicit Run(const Options &opt) : o(opt), img(opt.width, opt.height) {}

    bool in_window(int64_t t) const { return o.max_seconds <= 0 || t - t0 <= int64_t(o.max_seconds * 1e6); }

    int frame()
    {
        draw_cell(img, cam, font, st, draw);
        ++total_frames;
        return emit(o, sink, img);
    }

    int finish_episode()
    {
        if (!selected || o.at >= 0)
            return MT_EXIT_OK;
        if (st.have_world && next_t <= st.world.sim_utime && in_window(next_t)) {
            int rc = frame();
            if (rc != MT_EXIT_OK)
                return rc;
        }
        long n = sink.frames;
        if (sink.close() != 0) {
            std::fprintf(stderr, "memtirl-render: ffmpeg failed on episode %d\n", episode);
            return MT_EXIT_SOFTWARE;
        }
        std::printf("memtirl-render: episode %d (run %lld): %ld frames, %.1f simulated s -> %s/episode-%d%s%s\n",
                    episode, static_cast<long long>(st.run_id), n, n / o.fps, o.out.c_str(), episode,
                    o.video == "none" ? "" : ".", o.video == "none" ? "/" : o.video.c_str());
        return MT_EXIT_OK;
    }

    int still()
    {
        std::string path = o.at_output.empty() ? o.out + "/still.png" : o.at_output;
        if (o.at_output.empty() && mkdir(o.out.c_str(), 0777) != 0 && errno != EEXIST) {
            std::fprintf(stderr, "memtirl-render: cannot create %s\n", o.out.c_str());
            return MT_EXIT_CANTCREAT;
        }
        draw_cell(img, cam, font, st, draw);
        std::string err;
        if (!write_png(path, img, err)) {
            std::fprintf(stderr, "memtirl-render: %s\n", err.c_str());
            return MT_EXIT_CANTCREAT;
        }
        still_done = true;
        std::printf("memtirl-render: episode %d at %.2f s (state of %.3f s) -> %s\n", episode, o.at,
                    st.world.sim_utime * 1e-6, path.c_str());
        return MT_EXIT_OK;
    }

    // A world state arrives: frames due before it show the state held so far.
    int world(const memtirl::world_state_t &w)
    {
        if (!st.have_world || w.run_id != st.run_id) {
            int rc = finish_episode();
            if (rc != MT_EXIT_OK)
                return rc;
            ++episode;
            selected = o.episode == 0 ? (o.at < 0 || episode == 1) : episode == o.episode;
            t0 = next_t = w.sim_utime;
            if (selected && o.at < 0 && (rc = open_sink(o, episode, sink)) != MT_EXIT_OK)
                return rc;
        } else if (selected && o.at >= 0 && !still_done && w.sim_utime > int64_t(o.at * 1e6) &&
                   st.world.sim_utime <= int64_t(o.at * 1e6)) {
            int rc = still();
            if (rc != MT_EXIT_OK)
                return rc;
        } else if (selected && o.at < 0) {
            // A jump of over an hour of simulated time is not filled with frames (a
            // corrupt or foreign time base would otherwise mean unbounded work).
            if (double(w.sim_utime) - double(next_t) > 3.6e9 || next_t > INT64_MAX - 2 * dt) {
                std::fprintf(stderr, "memtirl-render: episode %d: simulated time jumps to %.3f s; no frames between\n",
                             episode, w.sim_utime * 1e-6);
                next_t = w.sim_utime;
            }
            while (next_t <= w.sim_utime && in_window(next_t) && next_t <= INT64_MAX - 2 * dt) {
                int rc = frame();
                if (rc != MT_EXIT_OK)
                    return rc;
                next_t += dt;
            }
        }
        st.set_world(w);
        return MT_EXIT_OK;
    }
};

int event(Run &r, memtirl_bus_auth_t *auth, const lcm_eventlog_event_t *ev)
{
    size_t len = size_t(ev->datalen);
    const uint8_t *data = static_cast<const uint8_t *>(ev->data);
    memtirl_auth_result_t ar = memtirl_bus_auth_check_recorded(auth, ev->channel, data, len, &len);
    const memtirl_wire_type_t *t = nullptr;
    if (ar == MEMTIRL_AUTH_OK && len >= 8) {
        uint64_t fp = 0;
        for (int k = 0; k < 8; ++k)
            fp = (fp << 8) | data[k];
        t = memtirl_wire_type_by_fingerprint(int64_t(fp));
    }
    memtirl_wire_error_t err{};
    const char *why = ar != MEMTIRL_AUTH_OK ? memtirl_auth_result_name(ar)
                      : !t                  ? "no memtirl type has its fingerprint"
                      : t->check(data, len, &err) != MEMTIRL_WIRE_OK ? err.message
                                                                     : nullptr;
    if (why) {
        std::fprintf(stderr, "memtirl-render: %s: event %lld (%s) refused: %s\n", r.o.log.c_str(),
                     static_cast<long long>(ev->eventnum), ev->channel, why);
        return MT_EXIT_DATAERR;
    }
    std::string derr;
    if (std::strcmp(t->name, "memtirl.world_state_t") == 0) {
        memtirl::world_state_t w;
        if (w.decode(data, 0, int(len)) < 0) {
            std::fprintf(stderr, "memtirl-render: event %lld: decoder refused a checked world state\n",
                         static_cast<long long>(ev->eventnum));
            return MT_EXIT_SOFTWARE;
        }
        return r.world(w);
    }
    if (!r.st.apply(t->name, data, len, derr)) {
        std::fprintf(stderr, "memtirl-render: event %lld: %s\n", static_cast<long long>(ev->eventnum), derr.c_str());
        return MT_EXIT_SOFTWARE;
    }
    return MT_EXIT_OK;
}

}  // namespace

int run(const Options &o)
{
    Run r(o);
    bool ok;
    r.cam = camera_by_name(o.camera, o.width, o.height, ok);
    if (!ok) {
        std::fprintf(stderr, "memtirl-render: --camera '%s': want top or perspective\n", o.camera.c_str());
        return MT_EXIT_USAGE;
    }
    r.dt = int64_t(std::llround(1e6 / o.fps));
    r.draw.voxels = o.voxels;
    std::string err;
    int fsize = std::max(11, o.height / 34);
    if (!r.font.load(o.font.empty() ? "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf" : o.font, fsize, err)) {
        std::fprintf(stderr, "memtirl-render: %s\n", err.c_str());
        return MT_EXIT_NOINPUT;
    }
    char berr[512];
    std::unique_ptr<memtirl_bus_auth_t, void (*)(memtirl_bus_auth_t *)> auth(
        memtirl_bus_auth_from_options(o.key_file.empty() ? nullptr : o.key_file.c_str(), o.no_auth, berr, sizeof berr),
        memtirl_bus_auth_destroy);
    if (!auth) {
        std::fprintf(stderr, "memtirl-render: %s\n", berr);
        return MT_EXIT_CONFIG;
    }
    lcm_eventlog_t *log = lcm_eventlog_create(o.log.c_str(), "r");
    if (!log) {
        std::fprintf(stderr, "memtirl-render: cannot open %s\n", o.log.c_str());
        return MT_EXIT_NOINPUT;
    }
    int rc = MT_EXIT_OK;
    lcm_eventlog_event_t *ev;
    while (rc == MT_EXIT_OK && !r.still_done && (ev = lcm_eventlog_read_next_event(log)) != nullptr) {
        if (std::strcmp(ev->channel, "LCM_SELF_TEST") != 0)
            rc = event(r, auth.get(), ev);
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    if (rc != MT_EXIT_OK)
        return rc;
    // The last state of the log stands for a still asked at or after its time.
    if (o.at >= 0 && !r.still_done && r.selected && r.st.have_world &&
        r.st.world.sim_utime + r.dt >= int64_t(o.at * 1e6) && (rc = r.still()) != MT_EXIT_OK)
        return rc;
    if ((rc = r.finish_episode()) != MT_EXIT_OK)
        return rc;
    if (!o.map_png.empty()) {
        if (r.st.voxels.empty()) {
            std::fprintf(stderr, "memtirl-render: %s holds no readable WORKSPACE_OCTOMAP\n", o.log.c_str());
            return MT_EXIT_NEGATIVE;
        }
        draw_map(r.img, r.cam, r.font, r.st);
        if (!write_png(o.map_png, r.img, err)) {
            std::fprintf(stderr, "memtirl-render: %s\n", err.c_str());
            return MT_EXIT_CANTCREAT;
        }
        std::printf("memtirl-render: map seq %lld, %zu voxels -> %s\n", static_cast<long long>(r.st.map_seq),
                    r.st.voxels.size(), o.map_png.c_str());
    }
    if (r.episode == 0 && o.map_png.empty()) {
        std::fprintf(stderr, "memtirl-render: %s holds no WORLD_STATE (record it with launch.sh --log-world)\n",
                     o.log.c_str());
        return MT_EXIT_NEGATIVE;
    }
    if (o.at >= 0 && !r.still_done && o.map_png.empty()) {
        std::fprintf(stderr, "memtirl-render: --at %.2f: the episode has no state at that time\n", o.at);
        return MT_EXIT_NEGATIVE;
    }
    return MT_EXIT_OK;
}
