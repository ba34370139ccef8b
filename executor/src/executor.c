/* World-to-MDP mapping, targets, policy models, demonstrations and sorting
 * outcomes of memtirl-executor. Pure functions over caller-owned buffers. */
#include "memtirl/executor.h"
#include "memtirl/msg_file.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int fail(char *err, size_t errlen, const char *fmt, ...)
{
    if (errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return -1;
}

int ex_world_find(const ex_world_t *w, int32_t id)
{
    if (id < 0)
        return -1;
    for (int i = 0; i < w->num_onions; ++i)
        if (w->onions[i].id == id)
            return i;
    return -1;
}

int ex_world_from_msg(const memtirl_world_state_t *m, ex_world_t *out, char *err, size_t errlen)
{
    if (m->num_onions < 0 || m->num_onions > EX_MAX_ONIONS)
        return fail(err, errlen, "num_onions %d outside 0..%d", m->num_onions, EX_MAX_ONIONS);
    if (m->list_length < 0 || m->list_length > EX_MAX_ONIONS)
        return fail(err, errlen, "list_length %d outside 0..%d", m->list_length, EX_MAX_ONIONS);
    if (m->gripper_location < 0 || m->gripper_location >= OM_NUM_GRIPPER_LOCATIONS)
        return fail(err, errlen, "gripper_location %d out of range", m->gripper_location);
    if (m->list_status < 0 || m->list_status >= OM_NUM_LIST_STATUSES)
        return fail(err, errlen, "list_status %d out of range", m->list_status);
    for (int i = 0; i < m->num_onions; ++i) {
        const memtirl_onion_t *o = &m->onions[i];
        if (o->location < 0 || o->location > EX_LOCATION_GONE)
            return fail(err, errlen, "onion %d: location %d out of range", o->id, o->location);
        if (o->prediction < 0 || o->prediction >= OM_NUM_PREDICTIONS)
            return fail(err, errlen, "onion %d: prediction %d out of range", o->id, o->prediction);
        for (int j = 0; j < i; ++j)
            if (m->onions[j].id == o->id)
                return fail(err, errlen, "onion id %d appears twice", o->id);
    }
    ex_world_t w;
    memset(&w, 0, sizeof w);
    w.num_onions = m->num_onions;
    for (int i = 0; i < m->num_onions; ++i) {
        w.onions[i].id = m->onions[i].id;
        w.onions[i].location = m->onions[i].location;
        w.onions[i].prediction = m->onions[i].prediction;
    }
    for (int i = 0; i < m->list_length; ++i)
        if (ex_world_find(&w, m->blemished_list[i]) < 0)
            return fail(err, errlen, "listed onion %d is not in the world", m->blemished_list[i]);
    if (m->held_onion != -1) {
        int k = ex_world_find(&w, m->held_onion);
        if (k < 0)
            return fail(err, errlen, "held onion %d is not in the world", m->held_onion);
        int loc = w.onions[k].location;
        if (loc != OM_ONION_IN_FRONT && loc != OM_ONION_HOME)
            return fail(err, errlen, "held onion %d has location %d", m->held_onion, loc);
    }
    w.utime = m->utime;
    w.seq = m->seq;
    w.sim_utime = m->sim_utime;
    w.run_id = m->run_id;
    w.batch_id = m->batch_id;
    w.paused = m->paused;
    w.arm_busy = m->arm_busy;
    w.active_command_id = m->active_command_id;
    w.gripper = m->gripper_location;
    w.held_onion = m->held_onion;
    w.list_status = m->list_status;
    w.list_length = m->list_length;
    if (m->list_length > 0) /* an empty list decodes to NULL */
        memcpy(w.blemished_list, m->blemished_list, sizeof(int32_t) * (size_t)m->list_length);
    *out = w;
    return 0;
}

void ex_inspected_clear(ex_inspected_t *in)
{
    in->count = 0;
    in->next = 0;
}

void ex_inspected_add(ex_inspected_t *in, int32_t id)
{
    if (ex_inspected_has(in, id))
        return;
    in->ids[in->next] = id;
    in->next = (in->next + 1) % EX_MAX_INSPECTED;
    if (in->count < EX_MAX_INSPECTED)
        in->count++;
}

int ex_inspected_has(const ex_inspected_t *in, int32_t id)
{
    for (int i = 0; i < in->count; ++i)
        if (in->ids[i] == id)
            return 1;
    return 0;
}

int ex_effective_prediction(int pred, int32_t id, int list_status, const ex_inspected_t *in)
{
    if (pred == OM_PRED_UNKNOWN || !in || ex_inspected_has(in, id))
        return pred;
    /* judged by a roll: only its list's blemishes exist for the MDP */
    if (list_status == OM_LIST_UNAVAILABLE || pred == OM_PRED_UNBLEMISHED)
        return OM_PRED_UNKNOWN;
    return pred;
}

void ex_focus_set(ex_focus_t *f, int32_t id, int from_list)
{
    f->id = id;
    f->last_location = -1;
    f->last_prediction = -1;
    f->from_list = id >= 0 && from_list;
}

void ex_focus_update(ex_focus_t *f, const ex_world_t *w)
{
    int k = ex_world_find(w, f->id);
    if (k >= 0 && w->onions[k].location != EX_LOCATION_GONE) {
        f->last_location = w->onions[k].location;
        f->last_prediction = w->onions[k].prediction;
    }
}

static int on_belt(int location)
{
    return location == OM_ONION_CONVEYOR || location == OM_ONION_PLACED;
}

int ex_list_status(const ex_world_t *w, const ex_focus_t *f)
{
    if (w->list_status == OM_LIST_UNAVAILABLE)
        return OM_LIST_UNAVAILABLE;
    int32_t focus = f ? f->id : -1;
    for (int i = 0; i < w->list_length; ++i) {
        int k = ex_world_find(w, w->blemished_list[i]);
        if (w->blemished_list[i] != focus && k >= 0 && on_belt(w->onions[k].location))
            return OM_LIST_NOT_EMPTY;
    }
    if (f && f->from_list) {
        int k = ex_world_find(w, focus);
        if (k >= 0 && w->onions[k].location != OM_ONION_IN_BIN &&
            w->onions[k].location != EX_LOCATION_GONE)
            return OM_LIST_NOT_EMPTY;
    }
    return OM_LIST_EMPTY;
}

int ex_map_state(const ex_world_t *w, const ex_focus_t *fo, const ex_inspected_t *in, int *state)
{
    if (!fo || fo->id < 0)
        return EX_MAP_NO_FOCUS;
    om_state_t f;
    int k = ex_world_find(w, fo->id);
    if (k >= 0 && w->onions[k].location != EX_LOCATION_GONE) {
        f.onion = w->onions[k].location;
        f.prediction = w->onions[k].prediction;
    } else if (fo->last_location == OM_ONION_IN_BIN && fo->last_prediction >= 0 &&
               fo->last_prediction < OM_NUM_PREDICTIONS) {
        f.onion = OM_ONION_IN_BIN;
        f.prediction = fo->last_prediction;
    } else {
        return EX_MAP_FOCUS_GONE;
    }
    f.gripper = w->gripper;
    f.list = ex_list_status(w, fo);
    f.prediction = ex_effective_prediction(f.prediction, fo->id, f.list, in);
    int s = om_state_encode(&f);
    if (s < 0)
        return EX_MAP_INCONSISTENT;
    *state = s;
    return EX_MAP_OK;
}

int32_t ex_pick_new_onion(const ex_world_t *w, const ex_inspected_t *in, om_rng_t *rng)
{
    int32_t candidates[EX_MAX_ONIONS];
    int n = 0;
    for (int i = 0; i < w->num_onions; ++i) {
        const ex_onion_t *o = &w->onions[i];
        if (o->location == OM_ONION_CONVEYOR &&
            ex_effective_prediction(o->prediction, o->id, OM_LIST_UNAVAILABLE, in) == OM_PRED_UNKNOWN)
            candidates[n++] = o->id;
    }
    if (n == 0)
        return -1;
    return candidates[om_rng_below(rng, (uint32_t)n)];
}

int32_t ex_next_in_list(const ex_world_t *w, int32_t exclude)
{
    for (int i = 0; i < w->list_length; ++i) {
        int k = ex_world_find(w, w->blemished_list[i]);
        if (w->blemished_list[i] != exclude && k >= 0 && on_belt(w->onions[k].location))
            return w->blemished_list[i];
    }
    return -1;
}

int32_t ex_command_target(int action, int32_t focus, int32_t claimed)
{
    switch (action) {
    case OM_ACT_CLAIM_NEW_ONION:
    case OM_ACT_CLAIM_NEXT_IN_LIST: return claimed;
    case OM_ACT_INSPECT_WITHOUT_PICKING: return -1;
    default: return focus;
    }
}

int ex_model_from_msg(const memtirl_learned_model_t *m, ex_model_t *out, char *err, size_t errlen)
{
    if (m->status != MEMTIRL_LEARNED_MODEL_T_STATUS_OK)
        return fail(err, errlen, "model %lld has status %d (%s)", (long long)m->model_id, m->status,
                    m->error ? m->error : "");
    if (m->num_behaviours < 1 || m->num_behaviours > EX_MAX_BEHAVIOURS)
        return fail(err, errlen, "num_behaviours %d outside 1..%d", m->num_behaviours,
                    EX_MAX_BEHAVIOURS);
    if (m->num_demos < 0 || m->num_demos > MEMTIRL_LEARNED_MODEL_T_MAX_DEMOS)
        return fail(err, errlen, "num_demos %d outside 0..%d", m->num_demos,
                    MEMTIRL_LEARNED_MODEL_T_MAX_DEMOS);
    for (int d = 0; d < m->num_demos; ++d)
        if (m->assignment[d] < 0 || m->assignment[d] >= m->num_behaviours)
            return fail(err, errlen, "assignment[%d] = %d is not a behaviour", d, m->assignment[d]);
    for (int b = 0; b < m->num_behaviours; ++b) {
        const memtirl_learned_behaviour_t *lb = &m->behaviours[b];
        if (lb->num_states != OM_NUM_STATES)
            return fail(err, errlen, "behaviour %d: %d policy states, the MDP has %d", b,
                        lb->num_states, OM_NUM_STATES);
        if (lb->num_features < 0 || lb->num_features > MEMTIRL_LEARNED_BEHAVIOUR_T_MAX_FEATURES)
            return fail(err, errlen, "behaviour %d: num_features %d outside 0..%d", b,
                        lb->num_features, MEMTIRL_LEARNED_BEHAVIOUR_T_MAX_FEATURES);
        for (int k = 0; k < lb->num_features; ++k)
            if (!isfinite(lb->weights[k]))
                return fail(err, errlen, "behaviour %d: weight %d is not finite", b, k);
        if (!isfinite(lb->mixture_weight))
            return fail(err, errlen, "behaviour %d: mixture weight is not finite", b);
        for (int s = 0; s < OM_NUM_STATES; ++s)
            if (lb->policy[s] < -1 || lb->policy[s] >= OM_NUM_ACTIONS)
                return fail(err, errlen, "behaviour %d: policy[%d] = %d is not an action", b, s,
                            lb->policy[s]);
    }
    out->model_id = m->model_id;
    snprintf(out->method, sizeof out->method, "%s", m->method ? m->method : "");
    out->num_behaviours = m->num_behaviours;
    for (int b = 0; b < m->num_behaviours; ++b) {
        const memtirl_learned_behaviour_t *lb = &m->behaviours[b];
        ex_behaviour_t *eb = &out->behaviours[b];
        if (lb->name && lb->name[0])
            snprintf(eb->name, sizeof eb->name, "%s", lb->name);
        else
            snprintf(eb->name, sizeof eb->name, "behaviour-%d", b);
        eb->num_features = lb->num_features;
        memset(eb->weights, 0, sizeof eb->weights);
        if (lb->num_features > 0)
            memcpy(eb->weights, lb->weights, sizeof(double) * (size_t)lb->num_features);
        eb->mixture_weight = lb->mixture_weight;
        memcpy(eb->policy, lb->policy, OM_NUM_STATES);
    }
    return 0;
}

int ex_model_from_bytes(const void *buf, size_t len, ex_model_t *out, char *err, size_t errlen)
{
    if (len > (size_t)0x7fffffff)
        return fail(err, errlen, "model of %zu bytes is too large", len);
    char why[300];
    if (ex_model_check_encoding(buf, len, why, sizeof why) != 0)
        return fail(err, errlen, "malformed learned_model_t: %s", why);
    memtirl_learned_model_t m;
    memset(&m, 0, sizeof m);
    if (memtirl_learned_model_t_decode(buf, 0, (int)len, &m) < 0)
        return fail(err, errlen, "learned_model_t does not decode");
    int rc = ex_model_from_msg(&m, out, err, errlen);
    memtirl_learned_model_t_decode_cleanup(&m);
    return rc;
}

int ex_model_load_file(const char *path, ex_model_t *out, char *err, size_t errlen)
{
    uint8_t *buf = NULL;
    size_t n = 0;
    if (memtirl_model_file_read(path, &buf, &n, NULL, err, errlen) != MEMTIRL_MSG_FILE_OK)
        return -1;
    char why[300];
    int rc = ex_model_from_bytes(buf, n, out, why, sizeof why);
    if (rc != 0)
        fail(err, errlen, "%s: %s", path, why);
    free(buf);
    return rc;
}

int ex_policy_action(const ex_behaviour_t *b, int state, om_rng_t *rng, int *replaced)
{
    *replaced = 0;
    if (state < 0 || state >= OM_NUM_STATES)
        return -1;
    int a = b->policy[state];
    if (a >= 0 && om_action_admissible(state, a))
        return a;
    int adm[OM_NUM_ACTIONS];
    int n = om_admissible_actions(state, adm);
    if (n <= 0)
        return -1;
    *replaced = 1;
    return adm[om_rng_below(rng, (uint32_t)n)];
}

int ex_demo_start(ex_demo_t *d, int state)
{
    if (state < 0 || state >= OM_NUM_STATES)
        return -1;
    d->n = 0;
    d->states[0] = (int16_t)state;
    return 0;
}

int ex_demo_append(ex_demo_t *d, int action, int next)
{
    if (d->n >= EX_MAX_STEPS)
        return -2;
    int s = d->states[d->n];
    if (!om_action_admissible(s, action) || !(om_transition_prob(s, action, next) > 0.0))
        return -1;
    d->actions[d->n] = (int8_t)action;
    d->states[d->n + 1] = (int16_t)next;
    d->n++;
    return 0;
}

int ex_outcome_add_batch(ex_outcome_t *o, const memtirl_batch_result_t *b)
{
    if (b->num_onions < 0 || b->num_onions > EX_MAX_ONIONS)
        return -1;
    for (int i = 0; i < b->num_onions; ++i)
        if (b->final_location[i] < 0 || b->final_location[i] > EX_LOCATION_GONE ||
            (b->blemished[i] != 0 && b->blemished[i] != 1))
            return -1;
    for (int i = 0; i < b->num_onions; ++i) {
        int binned = b->final_location[i] == OM_ONION_IN_BIN;
        int on_belt = b->final_location[i] == OM_ONION_CONVEYOR ||
                      b->final_location[i] == OM_ONION_PLACED ||
                      b->final_location[i] == EX_LOCATION_GONE;
        if (b->blemished[i]) {
            if (binned)
                o->tp++;
            else
                o->fn++;
        } else {
            if (binned)
                o->fp++;
            else
                o->tn++;
        }
        if (!binned && !on_belt)
            o->onions_elsewhere++;
    }
    o->onions_seen += b->num_onions;
    o->batches++;
    return 0;
}

double ex_outcome_precision(const ex_outcome_t *o)
{
    int binned = o->tp + o->fp;
    return binned ? 100.0 * o->tp / binned : NAN;
}

double ex_outcome_recall(const ex_outcome_t *o)
{
    int blemished = o->tp + o->fn;
    return blemished ? 100.0 * o->tp / blemished : NAN;
}
