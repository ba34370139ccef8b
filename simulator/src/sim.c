/*
 * The workcell simulator. One sim_t owns an ODE world with
 *   - a static belt box whose contacts carry a surface motion (dContactMotion1)
 *     and rolling friction, so that resting onions travel at belt speed;
 *   - a bin (floor and four walls) beside the belt and optional foreign boxes;
 *   - up to SIM_MAX_ONIONS_PER_BATCH onion spheres per batch;
 *   - a five-joint arm (base yaw, shoulder, elbow, wrist pitch, wrist roll)
 *     whose hinges are velocity motors with speed and force limits.
 * Every step: the active macro-action's Cartesian reference is advanced,
 * turned into joint references by analytic IK and tracked by the motors;
 * contacts are generated in the dynamics space; the world takes one
 * dWorldQuickStep. Sensor rays live in a separate space and only query the
 * dynamics space with dSpaceCollide2, so they never create contacts.
 */
#include "memtirl/sim/sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <ode/ode.h>

#include "memtirl/sim/octomap_c.h"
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
enum { EV_NONE, EV_GRASP, EV_RELEASE_PLACE, EV_RELEASE_BIN, EV_BIN_CHECK, EV_INSPECT, EV_ROLL };

typedef struct seg {
    int kind;
    double goal[3];
    double droll;      /* palm yaw change over the segment */
    int track;         /* goal is relative to the target onion's centre */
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

/* ---- small helpers --------------------------------------------------- */
static double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }
static double wrap_pi(double a)
{
    while (a > M_PI)
        a -= 2 * M_PI;
    while (a <= -M_PI)
        a += 2 * M_PI;
    return a;
}
static double smooth01(double s)
{
    s = clampd(s, 0.0, 1.0);
    return s * s * (3.0 - 2.0 * s);
}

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
    CHECK(c->octomap_resolution >= 0.005 && c->octomap_resolution <= 0.1,
          "octomap resolution must be in [0.005, 0.1] m");
    CHECK(c->octomap_period >= 0.1, "octomap period must be >= 0.1 s");
#undef CHECK
    return 0;
}

int sim_global_init(void) { return dInitODE2(0) ? 0 : -1; }
void sim_global_shutdown(void) { dCloseODE(); }

/* ---- kinematics ------------------------------------------------------- */
/* q[0] base yaw (0 = arm pointing +y), q[1] shoulder elevation from the
 * horizontal, q[2] elbow, q[3] wrist pitch (tool vertical when
 * q1+q2+q3 = -pi/2), q[4] palm yaw relative to the arm plane. */
static void arm_points(const double q[NJ], double S[3], double E[3], double W[3], double P[3])
{
    const double th = q[0] + M_PI / 2, ux = cos(th), uy = sin(th);
    const double a1 = q[1], a2 = q[1] + q[2], a3 = a2 + q[3];
    S[0] = ARM_BX, S[1] = ARM_BY, S[2] = ARM_BZ + ARM_H0;
    E[0] = S[0] + ARM_L1 * cos(a1) * ux, E[1] = S[1] + ARM_L1 * cos(a1) * uy, E[2] = S[2] + ARM_L1 * sin(a1);
    W[0] = E[0] + ARM_L2 * cos(a2) * ux, W[1] = E[1] + ARM_L2 * cos(a2) * uy, W[2] = E[2] + ARM_L2 * sin(a2);
    P[0] = W[0] + ARM_L3 * cos(a3) * ux, P[1] = W[1] + ARM_L3 * cos(a3) * uy, P[2] = W[2] + ARM_L3 * sin(a3);
}

void sim_arm_fk(const double q[5], double p[3])
{
    double S[3], E[3], W[3];
    arm_points(q, S, E, W, p);
}

int sim_arm_ik(const double p[3], double roll, double q[5])
{
    const double W[3] = {p[0], p[1], p[2] + ARM_L3};
    const double dx = W[0] - ARM_BX, dy = W[1] - ARM_BY;
    const double r = hypot(dx, dy), h = W[2] - (ARM_BZ + ARM_H0);
    const double D2 = r * r + h * h, D = sqrt(D2);
    if (D > ARM_L1 + ARM_L2 - 0.01 || D < 0.15 || r < 0.05)
        return -1;
    const double c = clampd((D2 - ARM_L1 * ARM_L1 - ARM_L2 * ARM_L2) / (2 * ARM_L1 * ARM_L2), -1, 1);
    const double q2 = -acos(c); /* elbow up */
    const double q1 = atan2(h, r) - atan2(ARM_L2 * sin(q2), ARM_L1 + ARM_L2 * cos(q2));
    const double th = atan2(dy, dx);
    q[0] = wrap_pi(th - M_PI / 2);
    q[1] = q1;
    q[2] = q2;
    q[3] = -M_PI / 2 - (q1 + q2);
    q[4] = roll - th;
    return 0;
}

/* IK that keeps the base yaw and palm yaw continuous with a previous solution. */
/* Joint position limits (rad): base yaw, shoulder, elbow (elbow up), wrist
 * pitch, and the palm's roll, which may turn a full turn and a half either
 * way (inspection turns alternate in direction, so it never winds up). The
 * hinges' own stops sit 0.1 rad outside, for what the controller overshoots. */
static const double Q_LO[NJ] = {-2.8, -0.3, -2.95, -2.2, -3 * M_PI};
static const double Q_HI[NJ] = {2.8, 2.7, -0.1, 1.4, 3 * M_PI};

static int within_limits(const double q[NJ])
{
    for (int j = 0; j < NJ; ++j)
        if (q[j] < Q_LO[j] || q[j] > Q_HI[j])
            return 0;
    return 1;
}

static int ik_near(const double p[3], double roll, const double qprev[NJ], double q[NJ])
{
    if (sim_arm_ik(p, roll, q) != 0)
        return -1;
    q[0] = qprev[0] + wrap_pi(q[0] - qprev[0]);
    q[4] = qprev[4] + wrap_pi(q[4] - qprev[4]);
    return within_limits(q) ? 0 : -1;
}

/* ---- world construction ------------------------------------------------ */
static dGeomID add_static_box(sim_t *s, double cx, double cy, double cz, double sx, double sy,
                              double sz, unsigned cat)
{
    dGeomID g = dCreateBox(s->space, sx, sy, sz);
    dGeomSetPosition(g, cx, cy, cz);
    dGeomSetCategoryBits(g, cat);
    dGeomSetCollideBits(g, COLL_WORLD);
    if (s->nstatics < (int)(sizeof s->statics / sizeof s->statics[0]))
        s->statics[s->nstatics++] = g;
    return g;
}

static void body_sphere_mass(dBodyID b, double m, double r)
{
    dMass mass;
    dMassSetSphereTotal(&mass, m, r);
    dBodySetMass(b, &mass);
}

static void build_arm(sim_t *s)
{
    arm_t *a = &s->arm;
    const double home[3] = {HOME_X, HOME_Y, HOME_Z};
    double q[NJ];
    sim_arm_ik(home, 0.0, q);
    double S[3], E[3], W[3], P[3];
    arm_points(q, S, E, W, P);
    const double th = q[0] + M_PI / 2;
    const double n[3] = {sin(th), -cos(th), 0.0}; /* u x z: positive pitch raises the link */
    const double masses[NJ] = {6.0, 3.0, 2.0, 0.6, 0.4};
    const double B[3] = {ARM_BX, ARM_BY, ARM_BZ};
    double centres[NJ][3];
    for (int k = 0; k < 3; ++k) {
        centres[0][k] = 0.5 * (B[k] + S[k]);
        centres[1][k] = 0.5 * (S[k] + E[k]);
        centres[2][k] = 0.5 * (E[k] + W[k]);
        centres[3][k] = W[k] + 0.4 * (P[k] - W[k]);
        centres[4][k] = P[k];
    }
    centres[4][2] += 0.5 * PALM_T;
    for (int i = 0; i < NJ; ++i) {
        a->body[i] = dBodyCreate(s->world);
        dBodySetPosition(a->body[i], centres[i][0], centres[i][1], centres[i][2]);
        body_sphere_mass(a->body[i], masses[i], 0.05);
        /* Gravity acts on the links: the velocity-controlled motors carry it
         * within their torque limits (dParamFMax), as a PD loop with gravity
         * feed-forward would; a load beyond them makes the joints lag. */
        a->q_init[i] = q[i];
        a->q[i] = q[i];
        a->raw_prev[i] = 0.0;
    }
    dMatrix3 R;
    dRFromAxisAndAngle(R, 0, 0, 1, 0.0);
    dBodySetRotation(a->body[4], R);
    const double *anchors[NJ] = {B, S, E, W, P};
    for (int i = 0; i < NJ; ++i) {
        a->joint[i] = dJointCreateHinge(s->world, 0);
        dJointAttach(a->joint[i], a->body[i], i == 0 ? 0 : a->body[i - 1]);
        dJointSetHingeAnchor(a->joint[i], anchors[i][0], anchors[i][1], anchors[i][2]);
        if (i == 0 || i == 4)
            dJointSetHingeAxis(a->joint[i], 0, 0, 1);
        else
            dJointSetHingeAxis(a->joint[i], n[0], n[1], n[2]);
        /* Hinge angles count from the pose at attachment (home). The palm's
         * roll turns more than a hinge stop can express: the planner's
         * limit alone bounds it. */
        if (i < 4) {
            dJointSetHingeParam(a->joint[i], dParamLoStop, Q_LO[i] - 0.1 - q[i]);
            dJointSetHingeParam(a->joint[i], dParamHiStop, Q_HI[i] + 0.1 - q[i]);
        }
    }
    const double vmax[NJ] = {1.0, 0.9, 1.1, 2.0, 3.0};
    const double force_max[NJ] = {400, 400, 250, 60, 20};
    for (int i = 0; i < NJ; ++i) {
        a->vmax[i] = vmax[i] * s->cfg.joint_speed_scale;
        a->fmax[i] = force_max[i];
        dJointSetHingeParam(a->joint[i], dParamFMax, a->fmax[i]);
        dJointSetHingeParam(a->joint[i], dParamVel, 0.0);
    }
    a->palm = dCreateBox(s->space, 2 * PALM_HX, 2 * PALM_HY, PALM_T);
    dGeomSetBody(a->palm, a->body[4]);
    dGeomSetCategoryBits(a->palm, CAT_PALM);
    dGeomSetCollideBits(a->palm, COLL_GRIPPER);
    /* Capsules on the upper arm, forearm and wrist link: the planner does
     * not plan around them, but whatever they touch is reported as a
     * collision instead of passing through. */
    const double *ends[3][2] = {{S, E}, {E, W}, {W, P}};
    const double radii[3] = {0.04, 0.035, 0.02};
    for (int k = 0; k < 3; ++k) {
        double d[3], len = 0;
        for (int c = 0; c < 3; ++c) {
            d[c] = ends[k][1][c] - ends[k][0][c];
            len += d[c] * d[c];
        }
        len = sqrt(len);
        /* The wrist link stops 5 cm above the palm, clear of a held onion. */
        const double body_len = k == 2 ? len - 0.05 : len;
        dGeomID g = dCreateCapsule(s->space, radii[k], fmax(0.01, body_len - 2 * radii[k]));
        dGeomSetBody(g, a->body[k + 1]);
        double mid[3];
        for (int c = 0; c < 3; ++c)
            mid[c] = ends[k][0][c] + 0.5 * body_len / len * d[c];
        dGeomSetOffsetWorldPosition(g, mid[0], mid[1], mid[2]);
        /* Capsules lie along their local z: rotate z onto the link. */
        const double zx = d[0] / len, zy = d[1] / len, zz = d[2] / len;
        const double ax = -zy, ay = zx; /* z x dir */
        const double sn = sqrt(ax * ax + ay * ay);
        dMatrix3 Rl;
        if (sn < 1e-9)
            dRSetIdentity(Rl);
        else
            dRFromAxisAndAngle(Rl, ax / sn, ay / sn, 0.0, atan2(sn, zz));
        dGeomSetOffsetWorldRotation(g, Rl);
        /* The upper arm also meets the palm, a held onion and the wrist link
         * (self-collision); the forearm is its neighbour (joint-excluded). */
        dGeomSetCategoryBits(g, k == 0 ? CAT_UPPER : CAT_PALM);
        dGeomSetCollideBits(g, k == 0 ? (COLL_ARM | CAT_PALM | CAT_HELD) : (COLL_ARM | CAT_UPPER));
        a->links[k] = g;
    }
    a->suction = 0;
    memcpy(s->pref, home, sizeof home);
    s->rollref = 0.0;
    memcpy(s->qref, q, sizeof q);
}

