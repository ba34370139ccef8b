/* memtirl-executor: one step of a behaviour, as a pipeline of stages that
 * each hand the next a step_t:
 *   map      the latest WORLD_STATE to the MDP state s of the onion in focus
 *   choose   the action a from the behaviour's table
 *   target   the onion a claim takes
 *   command  send ARM_COMMAND, wait for its ARM_RESULT (or the world's word)
 *   observe  wait for the world after it, move the focus, map s'
 *   record   append (s, a, s') to the segment
 * A stage returns STEP_NEXT to go on, or the step's result (enum
 * step_result), having ended the segment where the world broke it. */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <string.h>

#include "daemon.h"
#include "memtirl_arm_command_t.h"
#include "memtirl_arm_result_t.h"

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_arm_command_t)

#define STEP_NEXT (-1)

typedef struct step {
    const ex_behaviour_t *b;
    int target_batches; /* evaluate: a claim's idle wait ends at this many batches */
    int s;              /* the MDP state the action is taken in */
    om_state_t f;       /* its factors */
    int64_t run_id;     /* the simulator run s was mapped in */
    int a;
    int32_t claimed;    /* the onion a claim takes, or -1 */
    int claimed_from_list;
    int result_ok;      /* the action succeeded (or the world shows it done) */
    int s2;             /* the state after it */
} step_t;

static int step_map(executor_t *st, step_t *p)
{
    if (st->world.arm_busy) {
        int64_t c = st->world_count;
        int w = exd_pump_until(st, exd_cond_world_after, &c, st->opt.world_timeout);
        if (w != W_OK && w != W_TIMEOUT)
            return exd_step_from_wait(w);
        if (w == W_TIMEOUT)
            return STEP_IDLE;
    }
    int m = ex_map_state(&st->world, &st->focus, &st->inspected, &p->s);
    if (m != EX_MAP_OK) {
        if (m == EX_MAP_FOCUS_GONE)
            st->onions_vanished++;
        if (m == EX_MAP_INCONSISTENT)
            report(st, "world state is no MDP state (focus %d)", st->focus.id);
        /* The MDP's state is about an onion, not a particular one: if the
         * new focus has the factors of the last recorded state, the segment
         * goes on (checked below); else it ends there. */
        if (exd_refocus(st) != 0) {
            if (st->demo_active)
                exd_resync(st);
            return exd_idle_for_onions(st, p->target_batches);
        }
        m = ex_map_state(&st->world, &st->focus, &st->inspected, &p->s);
        if (m != EX_MAP_OK) {
            /* wait for a newer world rather than spin on an inconsistent one */
            int64_t c = st->world_count;
            int w = st->lockstep ? exd_wait_granting(st, NULL, NULL, 0.05, 0.05)
                                 : exd_pump_until(st, exd_cond_world_after, &c, st->opt.world_timeout);
            return w == W_OK || w == W_TIMEOUT ? STEP_IDLE : exd_step_from_wait(w);
        }
    }
    if (st->demo_active && p->s != st->demo.states[st->demo.n]) {
        exd_info(st, "world moved outside an action (state %d, expected %d)", p->s,
                 st->demo.states[st->demo.n]);
        exd_resync(st);
    }
    if (!st->demo_active) {
        ex_demo_start(&st->demo, p->s);
        st->demo_active = 1;
    }
    p->run_id = st->world.run_id;
    return STEP_NEXT;
}

static void step_choose(executor_t *st, step_t *p)
{
    int replaced = 0;
    p->a = ex_policy_action(p->b, p->s, &st->rng_policy, &replaced);
    if (replaced) {
        st->inadmissible_actions++;
        char name[96];
        report(st, "policy action %d not admissible in %s; took %s", p->b->policy[p->s],
               om_state_name(p->s, name, sizeof name) ? name : "?", om_action_name(p->a));
    }
    om_state_decode(p->s, &p->f);
}

static int is_claim(int a)
{
    return a == OM_ACT_CLAIM_NEW_ONION || a == OM_ACT_CLAIM_NEXT_IN_LIST;
}

