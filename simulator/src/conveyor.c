/*
 * The onions and where they are: onion bodies with their blemish caps, the
 * stream of batches fed onto the belt, onions at rest on the belt taken out
 * of the dynamics, the bookkeeping of onions entering the cell, falling into
 * the catch tray or off the belt, landing in the bin, the bin's swap, and
 * the BATCH_RESULT of a finished batch.
 */
#include "sim_internal.h"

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

/* Leaves the dynamics once at rest: onions in the bin's pile, the catch
 * area or on the floor are only woken by a contact. */
void onion_let_settle(onion_t *o)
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
    world_sphere_mass(o->body, ONION_MASS, SIM_ONION_RADIUS);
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
void conveyor_layout(sim_t *s)
{
    const int cols = (s->cfg.onions_per_batch + 1) / 2;
    const double travel = s->cfg.belt_speed * s->cfg.batch_window;
    s->feed_pitch = fmax(0.08, fmin(0.11, travel / cols));
    s->feed_interval = fmax(s->cfg.batch_window, cols * s->feed_pitch / s->cfg.belt_speed);
}

/* Spawns a batch: the first one lies in the work cell at the start, every
 * later one is fed onto the belt upstream of it and carried in. */
int conveyor_spawn_batch(sim_t *s, int initial)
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
void conveyor_resolve_batches(sim_t *s)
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
void conveyor_feed(sim_t *s)
{
    if (s->cfg.num_batches > 0 && s->batch_id >= s->cfg.num_batches)
        return;
    if (s->t >= s->next_feed - 1e-9)
        conveyor_spawn_batch(s, 0);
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
void conveyor_check_onions(sim_t *s)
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
                    onion_let_settle(o);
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
            onion_let_settle(o);
        }
    }
}

void conveyor_carry_sleepers(sim_t *s)
{
    for (int i = 0; i < s->nonions; ++i) {
        onion_t *o = &s->onions[i];
        if (o->alive && o->sleeping) {
            const dReal *p = dBodyGetPosition(o->body);
            dBodySetPosition(o->body, p[0] + s->cfg.belt_speed * s->cfg.step, p[1], p[2]);
        }
    }
}

int conveyor_bin_check(sim_t *s, onion_t *o, const char **why)
{
    if (!o || !o->alive) {
        *why = "onion gone";
        return MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE;
    }
    const dReal *p = dBodyGetPosition(o->body);
    if (fabs(p[0] - BIN_X) < BIN_HX && fabs(p[1] - BIN_Y) < BIN_HY && p[2] < BIN_TOP) {
        o->location = MEMTIRL_ONION_T_LOCATION_IN_BIN;
        onion_let_settle(o); /* it joins the pile and leaves the dynamics at rest */
        return 0;
    }
    *why = "onion missed the bin";
    o->location = MEMTIRL_ONION_T_LOCATION_GONE;
    s->counters.onions_dropped++;
    onion_let_settle(o);
    return MEMTIRL_ARM_RESULT_T_STATUS_COLLISION;
}

int sim_new_batch(sim_t *s)
{
    if (s->finished || (s->cfg.num_batches > 0 && s->batch_id >= s->cfg.num_batches))
        return -1;
    return conveyor_spawn_batch(s, 0);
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