static void arm_measure(sim_t *s)
{
    arm_t *a = &s->arm;
    for (int i = 0; i < NJ; ++i) {
        const double raw = dJointGetHingeAngle(a->joint[i]);
        a->q[i] += wrap_pi(raw - a->raw_prev[i]);
        a->raw_prev[i] = raw;
    }
}

/* Sample normals of a spherical cap of half-angle alpha around unit axis c:
 * a Fibonacci spiral gives an even, deterministic cover. */
static void make_cap(double pts[CAP_POINTS][3], const double c[3], double alpha)
{
    double t1[3], t2[3];
    if (fabs(c[2]) < 0.9) {
        t1[0] = -c[1], t1[1] = c[0], t1[2] = 0;
    } else {
        t1[0] = 0, t1[1] = -c[2], t1[2] = c[1];
    }
    double nt = sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
    for (int k = 0; k < 3; ++k)
        t1[k] /= nt;
    t2[0] = c[1] * t1[2] - c[2] * t1[1];
    t2[1] = c[2] * t1[0] - c[0] * t1[2];
    t2[2] = c[0] * t1[1] - c[1] * t1[0];
    const double golden = M_PI * (3.0 - sqrt(5.0));
    for (int i = 0; i < CAP_POINTS; ++i) {
        const double ct = 1.0 - (i + 0.5) / CAP_POINTS * (1.0 - cos(alpha));
        const double st = sqrt(fmax(0.0, 1.0 - ct * ct));
        const double ph = i * golden;
        for (int k = 0; k < 3; ++k)
            pts[i][k] = ct * c[k] + st * (cos(ph) * t1[k] + sin(ph) * t2[k]);
    }
}

static void random_unit(om_rng_t *rng, double v[3])
{
    const double z = 2.0 * om_rng_uniform(rng) - 1.0, ph = 2.0 * M_PI * om_rng_uniform(rng);
    const double r = sqrt(fmax(0.0, 1.0 - z * z));
    v[0] = r * cos(ph), v[1] = r * sin(ph), v[2] = z;
}

static onion_t *find_onion(const sim_t *s, int32_t id)
{
    for (int i = 0; i < s->nonions; ++i)
        if (s->onions[i].id == id)
            return (onion_t *)&s->onions[i];
    return NULL;
}

static void onion_remove_body(sim_t *s, onion_t *o)
{
    if (!o->alive)
        return;
    if (s->held == o->id) {
        s->arm.suction = 0;
        s->held = -1;
    }
    dGeomDestroy(o->geom);
    dBodyDestroy(o->body);
    o->alive = 0;
}

static void fail_active(sim_t *s, int status, const char *why);

/* Leaves the dynamics once at rest: onions in the bin's pile, the catch
 * area or on the floor are only woken by a contact. */
static void let_settle(onion_t *o)
{
    dBodySetAutoDisableFlag(o->body, 1);
    dBodySetAutoDisableLinearThreshold(o->body, 0.005);
    dBodySetAutoDisableAngularThreshold(o->body, 0.02);
    dBodySetAutoDisableSteps(o->body, 50);
}

/* Creates one onion body resting on the belt at (x, y). */
static void spawn_onion(sim_t *s, onion_t *o, double x, double y)
{
    double axis[3], qv[3];
    random_unit(&s->rng, axis);
    random_unit(&s->rng, qv);
    const double ang = 2.0 * M_PI * om_rng_uniform(&s->rng);
    const double alpha = (s->cfg.blemish_min_deg + (s->cfg.blemish_max_deg - s->cfg.blemish_min_deg) *
                                                       om_rng_uniform(&s->rng)) * M_PI / 180.0;
    o->cap_half_angle = alpha;
    make_cap(o->cap_pts, axis, alpha);
    o->body = dBodyCreate(s->world);
    body_sphere_mass(o->body, ONION_MASS, SIM_ONION_RADIUS);
    dBodySetPosition(o->body, x, y, SIM_BELT_TOP + SIM_ONION_RADIUS + 0.0005);
    dQuaternion qq;
    dQFromAxisAndAngle(qq, qv[0], qv[1], qv[2], ang);
    dBodySetQuaternion(o->body, qq);
    dBodySetLinearVel(o->body, s->cfg.belt_speed, 0, 0);
    /* Damping stands in for air and the belt's give; it keeps a struck
     * onion from rolling for ever without changing the belt-speed rest state. */
    dBodySetAngularDamping(o->body, 0.02);
    o->geom = dCreateSphere(s->space, SIM_ONION_RADIUS);
    dGeomSetBody(o->geom, o->body);
    dGeomSetCategoryBits(o->geom, CAT_ONION);
    dGeomSetCollideBits(o->geom, COLL_ONION);
    o->alive = 1;
    o->location = MEMTIRL_ONION_T_LOCATION_ON_CONVEYOR;
    o->prediction = MEMTIRL_ONION_T_PREDICTION_UNKNOWN;
}

static int onion_resolved(const sim_t *s, const onion_t *o) { return o->batch <= s->resolved_id; }

/* Frees pool entries of resolved batches until @p need are free: caught and
 * dropped onions first (the catch area is emptied), then the bin's. */
static void pool_make_room(sim_t *s, int need)
{
    for (int pass = 0; pass < 2 && SIM_MAX_ONIONS - s->nonions < need; ++pass) {
        int k = 0, freed = 0;
        for (int i = 0; i < s->nonions; ++i) {
            onion_t *o = &s->onions[i];
            const int drop = SIM_MAX_ONIONS - s->nonions + freed < need && onion_resolved(s, o) &&
                             s->held != o->id &&
                             (pass == 1 || o->location != MEMTIRL_ONION_T_LOCATION_IN_BIN);
            if (drop) {
                onion_remove_body(s, o);
                freed++;
                continue;
            }
            if (k != i)
                s->onions[k] = *o;
            k++;
        }
        s->nonions = k;
    }
}

/* A bin that might not take another batch is swapped for an empty one: its
 * onions leave the world (their locations stay IN_BIN). */
static void bin_swap_if_full(sim_t *s)
{
    int in_bin = 0;
    for (int i = 0; i < s->nonions; ++i)
        in_bin += s->onions[i].alive && s->onions[i].location == MEMTIRL_ONION_T_LOCATION_IN_BIN;
    if (in_bin == 0 || in_bin + s->cfg.onions_per_batch <= s->cfg.bin_capacity)
        return;
    for (int i = 0; i < s->nonions; ++i)
        if (s->onions[i].location == MEMTIRL_ONION_T_LOCATION_IN_BIN)
            onion_remove_body(s, &s->onions[i]);
    s->counters.bin_swaps++;
}

/* Column spacing along the belt and the interval between batches: a batch
 * is two rows of columns at most 11 cm apart, squeezed to what the belt
 * carries in one window but never under 8 cm (an onion plus 1 cm); a batch
 * too long for the window stretches the interval instead. */
static void feed_layout(sim_t *s)
{
    const int cols = (s->cfg.onions_per_batch + 1) / 2;
    const double travel = s->cfg.belt_speed * s->cfg.batch_window;
    s->feed_pitch = fmax(0.08, fmin(0.11, travel / cols));
    s->feed_interval = fmax(s->cfg.batch_window, cols * s->feed_pitch / s->cfg.belt_speed);
}

/* Spawns a batch: the first one lies in the work cell at the start, every
 * later one is fed onto the belt upstream of it and carried in. */
static int spawn_batch(sim_t *s, int initial)
{
    const int n = s->cfg.onions_per_batch;
    const int cols = (n + 1) / 2;
    const double pitch = initial ? 0.11 : s->feed_pitch;
    /* Initial: from x = -0.32 for up to four columns, never upstream of
     * -0.50 (inside the cell for any --onions). Fed: the batch's most
     * downstream column just upstream of the cell, or of the batch fed
     * before it if that one has not entered yet. */
    double x_first = SIM_BELT_X_MIN - SIM_ONION_RADIUS - 0.02;
    for (int i = 0; i < s->nonions; ++i) {
        const onion_t *o = &s->onions[i];
        if (o->alive && !o->listed)
            x_first = fmin(x_first, dBodyGetPosition(o->body)[0] - pitch);
    }
    const double x0 = initial ? fmax(-0.50, -0.32 - 0.11 * (cols > 4 ? cols - 4 : 0))
                              : x_first - (cols - 1) * pitch;
    if (x0 < SIM_FEED_X_MIN + SIM_ONION_RADIUS + 0.02)
        return -1; /* the feed is still busy with the batch before */
    bin_swap_if_full(s);
    pool_make_room(s, n);
    if (SIM_MAX_ONIONS - s->nonions < n)
        return -1; /* the belt is full of unresolved onions: try again later */
    const int nb = (int)lround(n * s->cfg.blemished_ratio);
    int blem[SIM_MAX_ONIONS_PER_BATCH];
    for (int i = 0; i < n; ++i)
        blem[i] = i < nb;
    for (int i = n - 1; i > 0; --i) { /* Fisher-Yates: which slots are blemished */
        int j = (int)om_rng_below(&s->rng, (uint32_t)(i + 1));
        int t = blem[i];
        blem[i] = blem[j];
        blem[j] = t;
    }
    s->batch_id++;
    s->counters.batches_fed++;
    s->batch_start = s->t;
    s->next_feed = s->t + s->feed_interval;
    /* x jitter that never lets two onions of a row touch. */
    const double jit = fmin(0.03, pitch - 2 * SIM_ONION_RADIUS - 0.005);
    for (int i = 0; i < n; ++i) {
        onion_t *o = &s->onions[s->nonions + i];
        memset(o, 0, sizeof *o);
        o->id = s->next_onion_id++;
        o->blemished = blem[i];
        o->batch = s->batch_id;
        o->arrival = s->t;
        o->listed = initial;
        const int col = i / 2, row = i % 2;
        const double x = x0 + pitch * col + jit * (om_rng_uniform(&s->rng) - 0.5);
        const double y = (row ? 0.075 : -0.075) + 0.03 * (om_rng_uniform(&s->rng) - 0.5);
        spawn_onion(s, o, x, y);
        s->gt_id[i] = o->id;
        s->gt_blem[i] = (int8_t)o->blemished;
        s->gt_frac[i] = o->blemished ? 0.5 * (1.0 - cos(o->cap_half_angle)) : 0.0;
    }
    s->nonions += n;
    memset(&s->truth, 0, sizeof s->truth);
    s->truth.run_id = s->run_id;
    s->truth.batch_id = s->batch_id;
    s->truth.num_onions = n;
    s->truth.onion_id = s->gt_id;
    s->truth.blemished = s->gt_blem;
    s->truth.blemish_fraction = s->gt_frac;
    s->events |= SIM_EV_BATCH_START;
    return 0;
}

/* A batch is done when every onion of it is in the bin or has left the belt
 * (and is not held), or when it is older than the belt needs to carry an
 * onion from the feed past the end plus two minutes (an onion the arm keeps
 * placing back upstream). */