static int step_target(executor_t *st, step_t *p)
{
    p->claimed = -1;
    p->claimed_from_list = 0;
    if (p->a == OM_ACT_CLAIM_NEW_ONION ||
        (p->a == OM_ACT_CLAIM_NEXT_IN_LIST && p->f.list != OM_LIST_NOT_EMPTY)) {
        p->claimed = ex_pick_new_onion(&st->world, &st->inspected, &st->rng_target);
    } else if (p->a == OM_ACT_CLAIM_NEXT_IN_LIST) {
        p->claimed = ex_next_in_list(&st->world, st->focus.id);
        p->claimed_from_list = 1;
    }
    if (is_claim(p->a) && p->claimed < 0)
        return exd_idle_for_onions(st, p->target_batches);
    return STEP_NEXT;
}

/* Sends the step's ARM_COMMAND with a fresh id; returns the world count at
 * sending, for exd_cond_result_or_idle. */
static int64_t send_command(executor_t *st, const step_t *p)
{
    memtirl_arm_command_t c;
    memset(&c, 0, sizeof c);
    c.utime = mt_wall_us();
    c.seq = st->command_seq++;
    c.command_id = st->next_command_id++;
    c.action = (int8_t)p->a;
    c.target_onion = ex_command_target(p->a, st->focus.id, p->claimed);
    st->pending_id = c.command_id;
    st->have_result = 0;
    st->done_seen_us = 0;
    int64_t sent_count = st->world_count;
    memtirl_arm_command_t_publish_signed(st->auth, st->lcm, "ARM_COMMAND", &c);
    st->commands_sent++;
    return sent_count;
}

static int step_command(executor_t *st, step_t *p)
{
    p->result_ok = 0;
    for (int attempt = 0;; ++attempt) {
        int64_t sent_count = send_command(st, p);
        int w;
        for (;;) {
            /* In lockstep a slow machine only makes the action take longer in
             * wall time: while its simulated time moves, keep waiting. */
            const int64_t t = st->world.sim_utime;
            w = exd_pump_until(st, exd_cond_result_or_idle, &sent_count, st->opt.result_timeout);
            if (w != W_TIMEOUT || !st->lockstep || st->world.sim_utime == t || !st->world.arm_busy)
                break;
        }
        if (w != W_OK && w != W_TIMEOUT) {
            st->pending_id = -1;
            return exd_step_from_wait(w);
        }
        if (w == W_TIMEOUT || !st->have_result) {
            st->results_timed_out++;
            report(st, "no ARM_RESULT for command %" PRId64 " (%s)%s", st->pending_id,
                   om_action_name(p->a), w == W_TIMEOUT ? " within the timeout" : "; world shows it done");
            if (w == W_TIMEOUT) {
                /* The outcome is unknown: a segment cannot vouch for it. */
                st->pending_id = -1;
                if (st->demo_active)
                    exd_resync(st);
                return STEP_BREAK;
            }
            p->result_ok = 1; /* judged from the world below */
            st->result_world_count = st->world_count;
            break;
        }
        if (st->result_status == MEMTIRL_ARM_RESULT_T_STATUS_BUSY && attempt < 3) {
            st->retries++;
            int64_t cnt = st->world_count;
            int w2 = exd_pump_until(st, exd_cond_world_after, &cnt, st->opt.world_timeout);
            if (w2 != W_OK && w2 != W_TIMEOUT)
                return exd_step_from_wait(w2);
            continue;
        }
        p->result_ok = st->result_status == MEMTIRL_ARM_RESULT_T_STATUS_OK;
        if (!p->result_ok) {
            st->results_failed++;
            st->outcome.failed_actions++;
            if (st->result_status == MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE)
                st->onions_vanished++;
        }
        st->consecutive_failures = p->result_ok ? 0 : st->consecutive_failures + 1;
        break;
    }
    st->pending_id = -1;
    return STEP_NEXT;
}

/* Where the focus goes after a successful action, before the world shows it. */
static void move_focus(executor_t *st, const step_t *p)
{
    if (!p->result_ok)
        return;
    if (is_claim(p->a)) {
        ex_focus_set(&st->focus, p->claimed, p->claimed_from_list);
    } else if (p->a == OM_ACT_PLACE_IN_BIN && st->focus.id == st->result_target) {
        /* Its batch may be resolved (and the onion no longer shown) before
         * the next world state: the bin is absorbing, so it stays there. */
        st->focus.last_location = OM_ONION_IN_BIN;
    } else if (p->a == OM_ACT_INSPECT_AFTER_PICKING) {
        ex_inspected_add(&st->inspected, st->focus.id);
    } else if (p->a == OM_ACT_INSPECT_WITHOUT_PICKING) {
        /* The MDP's roll moves the focus to the first onion it lists, or to
         * an onion it left unknown when it found no blemish. */
        int32_t next = ex_next_in_list(&st->world, -1);
        if (next >= 0)
            ex_focus_set(&st->focus, next, 1);
        else if ((next = ex_pick_new_onion(&st->world, &st->inspected, &st->rng_target)) >= 0)
            ex_focus_set(&st->focus, next, 0);
    }
}

