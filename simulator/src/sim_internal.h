/*
 * What the simulator's source files share and nothing outside the library
 * sees: the work cell's layout, the geom categories, the one state struct
 * (struct sim) and the functions one file offers the others. Each file owns
 * one concern (docs/simulator.md, "Source layout"); their functions are
 * prefixed by it: arm_, world_, conveyor_/onion_, gripper_, sense_, plan_,
 * command_. This header includes only public headers, so there is no cycle.
 */
#ifndef MEMTIRL_SIM_INTERNAL_H
#define MEMTIRL_SIM_INTERNAL_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include <ode/ode.h>

#include "memtirl/sim/octomap_c.h"
#include "memtirl/sim/sim.h"
#include "memtirl/trajectory.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- layout ---------------------------------------------------------- */
#define BELT_THICK 0.05
#define BIN_X (-0.35)
#define BIN_Y (-0.45)
#define BIN_HX 0.12 /* inner half sizes */
#define BIN_HY 0.10
#define BIN_FLOOR 0.56
#define BIN_TOP 0.75
#define TABLE_TOP 0.54   /* under the bin and the arm's pedestal */
#define CATCH_X0 0.45    /* the catch tray reaches under the belt's end */
#define CATCH_LEN 0.45
#define CATCH_FLOOR 0.40
#define CATCH_TOP 0.74
#define ARM_BX 0.0
#define ARM_BY (-0.55)
#define ARM_BZ 0.80
#define ARM_H0 0.30 /* base to shoulder */
#define ARM_L1 0.45
#define ARM_L2 0.45
#define ARM_L3 0.12 /* wrist centre to palm bottom */
#define PALM_HX 0.05
#define PALM_HY 0.12 /* wide enough to roll both rows of onions in one pass */
#define PALM_T 0.02
#define ONION_MASS 0.15
#define HOME_X 0.0
#define HOME_Y (-0.30)
#define HOME_Z 1.15
#define INSPECT_X 0.30
#define INSPECT_Y (-0.55)
#define INSPECT_Z 1.15
#define INSPECT_CAM_X 0.70
#define OVERHEAD_X 0.0
#define OVERHEAD_Y (-0.28)
#define OVERHEAD_Z 2.0
#define MAP_X0 (-0.60)
#define MAP_X1 0.60
#define MAP_Y0 (-0.78)
#define MAP_Y1 0.22
#define MAP_Z0 0.55
#define MAP_Z1 1.50
#define CLEAR_MARGIN 0.04   /* gripper and held onion stay this far above anything */
#define ROLL_PRESS 0.004    /* palm bottom this far below the onion tops during a roll */
/* Suction cup at the palm's bottom centre: it pulls a held onion with up to
 * SUCTION_N (about five times its weight) while the seal holds, i.e. while
 * the onion's surface is within SEAL_GAP of the cup and its centre within
 * SEAL_R of the cup's axis (the pull fades towards that edge); past either
 * the onion is lost. A grasp seals only within SEAL_GRASP_R. */
#define SUCTION_N 8.0
#define SEAL_GAP 0.005
#define SEAL_R 0.022
#define SEAL_GRASP_R 0.015
/* A place back's spot is planned at least this far (m) before the belt's
 * end: the belt carries it on for the place's ~3.5 s (7 cm) meanwhile. */
#define PLACE_END_MARGIN 0.15
#define CAP_POINTS 64
#define NJ 5
#define MAX_SEGS 40
#define COMMAND_TIMEOUT 60.0
#define WORLD_STATE_PERIOD 0.05

/* Category bits: which geoms may touch which (ODE tests them before any
 * narrow phase), and which the sensor rays see (never the robot itself). */
