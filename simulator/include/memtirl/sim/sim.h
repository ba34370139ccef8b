/**
 * @file sim.h
 * @brief The onion-sorting workcell simulator: an ODE world with a conveyor
 *        belt, batches of onions, a bin and a five-joint arm; macro-actions
 *        planned as Cartesian paths and tracked by joint motors; camera models;
 *        the workspace OctoMap. memtirl-sim wraps it in an LCM loop; the
 *        calibration driver, the benchmark and the tests drive it directly.
 *
 * One sim_t owns its ODE world; ODE itself must be initialised once per
 * process (sim_global_init / sim_global_shutdown). Nothing here blocks or
 * uses wall-clock time: the world advances only in sim_step().
 *
 * Frames: x along the belt (the belt moves onions towards +x), y across it
 * (the arm stands at negative y), z up; metres, seconds, radians.
 */
#ifndef MEMTIRL_SIM_SIM_H
#define MEMTIRL_SIM_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "memtirl/sim/octomap_c.h"
#include "memtirl_arm_command_t.h"
#include "memtirl_arm_result_t.h"
#include "memtirl_batch_result_t.h"
#include "memtirl_ground_truth_t.h"
#include "memtirl_world_state_t.h"
#include "memtirl_workspace_octomap_t.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SIM_MAX_ONIONS_PER_BATCH 16
/* Onion bodies the world keeps at once: several batches on the belt, the
 * bin's pile and the catch area (bounded by WORLD_STATE's 64). */
#define SIM_MAX_ONIONS 64
#define SIM_MAX_OBSTACLES 4

/** Everything a run depends on besides the seed; sim_config_default() gives
 *  the calibrated defaults documented in docs/simulator.md. */
typedef struct sim_config {
    uint64_t seed;
    double step;                 /* physics step, s */
    int onions_per_batch;        /* 1..SIM_MAX_ONIONS_PER_BATCH */
    double blemished_ratio;      /* share of blemished onions in a batch, [0, 1] */
    double batch_window;         /* simulated seconds between batch arrivals (at least) */
    int num_batches;             /* 0 = unlimited */
    double belt_speed;           /* m/s */
    double joint_speed_scale;    /* multiplies every joint velocity limit */
    double cartesian_speed;      /* m/s, gripper speed limit along a path */
    /* Sensing (docs/simulator.md, "Sensing"). */
    double blemish_min_deg;      /* half-angle range of the blemish cap */
    double blemish_max_deg;
    double roll_view_cos;        /* a cap point counts as seen from above when n.z >= this */
    double roll_min_visible;     /* share of the cap that must be seen to detect it */
    double roll_miss_rate;       /* a visible blemish is still missed */
    double roll_false_positive_rate; /* dirt/shadow read as a blemish, per look */
    double inspect_error_rate;   /* close inspection gives the wrong answer */
    double pick_position_sigma;  /* m, std. dev. per horizontal axis of the depth camera's
                                    estimate of an onion's centre that a pick aims at */
    /* Workspace map and planner. */
    double octomap_resolution;   /* m */
    double octomap_period;       /* simulated seconds between full map updates */
    int plan_with_octomap;       /* 0: clearance from the known table only (for tests) */
    int sleep_resting_onions;    /* move onions at rest on the belt kinematically (speed) */
    int bin_capacity;            /* onions the bin holds before it is swapped for an empty one */
} sim_config_t;

void sim_config_default(sim_config_t *cfg);
/** Checks ranges; on error writes a reason to err and returns -1. */
int sim_config_validate(const sim_config_t *cfg, char *err, size_t errlen);

typedef struct sim sim_t;

/** dInitODE2 / dCloseODE; call once per process around every sim_t's life. */
int sim_global_init(void);
void sim_global_shutdown(void);

/** Builds the world and spawns the first batch; NULL on failure. */
sim_t *sim_create(const sim_config_t *cfg);
void sim_destroy(sim_t *sim);
/** Rebuilds the world from @p seed (new run_id = previous + 1). */
int sim_reset(sim_t *sim, uint64_t seed);

/* Events reported by sim_step (bit mask). */
#define SIM_EV_RESULT 1        /* a macro-action finished: sim_last_result() */
#define SIM_EV_BATCH_END 2     /* sim_last_batch_result() */
#define SIM_EV_BATCH_START 4   /* sim_ground_truth() */
#define SIM_EV_WORLD_STATE 8   /* publication tick of WORLD_STATE (fixed simulated rate) */
#define SIM_EV_OCTOMAP 16      /* the workspace map was rebuilt */

/** Advances one physics step; returns SIM_EV_* bits. */
int sim_step(sim_t *sim);

/**
 * Starts macro-action @p action (memtirl arm_command_t ACTION_*) on onion
 * @p target (-1: the onion the action implies). Returns 1 when the answer is
 * immediate (invalid, busy, bookkeeping actions) and written to *res, or 0
 * when the action started; its result comes later with SIM_EV_RESULT.
 */
int sim_command(sim_t *sim, int64_t command_id, int action, int32_t target,
                memtirl_arm_result_t *res);
