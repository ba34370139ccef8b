/*
 * The planner: what the arm can reach, the segments of a macro-action's
 * Cartesian path (moves, dwells, goals that track an onion on the belt),
 * transits above everything the map saw, segment durations from the speed
 * limits, and the path of each macro-action that moves the arm.
 */
#include "sim_internal.h"

void plan_clear(sim_t *s)
{
    s->nsegs = 0;
    s->iseg = 0;
    s->seg_started = 0;
}

seg_t *plan_add(sim_t *s, int kind)
{
    if (s->nsegs >= MAX_SEGS)
        return NULL;
    seg_t *g = &s->segs[s->nsegs++];
    memset(g, 0, sizeof *g);
    g->kind = kind;
    return g;
}

void plan_move(sim_t *s, double x, double y, double z, int track)
{
    seg_t *g = plan_add(s, SEG_MOVE);
    if (g)
        g->goal[0] = x, g->goal[1] = y, g->goal[2] = z, g->track = track;
}

void plan_dwell(sim_t *s, double d, int event)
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
    if (track == TRACK_ONION) {
        plan_move(s, track_off[0], track_off[1], zh, TRACK_ONION_Z);
        plan_move(s, track_off[0], track_off[1], track_off[2], TRACK_ONION);
    } else if (track == TRACK_BELT) {
        plan_move(s, to[0], to[1], zh, TRACK_BELT);
        plan_move(s, to[0], to[1], to[2], TRACK_BELT);
    } else {
        plan_move(s, to[0], to[1], zh, 0);
        if (fabs(to[2] - zh) > 1e-3)
            plan_move(s, to[0], to[1], to[2], 0);
    }
}

void plan_goal(const sim_t *s, const seg_t *g, double out[3])
{
    memcpy(out, g->goal, sizeof g->goal);
    if (g->track == TRACK_BELT) {
        out[0] += s->cfg.belt_speed * (s->t - s->belt_t0);
    } else if (g->track) {
        const onion_t *o = find_onion(s, s->cmd_target);
        if (o && o->alive) {
            const dReal *p = dBodyGetPosition(o->body);
            out[0] = p[0] + g->goal[0];
            out[1] = p[1] + g->goal[1];
            out[2] = g->track == TRACK_ONION_Z ? g->goal[2] : p[2] + g->goal[2];
        }
    }
}

/* Duration of a Cartesian segment from the speed limits: the smoothstep
 * profile peaks at 1.5x the mean rate, which must respect both the gripper's
 * Cartesian limit and every joint's velocity limit. */
double plan_segment_duration(sim_t *s, const double p0[3], double r0, const double p1[3], double r1)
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
        if (arm_ik_near(p, r0 + f * (r1 - r0), qa, qb) != 0)
            return -1.0;
        for (int j = 0; j < NJ; ++j)
            travel[j] += fabs(qb[j] - qa[j]);
        memcpy(qa, qb, sizeof qa);
    }
    for (int j = 0; j < NJ; ++j)
        T = fmax(T, travel[j] / s->arm.vmax[j]);
    return fmax(1.5 * T, 0.05);
}

int plan_reachable(const double p[3])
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

int plan_onion_reachable(const onion_t *o)
{
    const dReal *p = dBodyGetPosition(o->body);
    const double g[3] = {p[0], p[1], p[2] + grasp_offset()};
    const double g2[3] = {p[0] + 0.01, p[1], p[2] + grasp_offset() + 0.12};
    return plan_reachable(g) && plan_reachable(g2);
}

/* In reach now and still after a pick's approach (8 s of belt travel),
 * before the belt's end. */
int plan_pickable_soon(const sim_t *s, const onion_t *o)
{
    const dReal *pc = dBodyGetPosition(o->body);
    const double ahead = pc[0] + 8.0 * s->cfg.belt_speed;
    const double g[3] = {ahead, pc[1], pc[2] + grasp_offset()};
    return plan_onion_reachable(o) && ahead < SIM_BELT_X_MAX - SIM_ONION_RADIUS && plan_reachable(g);
}

/* The distance from (x, y) to the nearest other onion on the belt (-1 off
 * the usable belt). The place back moves with the belt (TRACK_BELT), so a
 * distance measured now holds until the release. */