enum {
    CAT_BELT = 1,
    CAT_STATIC = 2,
    CAT_BIN = 4,
    CAT_OBST = 8,
    CAT_ONION = 16,
    CAT_PALM = 32,
    CAT_HELD = 64,
    CAT_RAY = 128,
    CAT_UPPER = 256 /* upper arm: the one link the gripper could fold into */
};
#define COLL_WORLD (CAT_ONION | CAT_PALM | CAT_HELD | CAT_RAY)
#define COLL_ONION (CAT_BELT | CAT_STATIC | CAT_BIN | CAT_OBST | CAT_ONION | CAT_PALM | CAT_HELD | CAT_RAY)
#define COLL_ARM (CAT_BELT | CAT_STATIC | CAT_BIN | CAT_OBST | CAT_ONION)
#define COLL_GRIPPER (COLL_ARM | CAT_UPPER)
#define COLL_HELD (COLL_GRIPPER | CAT_PALM)
#define COLL_RAY (CAT_BELT | CAT_STATIC | CAT_BIN | CAT_OBST | CAT_ONION)

enum { PRED_SRC_NONE, PRED_SRC_ROLL, PRED_SRC_INSPECT };

typedef struct onion {
    int32_t id;
    int alive; /* has a body in the world */
    dBodyID body;
    dGeomID geom;
    int blemished;
    double cap_half_angle;
    double cap_pts[CAP_POINTS][3]; /* blemish cap sample normals, body frame */
    int8_t location;
    int8_t prediction;
    int pred_source;
    int was_inspected;
    int claimed;
    int32_t batch;   /* the batch it arrived with */
    int listed;      /* has entered the work cell: WORLD_STATE shows it */
    int retired;     /* its batch was resolved by the timeout while it was on the belt */
    double arrival;  /* simulated time its batch was fed */
    int sleeping;    /* riding the belt at rest: moved kinematically */
    int calm_checks; /* consecutive checks found at rest on the belt */
    double pick_xy[2];
    double pick_time;
} onion_t;

typedef struct obstacle {
    dGeomID geom;
} obstacle_t;

enum { SEG_MOVE, SEG_DWELL };
/* A segment's goal: fixed; relative to the target onion's centre (ONION_Z:
 * with an absolute z); or carried on at belt speed from sim.belt_t0 (a
 * place back moves with the belt, so its spot keeps its distance to the
 * onions around it). */
enum { TRACK_NONE, TRACK_ONION, TRACK_ONION_Z, TRACK_BELT };
enum { EV_NONE, EV_GRASP, EV_RELEASE_PLACE, EV_RELEASE_BIN, EV_BIN_CHECK, EV_INSPECT, EV_ROLL };

typedef struct seg {
    int kind;
    double goal[3];
    double droll;      /* palm yaw change over the segment */
    int track;         /* TRACK_*: the goal follows the target onion or the belt */
    double dwell;
    int event;         /* fires when the segment completes */
    int sample_views;  /* inspection camera samples during the segment */
} seg_t;

typedef struct arm {
    dBodyID body[NJ];
    dJointID joint[NJ];
    double q_init[NJ];
    double raw_prev[NJ];
    double q[NJ];    /* measured, unwrapped */
    double vmax[NJ];
    double fmax[NJ];
    dGeomID palm;
    dGeomID links[3]; /* collision capsules of upper arm, forearm, wrist link */
    int suction;    /* the cup is on: it pulls the held onion */
    double ierr[NJ]; /* integral of the joint position error (PI loop) */
    int braked;     /* idle and settled: bodies disabled, brakes on */
    int idle_steps;
} arm_t;

struct sim {
    sim_config_t cfg;
    om_rng_t rng;
    /* The pick's depth-camera noise: its own stream (seeded from the seed,
     * not drawn from rng), so turning it off leaves every other draw as is. */
    om_rng_t pick_rng;
    double belt_t0; /* when the TRACK_BELT goals were planned */
    unsigned long ode_seed; /* ODE's global dRand state, owned per world */
    int64_t run_id;
    double t;
    int64_t steps;
    int finished;