static int batch_done(const sim_t *s, int32_t b)
{
    int open = 0;
    double arrival = s->t;
    for (int i = 0; i < s->nonions; ++i) {
        const onion_t *o = &s->onions[i];
        if (o->batch != b)
            continue;
        arrival = o->arrival;
        open += s->held == o->id || (o->location != MEMTIRL_ONION_T_LOCATION_IN_BIN &&
                                     o->location != MEMTIRL_ONION_T_LOCATION_GONE);
    }
    const double limit = (SIM_BELT_X_MAX - SIM_FEED_X_MIN) / s->cfg.belt_speed + 120.0;
    return open == 0 || s->t - arrival > limit;
}

/* Publishes the BATCH_RESULT of the oldest unresolved batch once it is done. */
static void resolve_batches(sim_t *s)
{
    const int32_t b = s->resolved_id + 1;
    if (b > s->batch_id || !batch_done(s, b))
        return;
    int k = 0;
    for (int i = 0; i < s->nonions && k < SIM_MAX_ONIONS_PER_BATCH; ++i) {
        onion_t *o = &s->onions[i];
        if (o->batch != b)
            continue;
        s->br_id[k] = o->id;
        s->br_blem[k] = (int8_t)o->blemished;
        s->br_loc[k] = o->location;
        s->br_pred[k] = o->prediction;
        s->br_insp[k] = (int8_t)o->was_inspected;
        o->retired = 1;
        k++;
    }
    memset(&s->batch_result, 0, sizeof s->batch_result);
    s->batch_result.run_id = s->run_id;
    s->batch_result.batch_id = b;
    s->batch_result.num_onions = k;
    s->batch_result.onion_id = s->br_id;
    s->batch_result.blemished = s->br_blem;
    s->batch_result.final_location = s->br_loc;
    s->batch_result.final_prediction = s->br_pred;
    s->batch_result.was_inspected = s->br_insp;
    s->resolved_id = b;
    s->counters.batches_completed++;
    s->events |= SIM_EV_BATCH_END;
    if (s->cfg.num_batches > 0 && s->counters.batches_completed >= s->cfg.num_batches)
        s->finished = 1;
}

/* Feeds the next batch when its time has come (and there is room). */
static void feed_batches(sim_t *s)
{
    if (s->cfg.num_batches > 0 && s->batch_id >= s->cfg.num_batches)
        return;
    if (s->t >= s->next_feed - 1e-9)
        spawn_batch(s, 0);
}

static void destroy_world(sim_t *s)
{
    if (!s->world)
        return;
    dJointGroupDestroy(s->contacts);
    dSpaceDestroy(s->ray_space); /* destroys the ray geom too (cleanup on) */
    dSpaceDestroy(s->space);     /* and every geom in the dynamics space */
    dWorldDestroy(s->world);     /* and every body and joint */
    s->world = NULL;
}

static int build_world(sim_t *s, uint64_t seed)
{
    destroy_world(s);
    om_rng_seed(&s->rng, seed);
    s->ode_seed = (unsigned long)(om_rng_next(&s->rng) & 0xffffffffu);
    s->cfg.seed = seed;
    s->t = 0.0;
    s->steps = 0;
    s->finished = 0;
    s->batch_id = 0;
    s->resolved_id = 0;
    s->next_onion_id = 0;
    s->nonions = 0;
    s->nstatics = 0;
    s->nobst = 0;
    s->held = -1;
    s->focus = -1;
    s->list_focus = -1;
    s->gripper_loc = MEMTIRL_WORLD_STATE_T_GRIPPER_HOME;
    s->busy = 0;
    s->cmd_id = -1;
    s->next_ws_pub = 0.0;
    s->next_map = 0.0;
    s->map_valid = 0;
    memset(&s->counters, 0, sizeof s->counters);
    s->world = dWorldCreate();
    /* A simple space: with about twenty geoms it is as fast as a hash space
     * and its pair order, hence the simulation, is deterministic. */
    s->space = dSimpleSpaceCreate(0);
    s->ray_space = dSimpleSpaceCreate(0);
    s->contacts = dJointGroupCreate(0);
    if (!s->world || !s->space || !s->ray_space || !s->contacts)
        return -1;
    dWorldSetGravity(s->world, 0, 0, -9.81);
    dWorldSetERP(s->world, 0.2);
    dWorldSetCFM(s->world, 1e-6);
    dWorldSetQuickStepNumIterations(s->world, 10);
    dWorldSetContactMaxCorrectingVel(s->world, 0.5);
    dWorldSetContactSurfaceLayer(s->world, 0.0002);
    /* The belt runs from the feed upstream of the cell to its end at
     * SIM_BELT_X_MAX, where onions fall into the catch area. */
    s->belt = add_static_box(s, 0.5 * (SIM_FEED_X_MIN + SIM_BELT_X_MAX), 0.0,
                             SIM_BELT_TOP - 0.5 * BELT_THICK, SIM_BELT_X_MAX - SIM_FEED_X_MIN,
                             2 * SIM_BELT_HALF_WIDTH, BELT_THICK, CAT_BELT);
    /* Floor, the table under the arm and the bin, the arm's pedestal, and
     * the catch area: a tray below the belt's end with three walls. */
    dGeomID floor_plane = dCreatePlane(s->space, 0, 0, 1, 0);
    dGeomSetCategoryBits(floor_plane, CAT_STATIC);
    dGeomSetCollideBits(floor_plane, COLL_WORLD);
    add_static_box(s, -0.15, -0.53, TABLE_TOP - 0.02, 1.2, 0.62, 0.04, CAT_STATIC);
    add_static_box(s, ARM_BX, ARM_BY, 0.5 * (TABLE_TOP + ARM_BZ), 0.14, 0.14, ARM_BZ - TABLE_TOP - 0.002,
                   CAT_STATIC);
    add_static_box(s, CATCH_X0 + 0.5 * CATCH_LEN, 0.0, CATCH_FLOOR - 0.01, CATCH_LEN, 0.5, 0.02, CAT_STATIC);
    add_static_box(s, CATCH_X0 + CATCH_LEN + 0.005, 0.0, 0.5 * (CATCH_FLOOR + CATCH_TOP), 0.01, 0.5,
                   CATCH_TOP - CATCH_FLOOR, CAT_STATIC);
    add_static_box(s, CATCH_X0 + 0.5 * CATCH_LEN, -0.255, 0.5 * (CATCH_FLOOR + CATCH_TOP), CATCH_LEN, 0.01,
                   CATCH_TOP - CATCH_FLOOR, CAT_STATIC);
    add_static_box(s, CATCH_X0 + 0.5 * CATCH_LEN, 0.255, 0.5 * (CATCH_FLOOR + CATCH_TOP), CATCH_LEN, 0.01,
                   CATCH_TOP - CATCH_FLOOR, CAT_STATIC);
    const double wall = 0.01, hz = 0.5 * (BIN_TOP - BIN_FLOOR);
    add_static_box(s, BIN_X, BIN_Y, BIN_FLOOR - 0.01, 2 * BIN_HX + 2 * wall, 2 * BIN_HY + 2 * wall,
                   0.02, CAT_BIN);
    add_static_box(s, BIN_X - BIN_HX - 0.5 * wall, BIN_Y, BIN_FLOOR + hz, wall, 2 * BIN_HY, 2 * hz, CAT_BIN);
    add_static_box(s, BIN_X + BIN_HX + 0.5 * wall, BIN_Y, BIN_FLOOR + hz, wall, 2 * BIN_HY, 2 * hz, CAT_BIN);
    add_static_box(s, BIN_X, BIN_Y - BIN_HY - 0.5 * wall, BIN_FLOOR + hz, 2 * BIN_HX + 2 * wall, wall, 2 * hz, CAT_BIN);
    add_static_box(s, BIN_X, BIN_Y + BIN_HY + 0.5 * wall, BIN_FLOOR + hz, 2 * BIN_HX + 2 * wall, wall, 2 * hz, CAT_BIN);
    s->ray = dCreateRay(s->ray_space, 3.0);
    dGeomSetCategoryBits(s->ray, CAT_RAY);
    dGeomSetCollideBits(s->ray, COLL_RAY);
    dGeomRaySetClosestHit(s->ray, 1);
    build_arm(s);
    feed_layout(s);
    spawn_batch(s, 1);
    return 0;
}

sim_t *sim_create(const sim_config_t *cfg)
{
    char err[128];
    if (!cfg || sim_config_validate(cfg, err, sizeof err) != 0)
        return NULL;
    sim_t *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    s->cfg = *cfg;
    s->map = sim_octomap_create(cfg->octomap_resolution);
    const int nx = (int)ceil((MAP_X1 - MAP_X0) / cfg->octomap_resolution) + 1;
    const int ny = (int)ceil((MAP_Y1 - MAP_Y0) / cfg->octomap_resolution) + 1;
    s->ray_hits_cap = nx * ny;
    s->ray_hits = malloc(sizeof(double) * 3 * (size_t)s->ray_hits_cap);
    s->map_bytes = malloc(MEMTIRL_WORKSPACE_OCTOMAP_T_MAX_BYTES);
    if (!s->map || !s->ray_hits || !s->map_bytes || build_world(s, cfg->seed) != 0) {
        sim_destroy(s);
        return NULL;
    }
    s->run_id = 1;
    sim_update_octomap(s);
    return s;
}

void sim_destroy(sim_t *s)
{
    if (!s)
        return;
    destroy_world(s);
    sim_octomap_destroy(s->map);
    free(s->ray_hits);
    free(s->map_bytes);
    free(s);
}

int sim_reset(sim_t *s, uint64_t seed)
{
    if (build_world(s, seed) != 0)
        return -1;
    s->run_id++;
    sim_update_octomap(s);
    return 0;
}

/* ---- overhead depth camera and the workspace map ------------------------ */
typedef struct ray_query {
    double best;
    int hit;
} ray_query_t;

static void ray_cb(void *data, dGeomID o1, dGeomID o2)
{
    ray_query_t *rq = data;
    dContactGeom c;
    if (dCollide(o1, o2, 1, &c, sizeof c) > 0 && c.depth < rq->best) {
        rq->best = c.depth;
        rq->hit = 1;
    }
}

/* Casts one ray from o along unit d; returns the hit distance or -1. */
static double cast_ray(sim_t *s, const double o[3], const double d[3], double len)
{
    dGeomRaySetLength(s->ray, len);
    dGeomRaySet(s->ray, o[0], o[1], o[2], d[0], d[1], d[2]);
    ray_query_t rq = {len + 1.0, 0};
    dSpaceCollide2(s->ray, (dGeomID)s->space, &rq, ray_cb);
    return rq.hit ? rq.best : -1.0;
}

int sim_update_octomap(sim_t *s)
{
    const double res = s->cfg.octomap_resolution;
    const double o[3] = {OVERHEAD_X, OVERHEAD_Y, OVERHEAD_Z};
    int n = 0;
    /* One pixel per map cell at table height: the depth image's footprint
     * matches the map resolution, so every surface voxel is seen once. */
    for (double x = MAP_X0 + 0.5 * res; x < MAP_X1; x += res) {
        for (double y = MAP_Y0 + 0.5 * res; y < MAP_Y1; y += res) {
            double d[3] = {x - o[0], y - o[1], SIM_BELT_TOP - o[2]};
            const double L = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            for (int k = 0; k < 3; ++k)
                d[k] /= L;
            const double len = (o[2] - MAP_Z0) / -d[2];
            const double dist = cast_ray(s, o, d, len);
            if (dist < 0 || n >= s->ray_hits_cap)
                continue;
            /* Step a quarter voxel into the surface so the hit lands in the
             * voxel of the surface, not the free one above it. */
            const double t = dist + 0.25 * res;
            const double px = o[0] + t * d[0], py = o[1] + t * d[1], pz = o[2] + t * d[2];
            if (pz < MAP_Z0 || pz > MAP_Z1)
                continue;
            s->ray_hits[3 * n] = px, s->ray_hits[3 * n + 1] = py, s->ray_hits[3 * n + 2] = pz;
            n++;
        }
    }
    sim_octomap_clear(s->map);
    if (sim_octomap_insert_hits(s->map, s->ray_hits, n) != 0)
        return -1;
    s->counters.octomap_updates++;
    s->map_valid = 0;
    s->events |= SIM_EV_OCTOMAP;
    return 0;
}

