/*
 * The macro-action machine: sim_command checks a command against the state
 * and either answers at once (invalid, busy, the bookkeeping actions) or
 * plans the action's path; command_step follows that plan one physics step
 * at a time, fires each segment's event (grasp, release, bin check,
 * inspection, roll) and ends the action with its ARM_RESULT.
 */
#include <stdio.h>

#include "sim_internal.h"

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

void command_fail(sim_t *s, int status, const char *why)
{
    arm_hold(s);
    finish_active(s, status, why);
}

/* One command being answered: the target may be filled in on the way. */
typedef struct cmd {
    int64_t id;
    int action;
    int32_t target;
    onion_t *o;    /* the onion named by target, or NULL */
    onion_t *held; /* the onion in the gripper, or NULL */
    memtirl_arm_result_t *res;
} cmd_t;

/* An immediate answer: writes the result and returns 1 for sim_command. */
static int answer(sim_t *s, const cmd_t *c, int status, const char *why)
{
    set_result(s, c->id, c->action, c->target, status, why, 0.0);
    if (status == MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND)
        s->counters.commands_rejected++;
    else if (status == MEMTIRL_ARM_RESULT_T_STATUS_OK)
        s->counters.actions_succeeded++;
    else if (status != MEMTIRL_ARM_RESULT_T_STATUS_BUSY)
        s->counters.actions_failed++;
    if (c->res)
        *c->res = s->result;
    return 1;
}

/* The most downstream onion never claimed, preferring those no camera has
 * judged yet; NULL if none. */
static onion_t *choose_unclaimed(sim_t *s)
{
    onion_t *o = NULL;
    double best = -1e9;
    for (int i = 0; i < s->nonions; ++i) {
        onion_t *c = &s->onions[i];
        if (!on_conveyor(c) || c->location != MEMTIRL_ONION_T_LOCATION_ON_CONVEYOR || c->claimed ||
            !plan_pickable_soon(s, c))
            continue;
        const double score = dBodyGetPosition(c->body)[0] +
                             (c->prediction == MEMTIRL_ONION_T_PREDICTION_UNKNOWN ? 10.0 : 0.0);
        if (score > best) {
            best = score;
            o = c;
        }
    }
    return o;
}

static int claim_new_onion(sim_t *s, cmd_t *c)
{
    if (c->held)
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "holding an onion");
    onion_t *o = c->o;
    if (!o) {
        o = choose_unclaimed(s);
        if (!o)
            return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "no unclaimed onion on the conveyor");
        c->target = o->id;
    } else if (!on_conveyor(o)) {
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "onion not on the conveyor");
    }
    o->claimed = 1;
    s->focus = o->id;
    return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_OK, "");
}

static int claim_next_in_list(sim_t *s, cmd_t *c)
{
    if (c->held)
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "holding an onion");
    if (!s->roll_done)
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "no list: roll first");
    /* Prune what left the belt since the roll. */
    int k = 0;
    for (int i = 0; i < s->list_len; ++i) {
        onion_t *o = find_onion(s, s->list[i]);
        if (o && plan_listable(s, o))
            s->list[k++] = s->list[i];
    }
    s->list_len = k;
    if (s->list_len == 0) {
        /* As in the MDP: claiming from an empty list discards it, so
         * that the next roll starts a new one. */
        s->roll_done = 0;
        s->list_focus = -1;
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_OK, "list empty: list discarded");
    }
    int idx = 0;
    if (c->o) {
        idx = -1;
        for (int i = 0; i < s->list_len; ++i)
            if (s->list[i] == c->o->id)
                idx = i;
        if (idx < 0)
            return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "onion not in the list");
    }
    c->target = s->list[idx];
    memmove(&s->list[idx], &s->list[idx + 1], sizeof(int32_t) * (size_t)(s->list_len - idx - 1));
    s->list_len--;
    s->list_focus = c->target;
    s->focus = c->target;
    find_onion(s, c->target)->claimed = 1;
    return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_OK, "");
}