    dWorldID world;
    dSpaceID space;
    dSpaceID ray_space;
    dGeomID ray;
    dJointGroupID contacts;
    dGeomID belt;
    dGeomID statics[20];
    int nstatics;
    obstacle_t obst[SIM_MAX_OBSTACLES];
    int nobst;
    arm_t arm;

    /* the stream of batches */
    int32_t batch_id;      /* the batch fed last */
    int32_t resolved_id;   /* the batch whose BATCH_RESULT went out last */
    int32_t next_onion_id;
    double batch_start;    /* when the last batch was fed */
    double next_feed;      /* when the next one will be */
    double feed_interval;  /* max(window, the batch's length / belt speed) */
    double feed_pitch;     /* spacing of a batch's columns along the belt */
    onion_t onions[SIM_MAX_ONIONS];
    int nonions;
    int roll_done; /* a roll produced a list in this batch */
    int32_t list[SIM_MAX_ONIONS];
    int list_len;
    int32_t list_focus;
    int32_t focus;
    int32_t held; /* onion id or -1 */
    int8_t gripper_loc;

    /* macro-action */
    int busy;
    int64_t cmd_id;
    int cmd_action;
    int32_t cmd_target;
    double cmd_start;
    seg_t segs[MAX_SEGS];
    int nsegs, iseg;
    int seg_started;
    double seg_t0, seg_T;
    double seg_p0[3], seg_roll0;
    double seg_goal_est[3];
    double pref[3];   /* current Cartesian reference */
    double rollref;
    double qref[NJ];
    double max_z;
    int arm_hit;      /* contact of palm/held onion with the world this step */
    uint64_t seen_mask;
    double next_view_sample;
    int inspect_pred;

    /* outputs */
    memtirl_arm_result_t result;
    char result_detail[160];
    sim_counters_t counters;
    memtirl_onion_t ws_onions[SIM_MAX_ONIONS];
    int32_t ws_list[SIM_MAX_ONIONS];
    memtirl_batch_result_t batch_result;
    int32_t br_id[SIM_MAX_ONIONS_PER_BATCH];
    int8_t br_blem[SIM_MAX_ONIONS_PER_BATCH], br_loc[SIM_MAX_ONIONS_PER_BATCH],
        br_pred[SIM_MAX_ONIONS_PER_BATCH], br_insp[SIM_MAX_ONIONS_PER_BATCH];
    memtirl_ground_truth_t truth;
    int32_t gt_id[SIM_MAX_ONIONS_PER_BATCH];
    int8_t gt_blem[SIM_MAX_ONIONS_PER_BATCH];
    double gt_frac[SIM_MAX_ONIONS_PER_BATCH];
    double next_ws_pub;
    double next_map;
    int events;

    sim_octomap_t *map;
    double *ray_hits;
    int ray_hits_cap;
    memtirl_workspace_octomap_t map_msg;
    uint8_t *map_bytes;
    int map_valid;
};

/* ---- small helpers (inline: the step calls them on every onion) ------- */
static inline double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }
static inline double wrap_pi(double a)
{
    while (a > M_PI)
        a -= 2 * M_PI;
    while (a <= -M_PI)
        a += 2 * M_PI;
    return a;
}
static inline double smooth01(double s)
{
    s = clampd(s, 0.0, 1.0);
    return s * s * (3.0 - 2.0 * s);
}

static inline onion_t *find_onion(const sim_t *s, int32_t id)
{
    for (int i = 0; i < s->nonions; ++i)
        if (s->onions[i].id == id)
            return (onion_t *)&s->onions[i];
    return NULL;
}

/* On the belt inside the work cell, of a batch not yet resolved. */
static inline int on_conveyor(const onion_t *o)
{
    return o->alive && o->listed && !o->retired &&
           (o->location == MEMTIRL_ONION_T_LOCATION_ON_CONVEYOR || o->location == MEMTIRL_ONION_T_LOCATION_PLACED);
}

static inline int onion_resolved(const sim_t *s, const onion_t *o) { return o->batch <= s->resolved_id; }