static int step_observe(executor_t *st, step_t *p)
{
    int64_t after = st->result_world_count;
    int w = exd_pump_until(st, exd_cond_world_after, &after, st->opt.world_timeout);
    if (w != W_OK) {
        if (w == W_TIMEOUT) {
            st->results_timed_out++;
            report(st, "no WORLD_STATE after command result");
            if (st->demo_active)
                exd_resync(st);
            return STEP_BREAK;
        }
        return exd_step_from_wait(w);
    }
    move_focus(st, p);
    p->s2 = -1;
    int m = ex_map_state(&st->world, &st->focus, &st->inspected, &p->s2);
    if (m == EX_MAP_OK)
        return STEP_NEXT;
    p->s2 = -1;
    if (m == EX_MAP_FOCUS_GONE)
        st->onions_vanished++;
    /* A failed action whose onion left the belt meanwhile (over the end,
     * during the approach) is the MDP's no-op if another onion with the same
     * factors can take the focus: the state is about an onion, not a
     * particular one. Anything else ends the segment. */
    if (!p->result_ok && m == EX_MAP_FOCUS_GONE && exd_hand_over_focus(st, p->s) == 0) {
        p->s2 = p->s;
        st->focus_handovers++;
        return STEP_NEXT;
    }
    char n1[96], n2[96];
    exd_info(st, "focus lost after %s (%s): %s, then %s", om_action_name(p->a), p->result_ok ? "ok" : "failed",
             om_state_name(p->s, n1, sizeof n1),
             ex_map_state(&st->world, &st->focus, &st->inspected, &p->s2) == EX_MAP_OK
                 ? om_state_name(p->s2, n2, sizeof n2) : "no onion");
    exd_resync(st);
    return STEP_BREAK;
}

static int step_record(executor_t *st, const step_t *p)
{
    if (p->a == OM_ACT_PICK && p->f.onion == OM_ONION_PLACED && p->result_ok)
        st->outcome.pick_place_cycles++;
    ex_focus_update(&st->focus, &st->world);
    if (ex_demo_append(&st->demo, p->a, p->s2) != 0) {
        char n1[96], n2[96];
        if (st->world.run_id != p->run_id) {
            /* the simulator was reset while the command was on its way */
            exd_info(st, "run changed during %s: new segment", om_action_name(p->a));
            exd_resync(st);
            return STEP_BREAK;
        }
        st->unmodelled++;
        report(st, "unmodelled transition %s -%s-> %s", om_state_name(p->s, n1, sizeof n1),
               om_action_name(p->a), om_state_name(p->s2, n2, sizeof n2));
        exd_resync(st);
        return STEP_BREAK;
    }
    st->steps++;
    if (st->consecutive_failures >= st->opt.max_failures) {
        /* A deterministic policy in an unchanged state repeats the failing
         * action; end the segment and let the next batch change the world. */
        report(st, "%s failed %d times in a row: waiting for the next batch", om_action_name(p->a),
               st->consecutive_failures);
        st->consecutive_failures = 0;
        exd_resync(st);
        int r = exd_idle_for_onions(st, p->target_batches);
        return r == STEP_IDLE ? STEP_BREAK : r;
    }
    return STEP_OK;
}

/* One step of behaviour @p b. Returns STEP_OK when a step was recorded,
 * STEP_BREAK when the segment ended (it has been finished), STEP_IDLE when
 * nothing was done but waiting, or why a wait was interrupted. */
int exd_run_step(executor_t *st, const ex_behaviour_t *b, int target_batches)
{
    step_t p = {.b = b, .target_batches = target_batches, .claimed = -1, .s2 = -1};
    int r;
    if ((r = step_map(st, &p)) != STEP_NEXT)
        return r;
    step_choose(st, &p);
    if ((r = step_target(st, &p)) != STEP_NEXT)
        return r;
    if ((r = step_command(st, &p)) != STEP_NEXT)
        return r;
    if ((r = step_observe(st, &p)) != STEP_NEXT)
        return r;
    return step_record(st, &p);
}
