// What memtirl-render draws: the cell state rebuilt from a recorded log (world
// states, ground truth, batch results, arm commands and results, the workspace
// map), and the drawing of one frame of it. The geometry is the documented one
// (docs/simulator.md "The world"), not read from the simulator's internals.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "memtirl/world_state_t.hpp"
#include "raster.hpp"

namespace render {

struct Voxel {
    Vec3 centre;
    double half;
};

struct CellState {
    bool have_world = false;
    memtirl::world_state_t world;
    int64_t run_id = 0;
    std::map<int32_t, int> truth;  // onion id -> 1 blemished, 0 good (GROUND_TRUTH / BATCH_RESULT)
    long tp = 0, fp = 0, fn = 0, tn = 0, batches = 0;
    int last_action = -1, last_target = -1, last_status = -1;
    int64_t last_command_id = -1;
    std::vector<Voxel> voxels;     // occupied leaves of the latest WORKSPACE_OCTOMAP
    int64_t map_seq = -1;

    // Applies one checked, decoded event by channel type; returns false with err
    // when the payload is not what the type check promised (never expected).
    bool apply(const std::string &type, const uint8_t *data, size_t len, std::string &err);
    // A new simulator run: per-run counters and the last action are dropped; the
    // truth table (ids are unique within a run, overwritten by the next GROUND_TRUTH)
    // and the map are kept until replaced.
    void reset_run(int64_t run);
    void set_world(const memtirl::world_state_t &w);
};

struct DrawOptions {
    bool voxels = true;
    bool overlay = true;
};

void draw_cell(Image &img, const Camera &cam, const Font &font, const CellState &s, const DrawOptions &o);
// The map alone, voxels coloured by height, for --octomap-png.
void draw_map(Image &img, const Camera &cam, const Font &font, const CellState &s);

// The cameras of --camera (documented in --help): fixed, so frames compare.
Camera camera_by_name(const std::string &name, int w, int h, bool &ok);

// Arm joints reconstructed from the gripper position by the documented link
// lengths (elbow up, tool vertical): base, shoulder, elbow, wrist.
void arm_joints(Vec3 gripper, Vec3 out[4]);

const char *action_name(int action);

}  // namespace render
