#include "scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include <octomap/OcTree.h>

#include "memtirl/arm_command_t.hpp"
#include "memtirl/arm_result_t.hpp"
#include "memtirl/batch_result_t.hpp"
#include "memtirl/ground_truth_t.hpp"
#include "memtirl/onion_t.hpp"
#include "memtirl/workspace_octomap_t.hpp"

namespace render {
namespace {

// docs/simulator.md "The world".
constexpr double kBeltTop = 0.80, kBeltHx = 0.6, kBeltHy = 0.2;
constexpr double kOnionR = 0.035;
constexpr double kBinX = -0.35, kBinY = -0.45, kBinHx = 0.12, kBinHy = 0.10, kBinFloor = 0.56, kBinTop = 0.75;
const Vec3 kBase{0, -0.55, 0.80};
constexpr double kShoulderUp = 0.30, kUpper = 0.45, kFore = 0.45, kWristPalm = 0.12;
constexpr double kPalmHx = 0.05, kPalmHy = 0.12, kPalmHz = 0.01;

const Rgb kBelt{70, 72, 80}, kBinCol{90, 110, 150}, kBinWall{40, 55, 90}, kArm{200, 120, 40}, kPalm{240, 240, 250};
const Rgb kBlemished{165, 55, 40}, kGood{225, 190, 70}, kUnknownTruth{150, 150, 150};
const Rgb kPredBlem{235, 30, 30}, kPredGood{30, 210, 60}, kPredNone{30, 30, 30};

template <class T>
bool decode(const uint8_t *data, size_t len, T &out, std::string &err)
{
    if (out.decode(data, 0, static_cast<int>(len)) < 0) {
        err = "decoder refused a checked " + std::string(T::getTypeName());
        return false;
    }
    return true;
}

std::string location_name(int l)
{
    static const char *n[] = {"on conveyor", "in front", "in bin", "held home", "placed", "gone"};
    return l >= 0 && l < 6 ? n[l] : "?";
}
std::string prediction_name(int p)
{
    static const char *n[] = {"blemished", "unblemished", "unknown"};
    return p >= 0 && p < 3 ? n[p] : "?";
}
std::string gripper_name(int g)
{
    static const char *n[] = {"conveyor", "in front", "bin", "home"};
    return g >= 0 && g < 4 ? n[g] : "?";
}
std::string list_name(int l)
{
    static const char *n[] = {"empty", "not empty", "unavailable"};
    return l >= 0 && l < 3 ? n[l] : "?";
}

void load_map(CellState &s, const memtirl::workspace_octomap_t &m)
{
    std::string bytes(m.data.begin(), m.data.end());
    std::istringstream ss(bytes);
    octomap::OcTree tree(m.resolution > 0 ? m.resolution : 0.01);
    // octomap announces every read on std::cerr; a frame loop does not want that line per map.
    std::ostringstream quiet;
    std::streambuf *saved = std::cerr.rdbuf(quiet.rdbuf());
    bool ok = m.num_bytes > 0 && tree.readBinary(ss);
    std::cerr.rdbuf(saved);
    if (!ok)
        return;  // not an OcTree: the previous map stays (memtirl-octomap-save drops it too)
    s.voxels.clear();
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
        if (tree.isNodeOccupied(*it))
            s.voxels.push_back({{it.getX(), it.getY(), it.getZ()}, 0.5 * it.getSize()});
    s.map_seq = m.seq;
}

}  // namespace

const char *action_name(int a)
{
    static const char *n[] = {"InspectAfterPicking", "InspectWithoutPicking", "Pick", "PlaceOnConveyor",
                              "PlaceInBin", "ClaimNewOnion", "ClaimNextInList"};
    return a >= 0 && a < 7 ? n[a] : "none";
}

void CellState::reset_run(int64_t run)
{
    run_id = run;
    tp = fp = fn = tn = batches = 0;
    last_action = last_target = last_status = -1;
    last_command_id = -1;
}

void CellState::set_world(const memtirl::world_state_t &w)
{
    if (!have_world || w.run_id != run_id)
        reset_run(w.run_id);
    world = w;
    have_world = true;
}

bool CellState::apply(const std::string &type, const uint8_t *data, size_t len, std::string &err)
{
    if (type == "memtirl.world_state_t") {
        memtirl::world_state_t w;
        if (!decode(data, len, w, err))
            return false;
        set_world(w);
    } else if (type == "memtirl.ground_truth_t") {
        memtirl::ground_truth_t g;
        if (!decode(data, len, g, err))
            return false;
        for (int i = 0; i < g.num_onions; ++i)
            truth[g.onion_id[i]] = g.blemished[i] ? 1 : 0;
    } else if (type == "memtirl.batch_result_t") {
        memtirl::batch_result_t b;
        if (!decode(data, len, b, err))
            return false;
        ++batches;
        for (int i = 0; i < b.num_onions; ++i) {
            bool binned = b.final_location[i] == memtirl::onion_t::LOCATION_IN_BIN;
            truth[b.onion_id[i]] = b.blemished[i] ? 1 : 0;
            (b.blemished[i] ? (binned ? tp : fn) : (binned ? fp : tn))++;
        }
    } else if (type == "memtirl.arm_command_t") {
        memtirl::arm_command_t c;
        if (!decode(data, len, c, err))
            return false;
        last_action = c.action;
        last_target = c.target_onion;
        last_command_id = c.command_id;
        last_status = -1;
    } else if (type == "memtirl.arm_result_t") {
        memtirl::arm_result_t r;
        if (!decode(data, len, r, err))
            return false;
        if (r.command_id == last_command_id || last_command_id < 0) {
            last_action = r.action;
            last_target = r.target_onion;
            last_status = r.status;
        }
    } else if (type == "memtirl.workspace_octomap_t") {
        memtirl::workspace_octomap_t m;
        if (!decode(data, len, m, err))
            return false;
        load_map(*this, m);
    }
    return true;
}

void arm_joints(Vec3 g, Vec3 out[4])
{
    Vec3 shoulder = kBase + Vec3{0, 0, kShoulderUp};
    Vec3 wrist = g + Vec3{0, 0, 2 * kPalmHz + kWristPalm};
    Vec3 sw = wrist - shoulder;
    double d = std::sqrt(dot(sw, sw));
    d = std::min(std::max(d, 1e-6), kUpper + kFore - 1e-6);
    Vec3 u = normalized(sw);
    Vec3 h{sw[0], sw[1], 0};
    if (dot(h, h) < 1e-12)
        h = {1, 0, 0};
    Vec3 n = normalized(cross(normalized(h), {0, 0, 1}));
    Vec3 perp = cross(n, u);
    if (perp[2] < 0)
        perp = perp * -1.0;
    // Law of cosines along the shoulder-wrist line; the elbow above it.
    double a = (kUpper * kUpper - kFore * kFore + d * d) / (2 * d);
    double e = std::sqrt(std::max(0.0, kUpper * kUpper - a * a));
    out[0] = kBase;
    out[1] = shoulder;
    out[2] = shoulder + u * a + perp * e;
    out[3] = shoulder + u * d;
}

Camera camera_by_name(const std::string &name, int w, int h, bool &ok)
{
    ok = true;
    if (name == "top")
        return Camera::top_down({0, -0.25, 0}, 1.6, w, h);
    if (name == "perspective")
        return Camera::perspective({1.15, -1.75, 1.75}, {-0.05, -0.25, 0.85}, 42.0, w, h);
    ok = false;
    return Camera{};
}

static void draw_static(Image &img, const Camera &cam)
{
    img.box(cam, {0, 0, kBeltTop - 0.04}, {kBeltHx, 0, 0}, {0, kBeltHy, 0}, {0, 0, 0.04}, kBelt);
    const double zc = 0.5 * (kBinFloor + kBinTop), hz = 0.5 * (kBinTop - kBinFloor), t = 0.005;
    img.box(cam, {kBinX, kBinY, kBinFloor - t}, {kBinHx + 2 * t, 0, 0}, {0, kBinHy + 2 * t, 0}, {0, 0, t}, kBinCol);
    for (int s = -1; s <= 1; s += 2) {
        img.box(cam, {kBinX + s * (kBinHx + t), kBinY, zc}, {t, 0, 0}, {0, kBinHy + 2 * t, 0}, {0, 0, hz}, kBinWall);
        img.box(cam, {kBinX, kBinY + s * (kBinHy + t), zc}, {kBinHx, 0, 0}, {0, t, 0}, {0, 0, hz}, kBinWall);
    }
    img.box(cam, kBase + Vec3{0, 0, -0.02}, {0.08, 0, 0}, {0, 0.08, 0}, {0, 0, 0.02}, {60, 60, 60});
}

static void draw_arm(Image &img, const Camera &cam, Vec3 g)
{
    Vec3 j[4];
    arm_joints(g, j);
    img.beam(cam, j[0], j[1], 0.04, kArm);
    img.beam(cam, j[1], j[2], 0.035, kArm);
    img.beam(cam, j[2], j[3], 0.03, kArm);
    img.beam(cam, j[3], g + Vec3{0, 0, 2 * kPalmHz}, 0.02, {160, 90, 30});
    img.box(cam, g + Vec3{0, 0, kPalmHz}, {kPalmHx, 0, 0}, {0, kPalmHy, 0}, {0, 0, kPalmHz}, kPalm);
}

static void draw_overlay(Image &img, const Font &font, const CellState &s)
{
    const auto &w = s.world;
    int focus = w.held_onion;
    if (focus < 0 && s.last_target >= 0)
        focus = s.last_target;
    int loc = -1, pred = -1;
    for (const auto &o : w.onions)
        if (o.id == focus)
            loc = o.location, pred = o.prediction;
    char l1[200], l2[200], l3[200];
    std::snprintf(l1, sizeof l1, "t %.1f s  batch %d (%.0f s left)  action %s%s%s", w.sim_utime * 1e-6, w.batch_id,
                  w.batch_time_left, action_name(s.last_action), s.last_target >= 0 ? " #" : "",
                  s.last_target >= 0 ? std::to_string(s.last_target).c_str() : "");
    std::snprintf(l2, sizeof l2, "MDP: onion %s, pred %s, gripper %s, list %s%s", focus >= 0 ? location_name(loc).c_str() : "-",
                  focus >= 0 ? prediction_name(pred).c_str() : "-", gripper_name(w.gripper_location).c_str(),
                  list_name(w.list_status).c_str(), w.arm_busy ? "  [busy]" : "");
    std::snprintf(l3, sizeof l3, "sorted (%ld batches): TP %ld  FP %ld  FN %ld  TN %ld", s.batches, s.tp, s.fp, s.fn,
                  s.tn);
    int lh = font.line_height();
    int y0 = img.height() - 3 * lh - 8;
    img.fill_rect(0, y0 - 4, img.width(), img.height(), {0, 0, 0}, 0.6);
    font.draw(img, 8, y0, l1, {255, 255, 255});
    font.draw(img, 8, y0 + lh, l2, {255, 255, 255});
    font.draw(img, 8, y0 + 2 * lh, l3, {255, 255, 255});
    // Legend: fill = true quality, ring = prediction.
    int x = img.width() - 8 - font.draw(img, -10000, 0, "fill true: blemished good | ring predicted", {0, 0, 0});
    img.fill_rect(x - 6, 2, img.width(), 4 + lh, {0, 0, 0}, 0.6);
    x += font.draw(img, x, 2, "fill true: ", {255, 255, 255});
    x += font.draw(img, x, 2, "blemished ", {240, 120, 100});
    x += font.draw(img, x, 2, "good", kGood);
    x += font.draw(img, x, 2, " | ring predicted", {255, 255, 255});
}

void draw_cell(Image &img, const Camera &cam, const Font &font, const CellState &s, const DrawOptions &o)
{
    img.clear({200, 210, 225}, {120, 125, 135});
    draw_static(img, cam);
    if (o.voxels)
        for (const Voxel &v : s.voxels) {
            // Small cubes: the map shows through without hiding what it maps.
            double h = 0.35 * v.half;
            img.box(cam, v.centre, {h, 0, 0}, {0, h, 0}, {0, 0, h}, {60, 200, 220});
        }
    if (!s.have_world)
        return;
    for (const auto &on : s.world.onions) {
        if (on.location == memtirl::onion_t::LOCATION_GONE)
            continue;
        auto t = s.truth.find(on.id);
        Rgb fill = t == s.truth.end() ? kUnknownTruth : (t->second ? kBlemished : kGood);
        Rgb ring = on.prediction == memtirl::onion_t::PREDICTION_BLEMISHED     ? kPredBlem
                   : on.prediction == memtirl::onion_t::PREDICTION_UNBLEMISHED ? kPredGood
                                                                                : kPredNone;
        double ring_px = on.prediction == memtirl::onion_t::PREDICTION_UNKNOWN ? 1.0 : 3.0;
        img.sphere(cam, {on.position[0], on.position[1], on.position[2]}, kOnionR, fill, ring, ring_px);
    }
    draw_arm(img, cam, {s.world.gripper_position[0], s.world.gripper_position[1], s.world.gripper_position[2]});
    if (o.overlay)
        draw_overlay(img, font, s);
}

void draw_map(Image &img, const Camera &cam, const Font &font, const CellState &s)
{
    img.clear({235, 235, 240}, {190, 190, 200});
    double zmin = 1e9, zmax = -1e9;
    for (const Voxel &v : s.voxels)
        zmin = std::min(zmin, v.centre[2]), zmax = std::max(zmax, v.centre[2]);
    for (const Voxel &v : s.voxels) {
        double t = zmax > zmin ? (v.centre[2] - zmin) / (zmax - zmin) : 0.5;
        Rgb c{uint8_t(40 + 200 * t), uint8_t(90 + 80 * (1 - std::fabs(2 * t - 1))), uint8_t(230 - 200 * t)};
        img.box(cam, v.centre, {v.half, 0, 0}, {0, v.half, 0}, {0, 0, v.half}, c);
    }
    char line[160];
    std::snprintf(line, sizeof line, "WORKSPACE_OCTOMAP seq %lld: %zu voxels, z %.2f..%.2f m, colour = height",
                  static_cast<long long>(s.map_seq), s.voxels.size(), zmin, zmax);
    font.draw(img, 8, 4, line, {0, 0, 0});
}

}  // namespace render