static int pick(sim_t *s, cmd_t *c)
{
    if (c->held)
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "already holding an onion");
    onion_t *o = c->o;
    if (!o) {
        o = s->focus >= 0 ? find_onion(s, s->focus) : NULL;
        if (!o)
            return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "no target and no claimed onion");
        c->target = o->id;
    }
    if (!on_conveyor(o))
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "onion not on the conveyor");
    if (!plan_onion_reachable(o))
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE, "onion out of the arm's reach");
    /* Picking a listed onion claims it, as the MDP's roll puts the head
     * of its list in focus without a ClaimNextInList: the list then
     * stays not-empty until this onion is in the bin. */
    for (int i = 0; i < s->list_len; ++i) {
        if (s->list[i] == c->target) {
            memmove(&s->list[i], &s->list[i + 1], sizeof(int32_t) * (size_t)(s->list_len - i - 1));
            s->list_len--;
            s->list_focus = c->target;
            break;
        }
    }
    s->cmd_target = c->target;
    plan_pick(s, o);
    return 0;
}

/* Inspect after picking, place on the conveyor, place in the bin: the
 * actions that carry the held onion. */
static int carry(sim_t *s, cmd_t *c)
{
    if (!c->held)
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "not holding an onion");
    if (c->o && c->o != c->held)
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "target is not the held onion");
    c->target = c->held->id;
    s->cmd_target = c->target;
    plan_clear(s);
    if (c->action == MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING)
        plan_inspect(s);
    else if (c->action == MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN)
        plan_bin(s);
    else if (plan_place(s, c->held) != 0)
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE, "place spot out of reach");
    return 0;
}

static int roll(sim_t *s, cmd_t *c)
{
    if (c->held)
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "holding an onion");
    int any = 0;
    for (int i = 0; i < s->nonions; ++i)
        any |= on_conveyor(&s->onions[i]);
    if (!any)
        return answer(s, c, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "no onion on the conveyor");
    s->cmd_target = -1;
    c->target = -1;
    plan_roll(s);
    return 0;
}

int sim_command(sim_t *s, int64_t id, int action, int32_t target, memtirl_arm_result_t *res)
{
    s->counters.commands_received++;
    cmd_t c = {id, action, target, NULL, NULL, res};
    if (action < 0 || action >= MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS)
        return answer(s, &c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "unknown action");
    if (s->busy)
        return answer(s, &c, MEMTIRL_ARM_RESULT_T_STATUS_BUSY, "a macro-action is running");
    if (target < -1 || target >= s->next_onion_id)
        return answer(s, &c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "no such onion");
    c.o = target >= 0 ? find_onion(s, target) : NULL;
    if (target >= 0 && !c.o)
        return answer(s, &c, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "onion of an earlier batch");
    c.held = s->held >= 0 ? find_onion(s, s->held) : NULL;
    int answered;
    switch (action) {
    case MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION:
        answered = claim_new_onion(s, &c);
        break;
    case MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEXT_IN_LIST:
        answered = claim_next_in_list(s, &c);
        break;
    case MEMTIRL_ARM_COMMAND_T_ACTION_PICK:
        answered = pick(s, &c);
        break;
    case MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING:
    case MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_ON_CONVEYOR:
    case MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN:
        answered = carry(s, &c);
        break;
    case MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING:
        answered = roll(s, &c);
        break;
    default:
        answered = answer(s, &c, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND, "unknown action");
    }
    if (answered)
        return 1;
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
        const int st = gripper_grasp(s, o, why);
        if (st)
            return st;
        /* The lift goes straight up from where the grasp happened. */
        seg_t *lift = &s->segs[s->iseg + 1];
        if (s->iseg + 1 < s->nsegs && isnan(lift->goal[0]))
            lift->goal[0] = s->pref[0], lift->goal[1] = s->pref[1];
        return 0;
    }
    case EV_RELEASE_PLACE:
    case EV_RELEASE_BIN:
        return gripper_release(s, o, ev == EV_RELEASE_PLACE, why);
    case EV_BIN_CHECK:
        return conveyor_bin_check(s, o, why);
    case EV_INSPECT:
        return sense_inspect(s, o, why);
    case EV_ROLL:
        sense_roll_predict(s);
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

/* Starts segment g: its start pose, its duration and the camera's samples.
 * Returns -1 after failing the action. */