const memtirl_workspace_octomap_t *sim_octomap_message(sim_t *s)
{
    if (!s->map_valid) {
        size_t len = 0;
        if (sim_octomap_write(s->map, s->map_bytes, MEMTIRL_WORKSPACE_OCTOMAP_T_MAX_BYTES, &len) != 0)
            return NULL;
        memset(&s->map_msg, 0, sizeof s->map_msg);
        s->map_msg.run_id = s->run_id;
        s->map_msg.resolution = s->cfg.octomap_resolution;
        s->map_msg.min_corner[0] = MAP_X0, s->map_msg.min_corner[1] = MAP_Y0, s->map_msg.min_corner[2] = MAP_Z0;
        s->map_msg.max_corner[0] = MAP_X1, s->map_msg.max_corner[1] = MAP_Y1, s->map_msg.max_corner[2] = MAP_Z1;
        s->map_msg.num_bytes = (int32_t)len;
        s->map_msg.data = s->map_bytes;
        s->map_valid = 1;
    }
    return &s->map_msg;
}

int sim_write_octomap_file(const sim_t *s, const char *path)
{
    return sim_octomap_write_file(s->map, path);
}

int sim_add_obstacle(sim_t *s, double x, double y, double sx, double sy, double sz)
{
    if (s->nobst >= SIM_MAX_OBSTACLES || !(sx > 0 && sy > 0 && sz > 0))
        return -1;
    dGeomID g = dCreateBox(s->space, sx, sy, sz);
    dGeomSetPosition(g, x, y, SIM_BELT_TOP + 0.5 * sz);
    dGeomSetCategoryBits(g, CAT_OBST);
    dGeomSetCollideBits(g, COLL_WORLD);
    s->obst[s->nobst++].geom = g;
    return 0;
}

/* ---- sensing ------------------------------------------------------------ */
/* Share of onion o's blemish cap whose outward normal makes cos >= view_cos
 * with the direction to a camera at cam. */
static double cap_visible(const onion_t *o, const double cam[3], double view_cos)
{
    const dReal *p = dBodyGetPosition(o->body);
    const dReal *R = dBodyGetRotation(o->body); /* row-major 3x4 */
    double v[3] = {cam[0] - p[0], cam[1] - p[1], cam[2] - p[2]};
    const double L = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int k = 0; k < 3; ++k)
        v[k] /= L;
    /* Camera direction in the body frame: R^T v. */
    const double vb[3] = {R[0] * v[0] + R[4] * v[1] + R[8] * v[2],
                          R[1] * v[0] + R[5] * v[1] + R[9] * v[2],
                          R[2] * v[0] + R[6] * v[1] + R[10] * v[2]};
    int seen = 0;
    for (int i = 0; i < CAP_POINTS; ++i)
        if (o->cap_pts[i][0] * vb[0] + o->cap_pts[i][1] * vb[1] + o->cap_pts[i][2] * vb[2] >= view_cos)
            seen++;
    return (double)seen / CAP_POINTS;
}

static uint64_t cap_seen_mask(const onion_t *o, const double cam[3], double view_cos)
{
    const dReal *p = dBodyGetPosition(o->body);
    const dReal *R = dBodyGetRotation(o->body);
    double v[3] = {cam[0] - p[0], cam[1] - p[1], cam[2] - p[2]};
    const double L = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int k = 0; k < 3; ++k)
        v[k] /= L;
    const double vb[3] = {R[0] * v[0] + R[4] * v[1] + R[8] * v[2],
                          R[1] * v[0] + R[5] * v[1] + R[9] * v[2],
                          R[2] * v[0] + R[6] * v[1] + R[10] * v[2]};
    uint64_t m = 0;
    for (int i = 0; i < CAP_POINTS; ++i)
        if (o->cap_pts[i][0] * vb[0] + o->cap_pts[i][1] * vb[1] + o->cap_pts[i][2] * vb[2] >= view_cos)
            m |= (uint64_t)1 << i;
    return m;
}

static int pickable_soon(const sim_t *s, const onion_t *o);
static int on_conveyor(const onion_t *o);

/* A listed onion stays on the list while a pick can still reach it. */
static int listable(const sim_t *s, const onion_t *o) { return on_conveyor(o) && pickable_soon(s, o); }

/* On the belt inside the work cell, of a batch not yet resolved. */
static int on_conveyor(const onion_t *o)
{
    return o->alive && o->listed && !o->retired &&
           (o->location == MEMTIRL_ONION_T_LOCATION_ON_CONVEYOR || o->location == MEMTIRL_ONION_T_LOCATION_PLACED);
}

/* The overhead camera after a roll: every onion on the belt not already
 * judged by close inspection gets a new prediction; the list is rebuilt. */
static void roll_predict(sim_t *s)
{
    const double cam[3] = {OVERHEAD_X, OVERHEAD_Y, OVERHEAD_Z};
    s->list_len = 0;
    for (int i = 0; i < s->nonions; ++i) {
        onion_t *o = &s->onions[i];
        if (!on_conveyor(o) || o->pred_source == PRED_SRC_INSPECT)
            continue;
        /* Draw both noise numbers for every onion so the stream does not
         * depend on the outcome. */
        const double u_miss = om_rng_uniform(&s->rng), u_fp = om_rng_uniform(&s->rng);
        int seen = 0;
        if (o->blemished)
            seen = cap_visible(o, cam, s->cfg.roll_view_cos) >= s->cfg.roll_min_visible &&
                   u_miss >= s->cfg.roll_miss_rate;
        const int fp = u_fp < s->cfg.roll_false_positive_rate;
        o->prediction = (seen || fp) ? MEMTIRL_ONION_T_PREDICTION_BLEMISHED : MEMTIRL_ONION_T_PREDICTION_UNBLEMISHED;
        o->pred_source = PRED_SRC_ROLL;
        o->was_inspected = 1;
    }
    /* Ordered downstream first: those leave the reachable window first. The
     * list holds only onions a pick can still reach (listable()). */
    for (int i = 0; i < s->nonions; ++i) {
        onion_t *o = &s->onions[i];
        if (listable(s, o) && o->prediction == MEMTIRL_ONION_T_PREDICTION_BLEMISHED)
            s->list[s->list_len++] = o->id;
    }
    for (int i = 1; i < s->list_len; ++i) {
        int32_t id = s->list[i];
        double xi = dBodyGetPosition(find_onion(s, id)->body)[0];
        int j = i - 1;
        while (j >= 0 && dBodyGetPosition(find_onion(s, s->list[j])->body)[0] < xi) {
            s->list[j + 1] = s->list[j];
            j--;
        }
        s->list[j + 1] = id;
    }
    s->roll_done = 1;
    s->list_focus = -1;
    /* The MDP's roll ends with the head of the list in focus. */
    if (s->list_len > 0)
        s->focus = s->list[0];
}

double sim_onion_visible_blemish(const sim_t *s, int32_t id)
{
    const onion_t *o = find_onion(s, id);
    if (!o || !o->alive || !o->blemished)
        return 0.0;
    const double cam[3] = {OVERHEAD_X, OVERHEAD_Y, OVERHEAD_Z};
    return cap_visible(o, cam, s->cfg.roll_view_cos);
}

/* ---- contacts ------------------------------------------------------------ */
static void near_cb(void *data, dGeomID g1, dGeomID g2)
{
    sim_t *s = data;
    dBodyID b1 = dGeomGetBody(g1), b2 = dGeomGetBody(g2);
    if (b1 && b2 && dAreConnectedExcluding(b1, b2, dJointTypeContact))
        return;
    /* A sleeping onion needs no contact with the static world or another
     * sleeper: it is not integrated. */
    if ((!b1 || !dBodyIsEnabled(b1)) && (!b2 || !dBodyIsEnabled(b2)))
        return;
    const unsigned long c1 = dGeomGetCategoryBits(g1), c2 = dGeomGetCategoryBits(g2);
    const unsigned long both = c1 | c2;
    dContact con[4];
    memset(con, 0, sizeof con);
    const int n = dCollide(g1, g2, 4, &con[0].geom, sizeof(dContact));
    if (n <= 0)
        return;
    const unsigned long world_cats = CAT_BELT | CAT_STATIC | CAT_BIN | CAT_OBST;
    /* A held onion may touch the belt (grasp, place); anything else the
     * gripper or its load touches is a collision. */
    if (((both & CAT_PALM) && (both & world_cats)) ||
        ((both & CAT_HELD) && (both & (world_cats & ~(unsigned long)CAT_BELT))))
        s->arm_hit = 1;
    if ((both & CAT_UPPER) && (both & (CAT_PALM | CAT_HELD)))
        s->arm_hit = 2; /* the arm folded into itself */
    for (int i = 0; i < n; ++i) {
        dSurfaceParameters *sp = &con[i].surface;
        if ((both & CAT_BELT) && (both & (CAT_ONION | CAT_HELD))) {
            /* The belt is a static box whose surface moves: contact motion
             * along +x, and rolling friction so that the onion is carried
             * rather than spun (without it a sphere rolls at 2/7 belt speed). */
            sp->mode = dContactFDir1 | dContactMotion1 | dContactRolling | dContactApprox1;
            sp->mu = 1.0;
            sp->motion1 = (g1 == s->belt) ? -s->cfg.belt_speed : s->cfg.belt_speed;
            sp->rho = sp->rho2 = 0.02;
            sp->rhoN = 0.01;
            con[i].fdir1[0] = 1, con[i].fdir1[1] = 0, con[i].fdir1[2] = 0;
        } else if ((both & CAT_PALM) && (both & CAT_HELD)) {
            /* The cup's rim under suction: stiff (k = 20 kN/m, c = 40 N s/m)
             * and grippy, so that the pull holds the onion by friction. */
            const double h = s->cfg.step, kp = 20000.0, kd = 40.0;
            sp->mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
            sp->mu = 1.5;
            sp->soft_erp = h * kp / (h * kp + kd);
            sp->soft_cfm = 1.0 / (h * kp + kd);
        } else if ((both & CAT_PALM) && (both & CAT_ONION)) {
            /* The palm's rubber pad: soft (k = 400 N/m, c = 8 N s/m) so that
             * pressing an onion a few millimetres gives a gentle, grippy force. */
            const double h = s->cfg.step, kp = 400.0, kd = 8.0;
            sp->mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
            sp->mu = 1.5;
            sp->soft_erp = h * kp / (h * kp + kd);
            sp->soft_cfm = 1.0 / (h * kp + kd);
        } else {
            sp->mode = dContactApprox1;
            sp->mu = 0.6;
        }
        dJointID j = dJointCreateContact(s->world, s->contacts, &con[i]);
        dJointAttach(j, b1, b2);
    }
}

/* ---- macro-actions ---------------------------------------------------- */
static void set_result(sim_t *s, int64_t id, int action, int32_t target, int status,
                       const char *detail, double duration)
{
    memset(&s->result, 0, sizeof s->result);
    snprintf(s->result_detail, sizeof s->result_detail, "%s", detail ? detail : "");
    s->result.run_id = s->run_id;
    s->result.command_id = id;
    s->result.action = (int8_t)action;
    s->result.target_onion = target;
    s->result.status = (int8_t)status;
    s->result.detail = s->result_detail;
    s->result.duration = duration;
}

static void arm_hold(sim_t *s)
{
    /* Hold where the arm is now: the reference becomes the measured pose. */
    double p[3];
    sim_arm_fk(s->arm.q, p);
    memcpy(s->pref, p, sizeof p);
    memcpy(s->qref, s->arm.q, sizeof s->qref);
    s->rollref = s->arm.q[4] + s->arm.q[0] + M_PI / 2;
}

