/*
 * The simulator's configuration: the calibrated defaults documented in
 * docs/simulator.md and the range of every setting.
 */
#include <stdio.h>

#include "sim_internal.h"

void sim_config_default(sim_config_t *c)
{
    memset(c, 0, sizeof *c);
    c->seed = 1;
    c->step = 0.001;
    c->onions_per_batch = 8;
    c->blemished_ratio = 0.5;
    c->batch_window = 36.0; /* with the belt speed: the paper's two rows (docs/simulator.md) */
    c->num_batches = 0;
    c->belt_speed = 0.02;
    c->joint_speed_scale = 1.0;
    c->cartesian_speed = 0.35;
    c->blemish_min_deg = 35.0;
    c->blemish_max_deg = 55.0;
    c->roll_view_cos = 0.2;
    c->roll_min_visible = 0.2;
    c->roll_miss_rate = 0.05;
    c->roll_false_positive_rate = 0.33;
    c->inspect_error_rate = 0.02;
    c->pick_position_sigma = 0.006;
    c->octomap_resolution = 0.01;
    c->octomap_period = 5.0;
    c->plan_with_octomap = 1;
    c->sleep_resting_onions = 1;
    c->bin_capacity = 12;
}

int sim_config_validate(const sim_config_t *c, char *err, size_t n)
{
#define CHECK(cond, msg)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            snprintf(err, n, "%s", msg);                                                           \
            return -1;                                                                             \
        }                                                                                          \
    } while (0)
    CHECK(c->step >= 1e-4 && c->step <= 0.01, "step must be in [0.0001, 0.01] s");
    CHECK(c->onions_per_batch >= 1 && c->onions_per_batch <= SIM_MAX_ONIONS_PER_BATCH,
          "onions per batch must be in [1, 16]");
    CHECK(c->blemished_ratio >= 0 && c->blemished_ratio <= 1, "blemished ratio must be in [0, 1]");
    CHECK(c->batch_window >= 1 && c->batch_window <= 3600, "batch window must be in [1, 3600] s");
    CHECK(c->num_batches >= 0, "batch count must be >= 0");
    CHECK(c->belt_speed >= 0.001 && c->belt_speed <= 0.05,
          "belt speed must be in [0.001, 0.05] m/s (the belt feeds the batches)");
    CHECK(c->bin_capacity >= 1 && c->bin_capacity <= SIM_MAX_ONIONS, "bin capacity must be in [1, 64]");
    CHECK(c->joint_speed_scale >= 0.1 && c->joint_speed_scale <= 5, "joint speed scale must be in [0.1, 5]");
    CHECK(c->cartesian_speed >= 0.02 && c->cartesian_speed <= 2, "cartesian speed must be in [0.02, 2] m/s");
    CHECK(c->blemish_min_deg >= 5 && c->blemish_max_deg <= 90 &&
              c->blemish_min_deg <= c->blemish_max_deg,
          "blemish cap half-angles must satisfy 5 <= min <= max <= 90 degrees");
    CHECK(c->roll_view_cos >= -1 && c->roll_view_cos <= 1, "roll view cosine must be in [-1, 1]");
    CHECK(c->roll_min_visible > 0 && c->roll_min_visible <= 1, "roll min visible must be in (0, 1]");
    CHECK(c->roll_miss_rate >= 0 && c->roll_miss_rate <= 1, "roll miss rate must be in [0, 1]");
    CHECK(c->roll_false_positive_rate >= 0 && c->roll_false_positive_rate <= 1,
          "roll false-positive rate must be in [0, 1]");
    CHECK(c->inspect_error_rate >= 0 && c->inspect_error_rate <= 0.5, "inspect error rate must be in [0, 0.5]");
    CHECK(c->pick_position_sigma >= 0 && c->pick_position_sigma <= 0.02,
          "pick position sigma must be in [0, 0.02] m");
    CHECK(c->octomap_resolution >= 0.005 && c->octomap_resolution <= 0.1,
          "octomap resolution must be in [0.005, 0.1] m");
    CHECK(c->octomap_period >= 0.1, "octomap period must be >= 0.1 s");
#undef CHECK
    return 0;
}