static int segment_begin(sim_t *s, const seg_t *g)
{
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
        plan_goal(s, g, p1);
        s->seg_T = plan_segment_duration(s, s->seg_p0, s->seg_roll0, p1, s->seg_roll0 + g->droll);
        if (s->seg_T < 0) {
            command_fail(s, MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE, "path leaves the arm's reach");
            return -1;
        }
        if (g->track) /* the onion moves on while we approach */
            s->seg_T = plan_segment_duration(s, s->seg_p0, s->seg_roll0, p1, s->seg_roll0);
    } else {
        s->seg_T = g->dwell;
    }
    return 0;
}

/* The Cartesian reference at phase tau of segment g. */
static void segment_reference(sim_t *s, const seg_t *g, double tau)
{
    double p1[3];
    plan_goal(s, g, p1);
    if (g->kind == SEG_MOVE) {
        const double f = smooth01(tau);
        for (int k = 0; k < 3; ++k)
            s->pref[k] = s->seg_p0[k] + f * (p1[k] - s->seg_p0[k]);
        s->rollref = s->seg_roll0 + f * g->droll;
    } else if (s->iseg > 0 && ((s->segs[s->iseg - 1].track && s->held < 0) ||
                               s->segs[s->iseg - 1].track == TRACK_BELT)) {
        /* Sealing on, or releasing onto, the moving belt: move with it. */
        double pg[3];
        plan_goal(s, &s->segs[s->iseg - 1], pg);
        memcpy(s->pref, pg, sizeof pg);
    }
}

/* A segment whose time is up is done once the joints have caught up with
 * the reference: its event fires and the next segment begins. */
static void segment_end(sim_t *s, const seg_t *g, double qnext[NJ])
{
    double err = 0;
    for (int j = 0; j < NJ; ++j)
        err = fmax(err, fabs(s->arm.q[j] - qnext[j]));
    if (!(err < 0.01 || s->t - s->seg_t0 > s->seg_T + 1.0 || g->kind == SEG_DWELL))
        return;
    if (err >= 0.01 && g->kind != SEG_DWELL) {
        command_fail(s, MEMTIRL_ARM_RESULT_T_STATUS_TIMEOUT, "joints did not reach the path's end");
        memcpy(qnext, s->qref, sizeof s->qref);
        return;
    }
    const char *why = "";
    const int st = fire_event(s, g->event, &why);
    if (st) {
        command_fail(s, st, why);
        memcpy(qnext, s->qref, sizeof s->qref);
        return;
    }
    s->iseg++;
    s->seg_started = 0;
}

void command_step(sim_t *s, double qnext[NJ])
{
    const double dt = s->cfg.step;
    if (s->t - s->cmd_start > COMMAND_TIMEOUT) {
        command_fail(s, MEMTIRL_ARM_RESULT_T_STATUS_TIMEOUT, "macro-action took too long");
        return;
    }
    if (s->iseg >= s->nsegs) {
        complete_command(s);
        return;
    }
    seg_t *g = &s->segs[s->iseg];
    if ((g->track == TRACK_ONION || g->track == TRACK_ONION_Z) && s->held < 0) {
        const onion_t *tgt = find_onion(s, s->cmd_target);
        if (!tgt || !on_conveyor(tgt)) {
            command_fail(s, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE, "onion left the belt during the approach");
            return;
        }
    }
    if (!s->seg_started && segment_begin(s, g) != 0)
        return;
    const double tau = (s->t + dt - s->seg_t0) / s->seg_T;
    segment_reference(s, g, tau);
    if (arm_ik_near(s->pref, s->rollref, s->qref, qnext) != 0) {
        command_fail(s, MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE, "path leaves the arm's reach");
        memcpy(qnext, s->qref, sizeof s->qref);
        return;
    }
    s->max_z = fmax(s->max_z, s->pref[2]);
    if (g->sample_views && s->t >= s->next_view_sample)
        sense_sample_inspection_view(s);
    if (s->arm_hit) {
        command_fail(s, MEMTIRL_ARM_RESULT_T_STATUS_COLLISION,
                    s->arm_hit == 2 ? "the arm hit itself" : "gripper hit something in the workspace");
        memcpy(qnext, s->qref, sizeof s->qref);
        return;
    }
    if (tau >= 1.0)
        segment_end(s, g, qnext);
}

const memtirl_arm_result_t *sim_last_result(const sim_t *s) { return &s->result; }