/* ---- arm.c: kinematics, joint limits, the ODE arm and its motors ------ */
/* IK that keeps the base yaw and palm yaw continuous with qprev, within the
 * joint limits; 0 or -1. */
int arm_ik_near(const double p[3], double roll, const double qprev[NJ], double q[NJ]);
void arm_build(sim_t *s);
/* Reads the hinge angles into arm.q (unwrapped). */
void arm_measure(sim_t *s);
/* Holds where the arm is now: the reference becomes the measured pose. */
void arm_hold(sim_t *s);
/* Brakes an idle arm, runs the joints' PI loops towards qnext, and makes
 * qnext the new joint reference. */
void arm_drive(sim_t *s, const double qnext[NJ]);
void arm_gravity_feed_forward(sim_t *s);

/* ---- world.c: the ODE world, static geometry, contacts ---------------- */
void world_sphere_mass(dBodyID b, double m, double r);
/* Generates this step's contacts (and sets arm_hit). */
void world_collide(sim_t *s);
/* One dWorldQuickStep with the world's own ODE random stream. */
void world_advance(sim_t *s);

/* ---- conveyor.c: onions, the feed of batches, the bin and catch tray -- */
void onion_let_settle(onion_t *o);
void conveyor_layout(sim_t *s);
int conveyor_spawn_batch(sim_t *s, int initial);
void conveyor_feed(sim_t *s);
/* Moves onions asleep on the belt by one step of belt travel. */
void conveyor_carry_sleepers(sim_t *s);
void conveyor_check_onions(sim_t *s);
void conveyor_resolve_batches(sim_t *s);
/* EV_BIN_CHECK: did the released onion land in the bin? 0 or a status. */
int conveyor_bin_check(sim_t *s, onion_t *o, const char **why);

/* ---- gripper.c: the suction cup --------------------------------------- */
void gripper_apply_suction(sim_t *s);
/* EV_GRASP and EV_RELEASE_*: 0 or a failure status (reason in *why). */
int gripper_grasp(sim_t *s, onion_t *o, const char **why);
int gripper_release(sim_t *s, onion_t *o, int place, const char **why);

/* ---- sensing.c: cameras, the depth camera and the workspace map ------- */
void sense_roll_predict(sim_t *s);
/* EV_INSPECT: the close inspection's verdict from the views sampled. */
int sense_inspect(sim_t *s, onion_t *o, const char **why);
/* One sample of the inspection camera during the turn in front of it. */
void sense_sample_inspection_view(sim_t *s);

/* ---- planner.c: reach, segments and the macro-actions' paths ---------- */
void plan_clear(sim_t *s);
seg_t *plan_add(sim_t *s, int kind);
void plan_move(sim_t *s, double x, double y, double z, int track);
void plan_dwell(sim_t *s, double d, int event);
/* Where segment g ends now (a tracking goal follows its onion). */
void plan_goal(const sim_t *s, const seg_t *g, double out[3]);
double plan_segment_duration(sim_t *s, const double p0[3], double r0, const double p1[3], double r1);
int plan_reachable(const double p[3]);
int plan_onion_reachable(const onion_t *o);
int plan_pickable_soon(const sim_t *s, const onion_t *o);
/* A listed onion stays on the list while a pick can still reach it. */
int plan_listable(const sim_t *s, const onion_t *o);
int plan_pick(sim_t *s, onion_t *o);
void plan_roll(sim_t *s);
void plan_inspect(sim_t *s);
void plan_bin(sim_t *s);
/* Back on the belt near where @p held was picked; -1 when out of reach. */
int plan_place(sim_t *s, const onion_t *held);

/* ---- command.c: the macro-action machine ------------------------------ */
/* Ends the running macro-action with a failure, holding the arm where it is. */
void command_fail(sim_t *s, int status, const char *why);
/* Advances the running macro-action's plan by one step; qnext gets the
 * joint reference (left alone when the action ends). */
void command_step(sim_t *s, double qnext[NJ]);

#endif