static void finish_active(sim_t *s, int status, const char *why)
{
    set_result(s, s->cmd_id, s->cmd_action, s->cmd_target, status, why, s->t - s->cmd_start);
    if (status == MEMTIRL_ARM_RESULT_T_STATUS_OK)
        s->counters.actions_succeeded++;
    else
        s->counters.actions_failed++;
    if (status == MEMTIRL_ARM_RESULT_T_STATUS_COLLISION)
        s->counters.collisions++;
    s->busy = 0;
    s->nsegs = s->iseg = 0;
    s->events |= SIM_EV_RESULT | SIM_EV_WORLD_STATE;
}

static void fail_active(sim_t *s, int status, const char *why)
{
    arm_hold(s);
    finish_active(s, status, why);
}

static void plan_clear(sim_t *s)
{
    s->nsegs = 0;
    s->iseg = 0;
    s->seg_started = 0;
}

static seg_t *plan_add(sim_t *s, int kind)
{
    if (s->nsegs >= MAX_SEGS)
        return NULL;
    seg_t *g = &s->segs[s->nsegs++];
    memset(g, 0, sizeof *g);
    g->kind = kind;
    return g;
}

static void plan_move(sim_t *s, double x, double y, double z, int track)
{
    seg_t *g = plan_add(s, SEG_MOVE);
    if (g)
        g->goal[0] = x, g->goal[1] = y, g->goal[2] = z, g->track = track;
}

static void plan_dwell(sim_t *s, double d, int event)
{
    seg_t *g = plan_add(s, SEG_DWELL);
    if (g)
        g->dwell = d, g->event = event;
}

/* Height at which the gripper may travel from a to b: above the known belt
 * plus onions, and, with the map, above everything the depth camera saw
 * along the way; a held onion hangs 2r below the palm. */
static double transit_height(sim_t *s, const double a[3], const double b[3], int held)
{
    const double hang = held ? 2 * SIM_ONION_RADIUS : 0.0;
    double z = SIM_BELT_TOP + 2 * SIM_ONION_RADIUS + CLEAR_MARGIN + hang;
    if (s->cfg.plan_with_octomap) {
        const double radius = hypot(PALM_HX, PALM_HY) + 0.01;
        const double top = sim_octomap_max_z_near_segment(s->map, a[0], a[1], b[0], b[1], radius,
                                                           MAP_Z0, MAP_Z1);
        if (top > -1e8)
            z = fmax(z, top + CLEAR_MARGIN + hang);
    }
    return fmax(z, fmin(a[2], b[2]));
}

/* Up, across at the transit height, down. The last two legs may track the
 * target onion (goal relative to its centre). */
static void plan_transit(sim_t *s, const double from[3], const double to[3], int held, int track,
                         const double track_off[3])
{
    /* A straight line across the arm's own base would leave the reach
     * (the wrist cannot pass over the shoulder): go round through home. */
    {
        const double dx = to[0] - from[0], dy = to[1] - from[1], L2 = dx * dx + dy * dy;
        double t = L2 > 0 ? ((ARM_BX - from[0]) * dx + (ARM_BY - from[1]) * dy) / L2 : 0.0;
        t = clampd(t, 0.0, 1.0);
        if (hypot(from[0] + t * dx - ARM_BX, from[1] + t * dy - ARM_BY) < 0.2 &&
            hypot(from[0] - HOME_X, from[1] - HOME_Y) > 0.05 && hypot(to[0] - HOME_X, to[1] - HOME_Y) > 0.05) {
            const double zv = transit_height(s, from, to, held);
            const double via[3] = {HOME_X, HOME_Y, fmax(zv, fmin(from[2], to[2]))};
            plan_transit(s, from, via, held, 0, NULL);
            plan_transit(s, via, to, held, track, track_off);
            return;
        }
    }
    const double zh = transit_height(s, from, to, held);
    if (from[2] < zh - 1e-3)
        plan_move(s, from[0], from[1], zh, 0);
    if (track) {
        plan_move(s, track_off[0], track_off[1], zh, 2); /* 2: absolute z */
        plan_move(s, track_off[0], track_off[1], track_off[2], 1);
    } else {
        plan_move(s, to[0], to[1], zh, 0);
        if (fabs(to[2] - zh) > 1e-3)
            plan_move(s, to[0], to[1], to[2], 0);
    }
}

static void goal_of(const sim_t *s, const seg_t *g, double out[3])
{
    memcpy(out, g->goal, sizeof g->goal);
    if (g->track) {
        const onion_t *o = find_onion(s, s->cmd_target);
        if (o && o->alive) {
            const dReal *p = dBodyGetPosition(o->body);
            out[0] = p[0] + g->goal[0];
            out[1] = p[1] + g->goal[1];
            out[2] = g->track == 2 ? g->goal[2] : p[2] + g->goal[2];
        }
    }
}

/* Duration of a Cartesian segment from the speed limits: the smoothstep
 * profile peaks at 1.5x the mean rate, which must respect both the gripper's
 * Cartesian limit and every joint's velocity limit. */
static double segment_duration(sim_t *s, const double p0[3], double r0, const double p1[3], double r1)
{
    const double L = sqrt((p1[0] - p0[0]) * (p1[0] - p0[0]) + (p1[1] - p0[1]) * (p1[1] - p0[1]) +
                          (p1[2] - p0[2]) * (p1[2] - p0[2]));
    double T = L / s->cfg.cartesian_speed;
    double qa[NJ], qb[NJ];
    memcpy(qa, s->qref, sizeof qa);
    double travel[NJ] = {0};
    const int K = 8;
    for (int k = 1; k <= K; ++k) {
        const double f = (double)k / K;
        const double p[3] = {p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1]), p0[2] + f * (p1[2] - p0[2])};
        if (ik_near(p, r0 + f * (r1 - r0), qa, qb) != 0)
            return -1.0;
        for (int j = 0; j < NJ; ++j)
            travel[j] += fabs(qb[j] - qa[j]);
        memcpy(qa, qb, sizeof qa);
    }
    for (int j = 0; j < NJ; ++j)
        T = fmax(T, travel[j] / s->arm.vmax[j]);
    return fmax(1.5 * T, 0.05);
}

static int reachable(const double p[3])
{
    double q[NJ];
    return sim_arm_ik(p, 0.0, q) == 0;
}

static void current_pref(const sim_t *s, double p[3]) { memcpy(p, s->pref, 3 * sizeof(double)); }

/* Palm bottom (the suction cup) above the onion's centre when it grasps:
 * pressed 1 mm into the onion's top. */
static double grasp_offset(void) { return SIM_ONION_RADIUS - 0.001; }

/* The pose of each gripper class, for the transit planner. */
static void pose_home(double p[3]) { p[0] = HOME_X, p[1] = HOME_Y, p[2] = HOME_Z; }
static void pose_inspect(double p[3]) { p[0] = INSPECT_X, p[1] = INSPECT_Y, p[2] = INSPECT_Z; }
static void pose_bin(double p[3]) { p[0] = BIN_X, p[1] = BIN_Y, p[2] = BIN_TOP + 2 * SIM_ONION_RADIUS + 0.08; }

static int onion_is_reachable(const onion_t *o)
{
    const dReal *p = dBodyGetPosition(o->body);
    const double g[3] = {p[0], p[1], p[2] + grasp_offset()};
    const double g2[3] = {p[0] + 0.01, p[1], p[2] + grasp_offset() + 0.12};
    return reachable(g) && reachable(g2);
}

/* In reach now and still after a pick's approach (8 s of belt travel),
 * before the belt's end. */
static int pickable_soon(const sim_t *s, const onion_t *o)
{
    const dReal *pc = dBodyGetPosition(o->body);
    const double ahead = pc[0] + 8.0 * s->cfg.belt_speed;
    const double g[3] = {ahead, pc[1], pc[2] + grasp_offset()};
    return onion_is_reachable(o) && ahead < SIM_BELT_X_MAX - SIM_ONION_RADIUS && reachable(g);
}

/* Free now and when the arm gets there (4 s of belt travel later). */
static int place_spot_free(const sim_t *s, double x, double y, int32_t self)
{
    if (x > SIM_BELT_X_MAX - 0.1 || x < SIM_BELT_X_MIN + 0.05 || fabs(y) > SIM_BELT_HALF_WIDTH - 0.04)
        return 0;
    for (int i = 0; i < s->nonions; ++i) {
        const onion_t *o = &s->onions[i];
        if (o->id == self || !on_conveyor(o))
            continue;
        const dReal *p = dBodyGetPosition(o->body);
        const double later = p[0] + 4.0 * s->cfg.belt_speed;
        if (hypot(p[0] - x, p[1] - y) < 2 * SIM_ONION_RADIUS + 0.02 ||
            hypot(later - x, p[1] - y) < 2 * SIM_ONION_RADIUS + 0.02)
            return 0;
    }
    return 1;
}

static int start_pick(sim_t *s, onion_t *o)
{
    double from[3];
    current_pref(s, from);
    const dReal *p = dBodyGetPosition(o->body);
    const double off[3] = {0, 0, grasp_offset()};
    const double above[3] = {p[0], p[1], p[2] + grasp_offset()};
    plan_clear(s);
    plan_transit(s, from, above, 0, 1, off);
    plan_dwell(s, 0.25, EV_GRASP);
    double home[3], lift[3] = {p[0], p[1], 0};
    pose_home(home);
    lift[2] = transit_height(s, above, home, 1);
    plan_move(s, p[0], p[1], lift[2], 1 + 1); /* straight up above the grasp spot */
    s->segs[s->nsegs - 1].track = 0;
    /* The lift must not track an onion we already hold: goal set at start. */
    s->segs[s->nsegs - 1].goal[0] = NAN;
    plan_transit(s, lift, home, 1, 0, NULL);
    return 0;
}

static void start_roll(sim_t *s)
{
    double from[3];
    current_pref(s, from);
    plan_clear(s);
    const double zr = SIM_BELT_TOP + 2 * SIM_ONION_RADIUS - ROLL_PRESS;
    const double zup = zr + 0.05;
    /* One pass along the belt over both rows of onions: under the flat palm
     * an onion rolls at half the palm's speed, so it turns by about
     * (palm length) / r while the palm passes over it. */
    double last[3];
    memcpy(last, from, sizeof last);
    double xmin = 1e9, xmax = -1e9;
    for (int i = 0; i < s->nonions; ++i) {
        const onion_t *o = &s->onions[i];
        if (!on_conveyor(o))
            continue;
        const dReal *p = dBodyGetPosition(o->body);
        xmin = fmin(xmin, p[0]);
        xmax = fmax(xmax, p[0]);
    }
    if (xmin < xmax + 1.0) {
        const double x0 = xmin - SIM_ONION_RADIUS - PALM_HX - 0.01;
        const double x1 = fmin(xmax + 2 * PALM_HX + 0.02, SIM_BELT_X_MAX - PALM_HX);
        const double start[3] = {x0, 0.0, zup};
        plan_transit(s, last, start, 0, 0, NULL);
        plan_move(s, x0, 0.0, zr, 0);
        plan_move(s, x1, 0.0, zr, 0);
        plan_move(s, x1, 0.0, zup, 0);
        last[0] = x1, last[1] = 0.0, last[2] = zup;
    }
    plan_transit(s, last, from, 0, 0, NULL);
    plan_dwell(s, 0.3, EV_ROLL);
}

