/* memtirl-executor: the LCM receive handlers and EXECUTOR_STATUS. A handler
 * only validates a message and copies it into the state struct; what to do
 * about it is decided by whoever waits (bus_loop.c). */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "daemon.h"
#include "memtirl_arm_result_t.h"
#include "memtirl_batch_result_t.h"
#include "memtirl_learned_model_t.h"
#include "memtirl_world_state_t.h"

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_executor_status_t)

void exd_info(executor_t *st, const char *fmt, ...)
{
    if (!st->opt.verbose)
        return;
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "memtirl-executor: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

/* ---------------------------------------------------------------- handlers */

/* The one receive gate: every datagram passes here before anything decodes
 * it. Runs the channel's generated wire check; a refusal is counted by reason
 * and in *rejected. Returns 0 when the bytes may be decoded. */
static int accept_msg(executor_t *st, const char *channel, const char *verb, const lcm_recv_buf_t *rbuf,
                      memtirl_wire_check_fn check, int64_t *rejected)
{
    char why[300];
    memtirl_wire_reason_t r;
    if (ex_wire_check(check, rbuf->data, rbuf->data_size, &r, why, sizeof why) == 0)
        return 0;
    memtirl_wire_count(st->wire_rejected, r);
    (*rejected)++;
    report(st, "%s %s: %s", channel, verb, why);
    return -1;
}

void exd_on_world(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    executor_t *st = user;
    char why[200];
    (void)channel;
    if (accept_msg(st, "WORLD_STATE", "dropped", rbuf, memtirl_wire_check_world_state_t,
                   &st->messages_rejected) != 0)
        return;
    memtirl_world_state_t m;
    if (memtirl_world_state_t_decode(rbuf->data, 0, (int)rbuf->data_size, &m) < 0) {
        st->messages_rejected++;
        report(st, "WORLD_STATE dropped: does not decode");
        return;
    }
    ex_world_t w;
    int rc = ex_world_from_msg(&m, &w, why, sizeof why);
    const int lockstep = m.lockstep != 0;
    const double time_left = m.batch_time_left;
    memtirl_world_state_t_decode_cleanup(&m);
    if (rc != 0) {
        st->messages_rejected++;
        report(st, "WORLD_STATE dropped: %s", why);
        return;
    }
    /* A lockstep simulator repeats its held state with the same seq: proof
     * of life, not news (waits for a newer world must not end on it). */
    if (st->have_world && !st->sim_silent && w.run_id == st->world.run_id && w.seq == st->world.seq) {
        st->world_rx_us = mt_monotonic_us();
        return;
    }
    /* A reordered or duplicated datagram is older than what we hold. Once the
     * simulator is considered lost anything goes: a restarted simulator can
     * reuse the run_id and start its seq again at 0. */
    if (st->have_world && !st->sim_silent && w.run_id == st->world.run_id &&
        w.seq <= st->world.seq)
        return;
    /* An interruption is counted once whether it shows as silence, as a new
     * run_id, or both. */
    if (st->have_world && w.run_id != st->run_id) {
        if (st->expect_reset) {
            st->expect_reset = 0;
        } else {
            st->restart_pending = 1;
            if (!st->sim_silent)
                st->sim_restarts++;
            report(st, "simulator run changed from %" PRId64 " to %" PRId64 " (restart or reset)",
                   st->run_id, w.run_id);
        }
    }
    if (st->sim_silent) {
        st->sim_restarts++;
        report(st, "simulator is back (run %" PRId64 ")", w.run_id);
    }
    if (!st->have_world && st->expect_reset)
        st->expect_reset = 0;
    st->run_id = w.run_id;
    st->world = w;
    st->lockstep = lockstep;
    st->batch_time_left = time_left;
    st->have_world = 1;
    st->world_rx_us = mt_monotonic_us();
    st->world_count++;
    st->sim_silent = 0;
}

void exd_on_arm_result(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    executor_t *st = user;
    (void)channel;
    if (accept_msg(st, "ARM_RESULT", "dropped", rbuf, memtirl_wire_check_arm_result_t,
                   &st->messages_rejected) != 0)
        return;
    memtirl_arm_result_t m;
    if (memtirl_arm_result_t_decode(rbuf->data, 0, (int)rbuf->data_size, &m) < 0) {
        st->messages_rejected++;
        report(st, "ARM_RESULT dropped: does not decode");
        return;
    }
    if (m.command_id == st->pending_id && !st->have_result) {
        st->have_result = 1;
        st->result_status = m.status;
        st->result_target = m.target_onion;
        st->result_world_count = st->world_count;
        if (m.status != MEMTIRL_ARM_RESULT_T_STATUS_OK)
            exd_info(st, "command %" PRId64 " (%s) failed: status %d %s", m.command_id,
                 om_action_name(m.action) ? om_action_name(m.action) : "?", m.status, m.detail);
    }
    /* results of other commands (late ones we gave up on, other senders) are ignored */
    memtirl_arm_result_t_decode_cleanup(&m);
}

void exd_on_batch(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    executor_t *st = user;
    (void)channel;
    if (accept_msg(st, "BATCH_RESULT", "dropped", rbuf, memtirl_wire_check_batch_result_t,
                   &st->messages_rejected) != 0)
        return;
    memtirl_batch_result_t m;
    if (memtirl_batch_result_t_decode(rbuf->data, 0, (int)rbuf->data_size, &m) < 0) {
        st->messages_rejected++;
        report(st, "BATCH_RESULT dropped: does not decode");
        return;
    }
    if (st->collecting && m.run_id == st->collect_run_id) {
        ex_outcome_t o = st->outcome;
        if (ex_outcome_add_batch(&o, &m) != 0) {
            st->messages_rejected++;
            report(st, "BATCH_RESULT %d dropped: inconsistent", m.batch_id);
        } else {
            st->outcome = o;
            st->batches_this_run++;
            exd_info(st, "batch %d: %d onions, running TP %d FP %d FN %d TN %d", m.batch_id,
                 m.num_onions, o.tp, o.fp, o.fn, o.tn);
        }
    }
    memtirl_batch_result_t_decode_cleanup(&m);
}

void exd_on_model(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    executor_t *st = user;
    char why[300];
    (void)channel;
    ex_model_t m;
    if (accept_msg(st, "LEARNED_MODEL", "rejected: malformed learned_model_t", rbuf,
                   memtirl_wire_check_learned_model_t, &st->models_rejected) != 0)
        return;
    if (ex_model_from_bytes(rbuf->data, rbuf->data_size, &m, why, sizeof why) != 0) {
        st->models_rejected++;
        report(st, "LEARNED_MODEL rejected: %s", why);
        return;
    }
    if (st->have_model) {
        /* The run in progress keeps the model it started with; --follow
         * evaluates the newest one heard after it. */
        if (st->opt.follow_models >= 0 && ex_follow_offer(&st->follow, &m))
            exd_info(st, "model %" PRId64 " heard; evaluated after the current one", m.model_id);
        return;
    }
    st->model = m;
    st->have_model = 1;
    exd_info(st, "model %" PRId64 " (%s) with %d behaviours", m.model_id, m.method, m.num_behaviours);
}

/* ------------------------------------------------------------------ status */

void exd_publish_status(executor_t *st)
{
    memtirl_executor_status_t s;
    memset(&s, 0, sizeof s);
    s.utime = mt_wall_us();
    s.seq = st->status_seq++;
    s.mode = (int8_t)st->opt.mode;
    s.state = st->state;
    s.uptime = (mt_monotonic_us() - st->start_us) / 1e6;
    s.model_id = st->have_model ? st->model.model_id : -1;
    s.behaviour = st->behaviour;
    s.episode = st->episode;
    s.episodes_total = st->opt.mode == MEMTIRL_EXECUTOR_STATUS_T_MODE_EXPERT
                           ? st->opt.episodes
                           : (st->have_model ? st->model.num_behaviours : 0);
    s.steps = st->steps;
    s.commands_sent = st->commands_sent;
    s.results_timed_out = st->results_timed_out;
    s.results_failed = st->results_failed;
    s.retries = st->retries;
    s.inadmissible_actions = st->inadmissible_actions;
    s.onions_vanished = st->onions_vanished;
    s.sim_restarts = st->sim_restarts;
    s.demonstrations_published = st->demonstrations_published;
    s.models_rejected = st->models_rejected;
    s.messages_rejected = st->messages_rejected;
    s.unmodelled_transitions = st->unmodelled;
    s.resyncs = st->resyncs;
    s.demonstrations_dropped = st->demonstrations_dropped;
    s.last_error = st->log.last;
    memcpy(s.wire_rejected, st->wire_rejected, sizeof s.wire_rejected);
    const memtirl_auth_counters_t ac = memtirl_bus_auth_counters(st->auth);
    s.auth_accepted = ac.accepted;
    s.auth_unsigned = ac.unsigned_msgs;
    s.auth_bad_mac = ac.bad_mac;
    s.auth_replayed = ac.replayed;
    s.auth_unknown_version = ac.unknown_version;
    s.local_only_dropped = memtirl_bus_local_dropped(&st->local);
    memtirl_executor_status_t_publish_signed(st->auth, st->lcm, "EXECUTOR_STATUS", &s);
    st->last_status_us = mt_monotonic_us();
}