/** The result of the macro-action that finished last (detail owned by sim). */
const memtirl_arm_result_t *sim_last_result(const sim_t *sim);
/** Feeds the next batch now, upstream (SIM_CONTROL NEW_BATCH); -1 when all are fed. */
int sim_new_batch(sim_t *sim);

/**
 * Fills @p msg (utime left 0) with the world state; onions and list point into
 * storage owned by sim, valid until the next call that changes the world.
 */
void sim_world_state(sim_t *sim, memtirl_world_state_t *msg);
const memtirl_batch_result_t *sim_last_batch_result(const sim_t *sim);
const memtirl_ground_truth_t *sim_ground_truth(const sim_t *sim);
/** Latest map bytes (writeBinary) in a message; NULL if it exceeds MAX_BYTES. */
const memtirl_workspace_octomap_t *sim_octomap_message(sim_t *sim);
/** Rebuilds the OctoMap from the overhead depth camera now. */
int sim_update_octomap(sim_t *sim);
int sim_write_octomap_file(const sim_t *sim, const char *path);

/* Introspection for the status message, the tests and the calibration driver. */
typedef struct sim_counters {
    int64_t commands_received;
    int64_t commands_rejected;
    int64_t actions_succeeded;
    int64_t actions_failed;
    int64_t batches_completed;
    int64_t octomap_updates;
    int64_t collisions;
    int64_t batches_fed;
    int64_t onions_caught;     /* fell off the belt's end into the catch area */
    int64_t onions_dropped;    /* fell off elsewhere (side of the belt, the gripper) */
    int64_t bin_swaps;         /* full bins replaced by an empty one */
    int64_t onions_slipped;    /* lost the suction cup's seal while held */
    int64_t onions_impossible; /* found inside a body or below the floor: a physics bug */
} sim_counters_t;

double sim_time(const sim_t *sim);
int64_t sim_run_id(const sim_t *sim);
uint64_t sim_seed(const sim_t *sim);
int32_t sim_batch_id(const sim_t *sim);
/** 1 after the last of cfg.num_batches batches was resolved (BATCH_RESULT). */
int sim_finished(const sim_t *sim);
int sim_arm_busy(const sim_t *sim);
const sim_counters_t *sim_counters(const sim_t *sim);
const sim_config_t *sim_config(const sim_t *sim);
sim_octomap_t *sim_map(sim_t *sim);

/** Ids of the onions WORLD_STATE shows (in the work cell, batch not yet resolved). */
int sim_onion_ids(const sim_t *sim, int32_t *ids, int cap);
/** Pose of onion @p id: position p[3], quaternion q[4] (w,x,y,z), velocity v[3]
 *  (any may be NULL). Returns 0, or -1 for an onion without a body. */
int sim_onion_pose(const sim_t *sim, int32_t id, double *p, double *q, double *v);
/** Moves onion @p id to rest at (x, y) on the belt (tests). */
int sim_onion_set_position(sim_t *sim, int32_t id, double x, double y);
/** Truth about onion @p id: 1 blemished, 0 not, -1 unknown id. */
int sim_onion_blemished(const sim_t *sim, int32_t id);
/** Share of the blemish cap that faces the overhead camera now (0 if none). */
double sim_onion_visible_blemish(const sim_t *sim, int32_t id);
/**
 * Adds a box the planner's tables do not know about, resting on the table at
 * (x, y) with full sizes sx, sy, sz (tests). Call sim_update_octomap() after to
 * let the map see it. Returns 0, or -1 when there is no room.
 */
int sim_add_obstacle(sim_t *sim, double x, double y, double sx, double sy, double sz);
/** Gripper reference point (palm bottom centre), measured from the ODE bodies. */
void sim_gripper_position(const sim_t *sim, double p[3]);
/** Highest gripper z seen during the last macro-action, and its xy there. */
double sim_last_action_max_z(const sim_t *sim);

/** Analytic inverse kinematics of the arm for gripper point p with the tool
 *  vertical and palm yaw @p roll: joint angles q[5]. Returns 0 or -1 (out of reach). */
int sim_arm_ik(const double p[3], double roll, double q[5]);
/** Forward kinematics: gripper point of joint angles q[5]. */
void sim_arm_fk(const double q[5], double p[3]);
/** Measured joint angles of the ODE arm. */
void sim_arm_joint_angles(const sim_t *sim, double q[5]);

/* Layout constants (world frame), used by tests and documented in docs/. */
#define SIM_BELT_TOP 0.80
#define SIM_BELT_X_MIN -0.60 /* the belt's stretch inside the work cell (the map) */
#define SIM_BELT_X_MAX 0.60  /* the belt's end: beyond it onions fall into the catch area */
#define SIM_FEED_X_MIN -1.60 /* upstream end of the belt, where batches are fed */
#define SIM_WINDOW_X_MIN -0.55 /* an onion enters the work cell (WORLD_STATE) here */
#define SIM_BELT_HALF_WIDTH 0.20
#define SIM_ONION_RADIUS 0.035

#ifdef __cplusplus
}
#endif
#endif