int sim_command(sim_t *s, int64_t id, int action, int32_t target, memtirl_arm_result_t *res)
{
    s->counters.commands_received++;
#define ANSWER(status, why)                                                                        \
    do {                                                                                           \
        set_result(s, id, action, target, (status), (why), 0.0);                                   \
        if ((status) == MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND)                               \
            s->counters.commands_rejected++;                                                       \
        else if ((status) == MEMTIRL_ARM_RESULT_T_STATUS_OK)                                       \
            s->counters.actions_succeeded++;                                                       \
        else if ((status) != MEMTIRL_ARM_RESULT_T_STATUS_BUSY)                                     \
            s->counters.actions_failed++;                                                          \
        if (res)                                                                                   \
            *res = s->result;                                                                      \
        return 1;                                                                                  \
    } while (0)
    if (action < 0 || action >= MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS)
        ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "unknown action");
    if (s->busy)
        ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_BUSY, "a macro-action is running");
    if (target < -1 || target >= s->next_onion_id)
        ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "no such onion");
    onion_t *o = target >= 0 ? find_onion(s, target) : NULL;
    if (target >= 0 && !o)
        ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "onion of an earlier batch");
    onion_t *held = s->held >= 0 ? find_onion(s, s->held) : NULL;

    switch (action) {
    case MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION: {
        if (held)
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "holding an onion");
        if (!o) {
            /* Choose the most downstream onion never claimed, preferring
             * those no camera has judged yet. */
            double best = -1e9;
            for (int i = 0; i < s->nonions; ++i) {
                onion_t *c = &s->onions[i];
                if (!on_conveyor(c) || c->location != MEMTIRL_ONION_T_LOCATION_ON_CONVEYOR || c->claimed ||
                    !pickable_soon(s, c))
                    continue;
                const double score = dBodyGetPosition(c->body)[0] +
                                     (c->prediction == MEMTIRL_ONION_T_PREDICTION_UNKNOWN ? 10.0 : 0.0);
                if (score > best) {
                    best = score;
                    o = c;
                }
            }
            if (!o)
                ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "no unclaimed onion on the conveyor");
            target = o->id;
        } else if (!on_conveyor(o)) {
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "onion not on the conveyor");
        }
        o->claimed = 1;
        s->focus = o->id;
        ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_OK, "");
    }
    case MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEXT_IN_LIST: {
        if (held)
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "holding an onion");
        if (!s->roll_done)
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "no list: roll first");
        /* Prune what left the belt since the roll. */
        int k = 0;
        for (int i = 0; i < s->list_len; ++i) {
            onion_t *c = find_onion(s, s->list[i]);
            if (c && listable(s, c))
                s->list[k++] = s->list[i];
        }
        s->list_len = k;
        if (s->list_len == 0) {
            /* As in the MDP: claiming from an empty list discards it, so
             * that the next roll starts a new one. */
            s->roll_done = 0;
            s->list_focus = -1;
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_OK, "list empty: list discarded");
        }
        int idx = 0;
        if (o) {
            idx = -1;
            for (int i = 0; i < s->list_len; ++i)
                if (s->list[i] == o->id)
                    idx = i;
            if (idx < 0)
                ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "onion not in the list");
        }
        target = s->list[idx];
        memmove(&s->list[idx], &s->list[idx + 1], sizeof(int32_t) * (size_t)(s->list_len - idx - 1));
        s->list_len--;
        s->list_focus = target;
        s->focus = target;
        find_onion(s, target)->claimed = 1;
        ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_OK, "");
    }
    case MEMTIRL_ARM_COMMAND_T_ACTION_PICK: {
        if (held)
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "already holding an onion");
        if (!o) {
            o = s->focus >= 0 ? find_onion(s, s->focus) : NULL;
            if (!o)
                ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "no target and no claimed onion");
            target = o->id;
        }
        if (!on_conveyor(o))
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "onion not on the conveyor");
        if (!onion_is_reachable(o))
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE, "onion out of the arm's reach");
        /* Picking a listed onion claims it, as the MDP's roll puts the head
         * of its list in focus without a ClaimNextInList: the list then
         * stays not-empty until this onion is in the bin. */
        for (int i = 0; i < s->list_len; ++i) {
            if (s->list[i] == target) {
                memmove(&s->list[i], &s->list[i + 1], sizeof(int32_t) * (size_t)(s->list_len - i - 1));
                s->list_len--;
                s->list_focus = target;
                break;
            }
        }
        s->cmd_target = target;
        start_pick(s, o);
        break;
    }
    case MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING:
    case MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_ON_CONVEYOR:
    case MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN: {
        if (!held)
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "not holding an onion");
        if (o && o != held)
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "target is not the held onion");
        target = held->id;
        s->cmd_target = target;
        double from[3], to[3];
        current_pref(s, from);
        plan_clear(s);
        if (action == MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING) {
            pose_inspect(to);
            if (hypot(from[0] - to[0], from[1] - to[1]) > 1e-3 || fabs(from[2] - to[2]) > 1e-3)
                plan_transit(s, from, to, 1, 0, NULL);
            /* Turn the onion a full turn in front of the camera. */
            seg_t *g = plan_add(s, SEG_MOVE);
            if (g) {
                memcpy(g->goal, to, sizeof to);
                /* Turning back the way the last turn came keeps the roll
                 * within its limits. */
                g->droll = s->qref[4] > 0 ? -2 * M_PI : 2 * M_PI;
                g->sample_views = 1;
            }
            plan_dwell(s, 0.05, EV_INSPECT);
        } else if (action == MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN) {
            pose_bin(to);
            plan_transit(s, from, to, 1, 0, NULL);
            plan_dwell(s, 0.2, EV_RELEASE_BIN);
            plan_dwell(s, 0.5, EV_BIN_CHECK);
        } else {
            /* Back where it was picked, carried on by the belt since, but
             * never past 10 cm before the belt's end. */
            double x = fmin(held->pick_xy[0] + s->cfg.belt_speed * (s->t - held->pick_time),
                            SIM_BELT_X_MAX - 0.1);
            double y = held->pick_xy[1];
            const double cand[5][2] = {{0, 0}, {-0.08, 0}, {0.08, 0}, {0, -2 * y}, {-0.16, 0}};
            int ok = 0;
            for (int c = 0; c < 5 && !ok; ++c)
                if (place_spot_free(s, x + cand[c][0], y + cand[c][1], held->id)) {
                    x += cand[c][0], y += cand[c][1];
                    ok = 1;
                }
            to[0] = x, to[1] = y, to[2] = SIM_BELT_TOP + 2 * SIM_ONION_RADIUS + 0.006;
            if (!reachable(to))
                ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE, "place spot out of reach");
            plan_transit(s, from, to, 1, 0, NULL);
            plan_dwell(s, 0.15, EV_RELEASE_PLACE);
            plan_move(s, to[0], to[1], to[2] + 0.05, 0);
        }
        break;
    }
    case MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING: {
        if (held)
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "holding an onion");
        int any = 0;
        for (int i = 0; i < s->nonions; ++i)
            any |= on_conveyor(&s->onions[i]);
        if (!any)
            ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "no onion on the conveyor");
        s->cmd_target = -1;
        target = -1;
        start_roll(s);
        break;
    }
    default:
        ANSWER(MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "unknown action");
    }
#undef ANSWER
    s->busy = 1;
    s->cmd_id = id;
    s->cmd_action = action;
    s->cmd_start = s->t;
    s->max_z = s->pref[2];
    s->seg_started = 0;
    return 0;
}

/* Fires a segment's completion event; returns 0 or a failure status. */
static int fire_event(sim_t *s, int ev, const char **why)
{
    onion_t *o = find_onion(s, s->cmd_target);
    switch (ev) {
    case EV_GRASP: {
        if (!o || !on_conveyor(o)) {
            *why = "onion gone before the grasp";
            return MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE;
        }
        /* The cup seals only on an onion under its centre and touching it. */
        const dReal *pp = dBodyGetPosition(s->arm.body[NJ - 1]);
        const dReal *po = dBodyGetPosition(o->body);
        const double gap = pp[2] - 0.5 * PALM_T - (po[2] + SIM_ONION_RADIUS);
        if (hypot(pp[0] - po[0], pp[1] - po[1]) > SEAL_GRASP_R || gap > SEAL_GAP) {
            *why = "grasp missed: the suction cup found no seal";
            return MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE;
        }
        s->arm.suction = 1;
        dBodyEnable(o->body);
        o->sleeping = 0;
        dGeomSetCategoryBits(o->geom, CAT_HELD);
        dGeomSetCollideBits(o->geom, COLL_HELD);
        o->pick_xy[0] = po[0], o->pick_xy[1] = po[1];
        o->pick_time = s->t;
        s->held = o->id;
        o->location = MEMTIRL_ONION_T_LOCATION_HELD_HOME;
        /* The lift goes straight up from where the grasp happened. */
        seg_t *lift = &s->segs[s->iseg + 1];
        if (s->iseg + 1 < s->nsegs && isnan(lift->goal[0]))
            lift->goal[0] = s->pref[0], lift->goal[1] = s->pref[1];
        return 0;
    }
    case EV_RELEASE_PLACE:
    case EV_RELEASE_BIN:
        if (!o || !o->alive || s->held != o->id) {
            *why = "held onion gone";
            return MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE;
        }
        s->arm.suction = 0;
        dGeomSetCategoryBits(o->geom, CAT_ONION);
        dGeomSetCollideBits(o->geom, COLL_ONION);
        /* The onion leaves with the velocity the gripper gave it. */
        s->held = -1;
        if (ev == EV_RELEASE_PLACE)
            o->location = MEMTIRL_ONION_T_LOCATION_PLACED;
        return 0;
    case EV_BIN_CHECK: {
        if (!o || !o->alive) {
            *why = "onion gone";
            return MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE;
        }
        const dReal *p = dBodyGetPosition(o->body);
        if (fabs(p[0] - BIN_X) < BIN_HX && fabs(p[1] - BIN_Y) < BIN_HY && p[2] < BIN_TOP) {
            o->location = MEMTIRL_ONION_T_LOCATION_IN_BIN;
            let_settle(o); /* it joins the pile and leaves the dynamics at rest */
            return 0;
        }
        *why = "onion missed the bin";
        o->location = MEMTIRL_ONION_T_LOCATION_GONE;
        s->counters.onions_dropped++;
        let_settle(o);
        return MEMTIRL_ARM_RESULT_T_STATUS_COLLISION;
    }
    case EV_INSPECT: {
        if (!o || !o->alive) {
            *why = "onion gone";
            return MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE;
        }
        int seen = 0;
        for (int i = 0; i < CAP_POINTS; ++i)
            seen += (int)((s->seen_mask >> i) & 1u);
        const int geom = o->blemished && (double)seen / CAP_POINTS >= s->cfg.roll_min_visible;
        const int wrong = om_rng_uniform(&s->rng) < s->cfg.inspect_error_rate;
        const int blem = geom ^ wrong;
        o->prediction = blem ? MEMTIRL_ONION_T_PREDICTION_BLEMISHED : MEMTIRL_ONION_T_PREDICTION_UNBLEMISHED;
        o->pred_source = PRED_SRC_INSPECT;
        o->was_inspected = 1;
        o->location = MEMTIRL_ONION_T_LOCATION_IN_FRONT;
        return 0;
    }
    case EV_ROLL:
        roll_predict(s);
        return 0;
    default:
        return 0;
    }
}

static void complete_command(sim_t *s)
{
    switch (s->cmd_action) {
    case MEMTIRL_ARM_COMMAND_T_ACTION_PICK:
        s->gripper_loc = MEMTIRL_WORLD_STATE_T_GRIPPER_HOME;
        break;
    case MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING:
        s->gripper_loc = MEMTIRL_WORLD_STATE_T_GRIPPER_IN_FRONT;
        break;
    case MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_ON_CONVEYOR:
        s->gripper_loc = MEMTIRL_WORLD_STATE_T_GRIPPER_CONVEYOR;
        break;
    case MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN:
        s->gripper_loc = MEMTIRL_WORLD_STATE_T_GRIPPER_BIN;
        if (s->list_focus == s->cmd_target)
            s->list_focus = -1;
        break;
    default: /* a roll returns to where it started */
        break;
    }
    if (s->focus == s->cmd_target && s->cmd_action == MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN)
        s->focus = -1;
    finish_active(s, MEMTIRL_ARM_RESULT_T_STATUS_OK, "");
}

