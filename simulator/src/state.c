/*
 * What the simulator shows: the WORLD_STATE message (the onions of the
 * cell, the blemished list, the gripper), the batch result and ground
 * truth, and the introspection getters for the status, tests and drivers.
 */
#include "sim_internal.h"

const memtirl_batch_result_t *sim_last_batch_result(const sim_t *s) { return &s->batch_result; }
const memtirl_ground_truth_t *sim_ground_truth(const sim_t *s) { return &s->truth; }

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
        n += o && plan_listable(s, o);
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
        if (o && plan_listable(s, o))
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

int sim_onion_blemished(const sim_t *s, int32_t id)
{
    const onion_t *o = find_onion(s, id);
    return o ? o->blemished : -1;
}
