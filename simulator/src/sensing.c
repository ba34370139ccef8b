/*
 * Sensing: the overhead depth camera that builds the workspace OctoMap, the
 * overhead camera's view of the blemish caps after a roll (with its misses
 * and false positives), and the close inspection camera that samples the
 * cap while the gripper turns the onion in front of it.
 */
#include "sim_internal.h"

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

/* Bit i set when cap point i of onion o has an outward normal making
 * cos >= view_cos with the direction to a camera at cam (CAP_POINTS <= 64). */
static uint64_t cap_seen_mask(const onion_t *o, const double cam[3], double view_cos)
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
    uint64_t m = 0;
    for (int i = 0; i < CAP_POINTS; ++i)
        if (o->cap_pts[i][0] * vb[0] + o->cap_pts[i][1] * vb[1] + o->cap_pts[i][2] * vb[2] >= view_cos)
            m |= (uint64_t)1 << i;
    return m;
}

static int mask_count(uint64_t m)
{
    int n = 0;
    for (int i = 0; i < CAP_POINTS; ++i)
        n += (int)((m >> i) & 1u);
    return n;
}

/* Share of onion o's blemish cap that a camera at cam sees. */
static double cap_visible(const onion_t *o, const double cam[3], double view_cos)
{
    return (double)mask_count(cap_seen_mask(o, cam, view_cos)) / CAP_POINTS;
}

/* The overhead camera after a roll: every onion on the belt not already
 * judged by close inspection gets a new prediction; the list is rebuilt. */
void sense_roll_predict(sim_t *s)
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
    /* Ordered downstream first: those leave the plan_reachable window first. The
     * list holds only onions a pick can still reach (plan_listable()). */
    for (int i = 0; i < s->nonions; ++i) {
        onion_t *o = &s->onions[i];
        if (plan_listable(s, o) && o->prediction == MEMTIRL_ONION_T_PREDICTION_BLEMISHED)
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

void sense_sample_inspection_view(sim_t *s)
{
    onion_t *o = find_onion(s, s->cmd_target);
    if (o && o->alive) {
        const dReal *po = dBodyGetPosition(o->body);
        const double cam[3] = {INSPECT_CAM_X, po[1], po[2]};
        s->seen_mask |= cap_seen_mask(o, cam, s->cfg.roll_view_cos);
    }
    s->next_view_sample = s->t + 0.05;
}

int sense_inspect(sim_t *s, onion_t *o, const char **why)
{
    if (!o || !o->alive) {
        *why = "onion gone";
        return MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE;
    }
    const int seen = mask_count(s->seen_mask);
    const int geom = o->blemished && (double)seen / CAP_POINTS >= s->cfg.roll_min_visible;
    const int wrong = om_rng_uniform(&s->rng) < s->cfg.inspect_error_rate;
    const int blem = geom ^ wrong;
    o->prediction = blem ? MEMTIRL_ONION_T_PREDICTION_BLEMISHED : MEMTIRL_ONION_T_PREDICTION_UNBLEMISHED;
    o->pred_source = PRED_SRC_INSPECT;
    o->was_inspected = 1;
    o->location = MEMTIRL_ONION_T_LOCATION_IN_FRONT;
    return 0;
}