/* Advances the active plan by one step: the Cartesian reference, joint
 * references by IK, and motor velocity commands. */
static void arm_control(sim_t *s)
{
    const double dt = s->cfg.step;
    double qnext[NJ];
    memcpy(qnext, s->qref, sizeof qnext);
    if (s->busy) {
        if (s->t - s->cmd_start > COMMAND_TIMEOUT) {
            fail_active(s, MEMTIRL_ARM_RESULT_T_STATUS_TIMEOUT, "macro-action took too long");
            goto motors;
        }
        if (s->iseg >= s->nsegs) {
            complete_command(s);
            goto motors;
        }
        seg_t *g = &s->segs[s->iseg];
        if (g->track && s->held < 0) {
            const onion_t *tgt = find_onion(s, s->cmd_target);
            if (!tgt || !on_conveyor(tgt)) {
                fail_active(s, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "onion left the belt during the approach");
                goto motors;
            }
        }
        if (!s->seg_started) {
            s->seg_started = 1;
            s->seg_t0 = s->t;
            memcpy(s->seg_p0, s->pref, sizeof s->seg_p0);
            s->seg_roll0 = s->rollref;
            if (g->sample_views) {
                s->seen_mask = 0;
                s->next_view_sample = s->t;
            }
            if (g->kind == SEG_MOVE) {
                double p1[3];
                goal_of(s, g, p1);
                s->seg_T = segment_duration(s, s->seg_p0, s->seg_roll0, p1, s->seg_roll0 + g->droll);
                if (s->seg_T < 0) {
                    fail_active(s, MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE, "path leaves the arm's reach");
                    goto motors;
                }
                if (g->track) /* the onion moves on while we approach */
                    s->seg_T = segment_duration(s, s->seg_p0, s->seg_roll0, p1, s->seg_roll0);
            } else {
                s->seg_T = g->dwell;
            }
        }
        const double tau = (s->t + dt - s->seg_t0) / s->seg_T;
        double p1[3];
        goal_of(s, g, p1);
        if (g->kind == SEG_MOVE) {
            const double f = smooth01(tau);
            for (int k = 0; k < 3; ++k)
                s->pref[k] = s->seg_p0[k] + f * (p1[k] - s->seg_p0[k]);
            s->rollref = s->seg_roll0 + f * g->droll;
        } else if (s->iseg > 0 && s->segs[s->iseg - 1].track && s->held < 0) {
            /* Closing the fingers: stay over the onion the belt carries on. */
            double pg[3];
            goal_of(s, &s->segs[s->iseg - 1], pg);
            memcpy(s->pref, pg, sizeof pg);
        }
        if (ik_near(s->pref, s->rollref, s->qref, qnext) != 0) {
            fail_active(s, MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE, "path leaves the arm's reach");
            memcpy(qnext, s->qref, sizeof qnext);
            goto motors;
        }
        s->max_z = fmax(s->max_z, s->pref[2]);
        if (g->sample_views && s->t >= s->next_view_sample) {
            onion_t *o = find_onion(s, s->cmd_target);
            if (o && o->alive) {
                const dReal *po = dBodyGetPosition(o->body);
                const double cam[3] = {INSPECT_CAM_X, po[1], po[2]};
                s->seen_mask |= cap_seen_mask(o, cam, s->cfg.roll_view_cos);
            }
            s->next_view_sample = s->t + 0.05;
        }
        if (s->arm_hit) {
            fail_active(s, MEMTIRL_ARM_RESULT_T_STATUS_COLLISION,
                        s->arm_hit == 2 ? "the arm hit itself" : "gripper hit something in the workspace");
            memcpy(qnext, s->qref, sizeof qnext);
            goto motors;
        }
        if (tau >= 1.0) {
            /* Segment done once the joints have caught up with the reference. */
            double err = 0;
            for (int j = 0; j < NJ; ++j)
                err = fmax(err, fabs(s->arm.q[j] - qnext[j]));
            if (err < 0.01 || s->t - s->seg_t0 > s->seg_T + 1.0 || g->kind == SEG_DWELL) {
                if (err >= 0.01 && g->kind != SEG_DWELL) {
                    fail_active(s, MEMTIRL_ARM_RESULT_T_STATUS_TIMEOUT, "joints did not reach the path's end");
                    memcpy(qnext, s->qref, sizeof qnext);
                    goto motors;
                }
                const char *why = "";
                const int st = fire_event(s, g->event, &why);
                if (st) {
                    fail_active(s, st, why);
                    memcpy(qnext, s->qref, sizeof qnext);
                    goto motors;
                }
                s->iseg++;
                s->seg_started = 0;
            }
        }
    }
motors:;
    arm_t *a = &s->arm;
    /* An idle arm that has settled holds on its brakes: its bodies leave the
     * dynamics until the next command (ODE pays per body per step). */
    if (!s->busy && s->held < 0) {
        if (!a->braked && ++a->idle_steps > 200) {
            for (int j = 0; j < NJ; ++j) {
                dBodySetLinearVel(a->body[j], 0, 0, 0);
                dBodySetAngularVel(a->body[j], 0, 0, 0);
                dBodyDisable(a->body[j]);
            }
            a->braked = 1;
        }
    } else {
        a->idle_steps = 0;
        if (a->braked) {
            for (int j = 0; j < NJ; ++j)
                dBodyEnable(a->body[j]);
            a->braked = 0;
        }
    }
    for (int j = 0; j < NJ; ++j) {
        /* PI on the position error: the integral takes up what the load
         * (gravity beyond the feed-forward, a held onion) leaves. */
        const double ff = (qnext[j] - s->qref[j]) / dt, e = qnext[j] - a->q[j];
        a->ierr[j] = a->braked ? 0.0 : clampd(a->ierr[j] + e * dt, -0.02, 0.02);
        const double v = clampd(ff + 20.0 * e + 100.0 * a->ierr[j], -a->vmax[j], a->vmax[j]);
        dJointSetHingeParam(a->joint[j], dParamVel, v);
    }
    memcpy(s->qref, qnext, sizeof qnext);
}

/* Gravity feed-forward: every hinge gets the torque that holds the links
 * beyond it (and a held onion) against gravity, so the velocity loop only
 * tracks; the motors' torque limits still bound what they add. */
static void gravity_feed_forward(sim_t *s)
{
    arm_t *a = &s->arm;
    if (a->braked)
        return;
    const onion_t *held = s->held >= 0 ? find_onion(s, s->held) : NULL;
    for (int j = 0; j < NJ; ++j) {
        dVector3 anc, ax;
        dJointGetHingeAnchor(a->joint[j], anc);
        dJointGetHingeAxis(a->joint[j], ax);
        double tau = 0.0;
        for (int i = j; i <= NJ; ++i) {
            dBodyID b = i < NJ ? a->body[i] : (held && held->alive ? held->body : 0);
            if (!b)
                continue;
            dMass m;
            dBodyGetMass(b, &m);
            const dReal *p = dBodyGetPosition(b);
            /* (p - anchor) x (0, 0, m g), projected on the axis */
            const double rx = p[0] - anc[0], ry = p[1] - anc[1];
            tau += m.mass * 9.81 * (ry * ax[0] - rx * ax[1]);
        }
        dJointAddHingeTorque(a->joint[j], tau);
    }
}

/* At rest on the belt: moving with it, not rolling, resting on it. */
static int onion_calm(const sim_t *s, const onion_t *o)
{
    if (o->sleeping)
        return 1;
    const dReal *v = dBodyGetLinearVel(o->body), *w = dBodyGetAngularVel(o->body);
    const dReal *p = dBodyGetPosition(o->body);
    return fabs(v[0] - s->cfg.belt_speed) < 1e-3 && fabs(v[1]) < 1e-3 && fabs(v[2]) < 1e-3 &&
           fabs(w[0]) + fabs(w[1]) + fabs(w[2]) < 0.03 &&
           fabs(p[2] - (SIM_BELT_TOP + SIM_ONION_RADIUS)) < 0.002 && fabs(p[1]) < SIM_BELT_HALF_WIDTH;
}

/* Anything that could disturb an onion at rest on the belt: the gripper or
 * a moving onion nearby. */
static int onion_disturbed(const sim_t *s, const onion_t *o)
{
    const dReal *p = dBodyGetPosition(o->body);
    const dReal *pp = dBodyGetPosition(s->arm.body[NJ - 1]);
    if (p[0] > SIM_BELT_X_MAX - SIM_ONION_RADIUS)
        return 1; /* about to tip over the belt's end */
    /* The palm moves at most 5 mm between two checks (10 steps): a 3 cm
     * margin around its footprint wakes an onion before it is touched. */
    if (fabs(pp[0] - p[0]) < PALM_HX + SIM_ONION_RADIUS + 0.03 &&
        fabs(pp[1] - p[1]) < PALM_HY + SIM_ONION_RADIUS + 0.03 && pp[2] - p[2] < SIM_ONION_RADIUS + 0.08)
        return 1;
    for (int i = 0; i < s->nonions; ++i) {
        const onion_t *c = &s->onions[i];
        if (c == o || !c->alive || c->location == MEMTIRL_ONION_T_LOCATION_IN_BIN)
            continue;
        const dReal *q = dBodyGetPosition(c->body);
        const double near = 2 * SIM_ONION_RADIUS + 0.04;
        if (fabs(q[0] - p[0]) < near && fabs(q[1] - p[1]) < near && fabs(q[2] - p[2]) < near &&
            (s->held == c->id || !onion_calm(s, c)))
            return 1;
    }
    return 0;
}

/* An onion riding the belt at rest only translates at belt speed, so it is
 * taken out of the dynamics (ODE pays a few microseconds per island per
 * step) and moved kinematically until something comes near it. */
static void update_sleep(sim_t *s, onion_t *o)
{
    if (!s->cfg.sleep_resting_onions)
        return;
    if (o->sleeping) {
        if (onion_disturbed(s, o)) {
            dBodyEnable(o->body);
            dBodySetLinearVel(o->body, s->cfg.belt_speed, 0, 0);
            dBodySetAngularVel(o->body, 0, 0, 0);
            o->sleeping = 0;
            o->calm_checks = 0;
        }
        return;
    }
    const int calm = onion_calm(s, o) && !onion_disturbed(s, o);
    o->calm_checks = calm ? o->calm_checks + 1 : 0;
    if (o->calm_checks >= 5) {
        dBodySetLinearVel(o->body, s->cfg.belt_speed, 0, 0);
        dBodySetAngularVel(o->body, 0, 0, 0);
        dBodyDisable(o->body);
        o->sleeping = 1;
    }
}

/* Bookkeeping of where every loose onion is: entering the cell, falling off
 * the belt's end (the catch area) or its side, landing in the bin. */