static double place_spot_clearance(const sim_t *s, double x, double y, int32_t self)
{
    if (x > SIM_BELT_X_MAX - PLACE_END_MARGIN || x < SIM_BELT_X_MIN + 0.05 || fabs(y) > SIM_BELT_HALF_WIDTH - 0.04)
        return -1;
    double d = 1e9;
    for (int i = 0; i < s->nonions; ++i) {
        const onion_t *o = &s->onions[i];
        if (o->id == self || !on_conveyor(o))
            continue;
        const dReal *p = dBodyGetPosition(o->body);
        d = fmin(d, hypot(p[0] - x, p[1] - y));
    }
    return d;
}

/* A normal deviate (Box-Muller; u1 in (0, 1]). */
static double gauss(om_rng_t *r)
{
    const double u1 = 1.0 - om_rng_uniform(r), u2 = om_rng_uniform(r);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}

int plan_pick(sim_t *s, onion_t *o)
{
    double from[3];
    current_pref(s, from);
    const dReal *p = dBodyGetPosition(o->body);
    /* The cup aims at the depth camera's estimate of the onion's centre,
     * off by a few mm: off-centre it seals weaker or not at all. */
    const double sg = s->cfg.pick_position_sigma;
    const double ex = sg > 0 ? sg * gauss(&s->pick_rng) : 0.0, ey = sg > 0 ? sg * gauss(&s->pick_rng) : 0.0;
    const double off[3] = {ex, ey, grasp_offset()};
    const double above[3] = {p[0], p[1], p[2] + grasp_offset()};
    plan_clear(s);
    plan_transit(s, from, above, 0, TRACK_ONION, off);
    plan_dwell(s, 0.25, EV_GRASP);
    double home[3], lift[3] = {p[0], p[1], 0};
    pose_home(home);
    lift[2] = transit_height(s, above, home, 1);
    plan_move(s, p[0], p[1], lift[2], TRACK_NONE); /* straight up above the grasp spot */
    /* The lift must not track an onion we already hold: goal set at start. */
    s->segs[s->nsegs - 1].goal[0] = NAN;
    plan_transit(s, lift, home, 1, 0, NULL);
    return 0;
}

void plan_roll(sim_t *s)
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

/* A listed onion stays on the list while a pick can still reach it. */
int plan_listable(const sim_t *s, const onion_t *o) { return on_conveyor(o) && plan_pickable_soon(s, o); }

void plan_inspect(sim_t *s)
{
    double from[3], to[3];
    current_pref(s, from);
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
}

void plan_bin(sim_t *s)
{
    double from[3], to[3];
    current_pref(s, from);
    pose_bin(to);
    plan_transit(s, from, to, 1, 0, NULL);
    plan_dwell(s, 0.2, EV_RELEASE_BIN);
    plan_dwell(s, 0.5, EV_BIN_CHECK);
}

int plan_place(sim_t *s, const onion_t *held)
{
    double from[3], to[3];
    current_pref(s, from);
    /* Back where it was picked, carried on by the belt since, but
     * planned no nearer the belt's end than PLACE_END_MARGIN. */
    double x = fmin(held->pick_xy[0] + s->cfg.belt_speed * (s->t - held->pick_time),
                    SIM_BELT_X_MAX - PLACE_END_MARGIN);
    double y = held->pick_xy[1];
    /* The nearest free spot: this row or the other, then further upstream
     * (a spot downstream soon meets the belt's end); with none free, the
     * one with the most room, where a neighbour may knock it off the cup. */
    const double dxs[6] = {0, -0.08, 0.08, -0.16, -0.24, -0.32};
    double best = -1, bx = x, by = y;
    for (int c = 0; c < 12 && best < 2 * SIM_ONION_RADIUS + 0.02; ++c) {
        const double cx = x + dxs[c / 2], cy = c % 2 ? -y : y;
        const double d = place_spot_clearance(s, cx, cy, held->id);
        if (d > best)
            best = d, bx = cx, by = cy;
    }
    x = bx, y = by;
    to[0] = x, to[1] = y, to[2] = SIM_BELT_TOP + 2 * SIM_ONION_RADIUS + 0.006;
    if (!plan_reachable(to))
        return -1;
    s->belt_t0 = s->t;
    plan_transit(s, from, to, 1, TRACK_BELT, NULL);
    plan_dwell(s, 0.15, EV_RELEASE_PLACE);
    plan_move(s, to[0], to[1], to[2] + 0.05, TRACK_BELT);
    return 0;
}