static void check_onions(sim_t *s)
{
    for (int i = 0; i < s->nonions; ++i) {
        onion_t *o = &s->onions[i];
        if (!o->alive || s->held == o->id)
            continue;
        const dReal *p = dBodyGetPosition(o->body);
        const int in_belt = p[2] < SIM_BELT_TOP - 0.5 * SIM_ONION_RADIUS && p[2] > SIM_BELT_TOP - BELT_THICK &&
                            fabs(p[1]) < SIM_BELT_HALF_WIDTH - 0.01 && p[0] > SIM_FEED_X_MIN + 0.01 &&
                            p[0] < SIM_BELT_X_MAX - 0.01;
        if (!isfinite(p[0]) || !isfinite(p[2]) || p[2] < SIM_ONION_RADIUS - 0.01 || in_belt) {
            /* Through the floor or into the belt: a physics failure,
             * counted, never hidden. */
            s->counters.onions_impossible++;
            o->location = MEMTIRL_ONION_T_LOCATION_GONE;
            onion_remove_body(s, o);
            continue;
        }
        if (o->location == MEMTIRL_ONION_T_LOCATION_IN_BIN || o->location == MEMTIRL_ONION_T_LOCATION_GONE)
            continue;
        if (!o->listed && p[0] >= SIM_WINDOW_X_MIN)
            o->listed = 1;
        update_sleep(s, o);
        const int in_bin_box = fabs(p[0] - BIN_X) < BIN_HX + 0.02 && fabs(p[1] - BIN_Y) < BIN_HY + 0.02;
        if (in_bin_box) {
            /* Falling into the bin: EV_BIN_CHECK decides for the arm's
             * release; anything else that lands inside is in the bin. */
            if (!s->busy || s->cmd_target != o->id) {
                if (p[2] < BIN_TOP && fabs(p[0] - BIN_X) < BIN_HX && fabs(p[1] - BIN_Y) < BIN_HY) {
                    o->location = MEMTIRL_ONION_T_LOCATION_IN_BIN;
                    let_settle(o);
                }
            }
            continue;
        }
        if (p[0] > SIM_BELT_X_MAX + 0.5 * SIM_ONION_RADIUS || p[2] < SIM_BELT_TOP - 0.05) {
            if (p[0] > SIM_BELT_X_MAX)
                s->counters.onions_caught++;
            else
                s->counters.onions_dropped++;
            o->location = MEMTIRL_ONION_T_LOCATION_GONE;
            o->sleeping = 0;
            dBodyEnable(o->body);
            let_settle(o);
        }
    }
}

/* The suction cup: pulls the held onion towards the cup (and the palm the
 * other way) while the seal holds; a lost seal drops the onion where it is,
 * and the macro-action carrying it fails. */
static void apply_suction(sim_t *s)
{
    onion_t *o = s->held >= 0 && s->arm.suction ? find_onion(s, s->held) : NULL;
    if (!o || !o->alive)
        return;
    dBodyID palm = s->arm.body[NJ - 1];
    const dReal *pp = dBodyGetPosition(palm), *po = dBodyGetPosition(o->body);
    const double cup[3] = {pp[0], pp[1], pp[2] - 0.5 * PALM_T};
    const double v[3] = {cup[0] - po[0], cup[1] - po[1], cup[2] - po[2]};
    const double dist = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double lateral = hypot(v[0], v[1]);
    if (dist - SIM_ONION_RADIUS > SEAL_GAP || lateral > SEAL_R || v[2] <= 0) {
        s->arm.suction = 0;
        s->held = -1;
        dGeomSetCategoryBits(o->geom, CAT_ONION);
        dGeomSetCollideBits(o->geom, COLL_ONION);
        /* It was picked: back on the belt it counts as placed back (check_onions
         * makes it GONE if it misses the belt). */
        o->location = MEMTIRL_ONION_T_LOCATION_PLACED;
        s->counters.onions_slipped++;
        if (s->busy && s->cmd_target == o->id)
            fail_active(s, MEMTIRL_ARM_RESULT_T_STATUS_COLLISION, "the onion slipped off the suction cup");
        return;
    }
    const double pull = SUCTION_N * (1.0 - (lateral / SEAL_R) * (lateral / SEAL_R));
    const double f = pull / dist;
    dBodyAddForce(o->body, f * v[0], f * v[1], f * v[2]);
    dBodyAddForceAtPos(palm, -f * v[0], -f * v[1], -f * v[2], cup[0], cup[1], cup[2]);
    /* The cup's rim is a ring, not a point: its friction turns the onion
     * with the palm (a point contact carries no torque about its normal),
     * up to mu * pull * rim radius. */
    const dReal *wp = dBodyGetAngularVel(palm), *wo = dBodyGetAngularVel(o->body);
    double tq[3], n2 = 0;
    for (int k = 0; k < 3; ++k) {
        tq[k] = 0.01 * (wp[k] - wo[k]);
        n2 += tq[k] * tq[k];
    }
    const double tmax = 1.5 * pull * 0.015, tn = sqrt(n2);
    const double sc = tn > tmax ? tmax / tn : 1.0;
    dBodyAddTorque(o->body, sc * tq[0], sc * tq[1], sc * tq[2]);
    dBodyAddTorque(palm, -sc * tq[0], -sc * tq[1], -sc * tq[2]);
}

int sim_step(sim_t *s)
{
    s->events = 0;
    if (!s->finished)
        feed_batches(s);
    arm_measure(s);
    s->arm_hit = 0;
    dSpaceCollide(s->space, s, near_cb);
    arm_control(s);
    gravity_feed_forward(s);
    apply_suction(s);
    /* QuickStep shuffles constraint rows with ODE's global generator: give
     * every world its own stream so that a seed fixes the run even with
     * several worlds in one process. */
    dRandSetSeed(s->ode_seed);
    dWorldQuickStep(s->world, s->cfg.step);
    s->ode_seed = dRandGetSeed();
    dJointGroupEmpty(s->contacts);
    for (int i = 0; i < s->nonions; ++i) {
        onion_t *o = &s->onions[i];
        if (o->alive && o->sleeping) {
            const dReal *p = dBodyGetPosition(o->body);
            dBodySetPosition(o->body, p[0] + s->cfg.belt_speed * s->cfg.step, p[1], p[2]);
        }
    }
    s->steps++;
    s->t = s->steps * s->cfg.step;
    if (s->steps % 10 == 0) {
        check_onions(s);
        resolve_batches(s);
    }
    if (s->t >= s->next_ws_pub - 1e-9) {
        s->events |= SIM_EV_WORLD_STATE;
        s->next_ws_pub += WORLD_STATE_PERIOD;
    }
    if (s->t >= s->next_map + s->cfg.octomap_period - 1e-9) {
        s->next_map = s->t;
        sim_update_octomap(s);
    }
    return s->events;
}

int sim_new_batch(sim_t *s)
{
    if (s->finished || (s->cfg.num_batches > 0 && s->batch_id >= s->cfg.num_batches))
        return -1;
    return spawn_batch(s, 0);
}

const memtirl_arm_result_t *sim_last_result(const sim_t *s) { return &s->result; }
const memtirl_batch_result_t *sim_last_batch_result(const sim_t *s) { return &s->batch_result; }
const memtirl_ground_truth_t *sim_ground_truth(const sim_t *s) { return &s->truth; }

void sim_gripper_position(const sim_t *s, double p[3])
{
    const dReal *pp = dBodyGetPosition(s->arm.body[NJ - 1]);
    p[0] = pp[0], p[1] = pp[1], p[2] = pp[2] - 0.5 * PALM_T;
}

/* WORLD_STATE shows the onions of unresolved batches that entered the cell,
 * and the held one. */
static int onion_shown(const sim_t *s, const onion_t *o)
{
    return s->held == o->id || (o->listed && !onion_resolved(s, o));
}

static int8_t list_status(const sim_t *s)
{
    if (!s->roll_done)
        return MEMTIRL_WORLD_STATE_T_LIST_UNAVAILABLE;
    int n = 0;
    for (int i = 0; i < s->list_len; ++i) {
        const onion_t *o = find_onion(s, s->list[i]);
        n += o && listable(s, o);
    }
    const onion_t *f = s->list_focus >= 0 ? find_onion(s, s->list_focus) : NULL;
    const int focus_pending = f && f->alive && f->location != MEMTIRL_ONION_T_LOCATION_IN_BIN &&
                              f->location != MEMTIRL_ONION_T_LOCATION_GONE;
    return (n > 0 || focus_pending) ? MEMTIRL_WORLD_STATE_T_LIST_NOT_EMPTY : MEMTIRL_WORLD_STATE_T_LIST_EMPTY;
}

void sim_world_state(sim_t *s, memtirl_world_state_t *m)
{
    memset(m, 0, sizeof *m);
    m->sim_utime = (int64_t)llround(s->t * 1e6);
    m->run_id = s->run_id;
    m->batch_id = s->batch_id;
    const int more = !s->finished && (s->cfg.num_batches == 0 || s->batch_id < s->cfg.num_batches);
    m->batch_time_left = more ? fmax(0.0, s->next_feed - s->t) : 0.0; /* until the next batch is fed */
    m->arm_busy = (int8_t)s->busy;
    m->active_command_id = s->cmd_id;
    sim_gripper_position(s, m->gripper_position);
    m->gripper_location = s->gripper_loc;
    m->held_onion = s->held;
    m->list_status = list_status(s);
    int k = 0;
    for (int i = 0; i < s->list_len; ++i) {
        const onion_t *o = find_onion(s, s->list[i]);
        if (o && listable(s, o))
            s->ws_list[k++] = s->list[i];
    }
    m->list_length = k;
    m->blemished_list = s->ws_list;
    int shown = 0;
    for (int i = 0; i < s->nonions; ++i) {
        const onion_t *o = &s->onions[i];
        if (!onion_shown(s, o))
            continue;
        memtirl_onion_t *w = &s->ws_onions[shown++];
        memset(w, 0, sizeof *w);
        w->id = o->id;
        if (o->alive) {
            const dReal *p = dBodyGetPosition(o->body);
            w->position[0] = p[0], w->position[1] = p[1], w->position[2] = p[2];
        } else if (o->location == MEMTIRL_ONION_T_LOCATION_IN_BIN) {
            w->position[0] = BIN_X, w->position[1] = BIN_Y, w->position[2] = BIN_FLOOR + SIM_ONION_RADIUS;
        }
        w->location = o->location;
        w->prediction = o->prediction;
    }
    m->num_onions = shown;
    m->onions = s->ws_onions;
}

double sim_time(const sim_t *s) { return s->t; }
int64_t sim_run_id(const sim_t *s) { return s->run_id; }
uint64_t sim_seed(const sim_t *s) { return s->cfg.seed; }
int32_t sim_batch_id(const sim_t *s) { return s->batch_id; }
int sim_finished(const sim_t *s) { return s->finished; }
int sim_arm_busy(const sim_t *s) { return s->busy; }
const sim_counters_t *sim_counters(const sim_t *s) { return &s->counters; }
const sim_config_t *sim_config(const sim_t *s) { return &s->cfg; }
sim_octomap_t *sim_map(sim_t *s) { return s->map; }
double sim_last_action_max_z(const sim_t *s) { return s->max_z; }
void sim_arm_joint_angles(const sim_t *s, double q[5]) { memcpy(q, s->arm.q, sizeof s->arm.q); }

int sim_onion_ids(const sim_t *s, int32_t *ids, int cap)
{
    int n = 0;
    for (int i = 0; i < s->nonions && n < cap; ++i)
        if (onion_shown(s, &s->onions[i]))
            ids[n++] = s->onions[i].id;
    return n;
}

int sim_onion_pose(const sim_t *s, int32_t id, double *p, double *q, double *v)
{
    const onion_t *o = find_onion(s, id);
    if (!o || !o->alive)
        return -1;
    const dReal *pp = dBodyGetPosition(o->body), *qq = dBodyGetQuaternion(o->body),
                *vv = dBodyGetLinearVel(o->body);
    for (int k = 0; k < 3; ++k) {
        if (p)
            p[k] = pp[k];
        if (v)
            v[k] = vv[k];
    }
    if (q)
        for (int k = 0; k < 4; ++k)
            q[k] = qq[k];
    return 0;
}

int sim_onion_set_position(sim_t *s, int32_t id, double x, double y)
{
    onion_t *o = find_onion(s, id);
    if (!o || !o->alive || s->held == id)
        return -1;
    dBodySetPosition(o->body, x, y, SIM_BELT_TOP + SIM_ONION_RADIUS + 0.0005);
    dBodySetLinearVel(o->body, s->cfg.belt_speed, 0, 0);
    dBodySetAngularVel(o->body, 0, 0, 0);
    return 0;
}

int sim_onion_blemished(const sim_t *s, int32_t id)
{
    const onion_t *o = find_onion(s, id);
    return o ? o->blemished : -1;
}
