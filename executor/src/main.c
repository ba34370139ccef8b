/* memtirl-executor: runs policy tables of the onion-sorting MDP on the
 * simulated arm.
 *
 * One thread. Everything is a sequence of bounded waits: the control loop
 * sends one ARM_COMMAND, then calls pump_until() with a condition and a
 * deadline; pump_until() polls LCM's file descriptor with a timeout of at
 * most 100 ms, dispatches messages to handlers that only validate and copy
 * into the one state struct, publishes EXECUTOR_STATUS every second, and
 * returns on the condition, the deadline, a signal, a simulator restart or a
 * silent simulator. Nothing waits without a deadline.
 *
 * Against a simulator in lockstep (WORLD_STATE.lockstep) the world holds
 * while the arm is idle: every wait that needs simulated time to pass without
 * a command (for the next batch, for a newer world) first grants it with a
 * SIM_CONTROL STEP, so what happens depends on the world alone, never on how
 * fast this process runs. Its wall-clock timeouts then only detect a lost
 * simulator.
 *
 * Expert mode publishes one DEMONSTRATION (and its DEMONSTRATION_LABEL) per
 * episode; evaluate mode resets the simulator with a seed for each behaviour,
 * runs it for a number of batches and publishes SORT_OUTCOME. See --help and
 * docs/executor.md. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "memtirl/bus_lcm.h"

#include "memtirl/behaviours.h"
#include "memtirl/executor.h"
#include "memtirl/follow.h"
#include "memtirl/proc.h"
#include "memtirl_arm_command_t.h"
#include "memtirl_arm_result_t.h"
#include "memtirl_batch_result_t.h"
#include "memtirl_demonstration_label_t.h"
#include "memtirl_demonstration_t.h"
#include "memtirl_executor_status_t.h"
#include "memtirl_learned_model_t.h"
#include "memtirl_sim_control_t.h"
#include "memtirl_sort_outcome_t.h"
#include "memtirl_world_state_t.h"

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_executor_status_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_sim_control_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_demonstration_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_demonstration_label_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_arm_command_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_sort_outcome_t)

#define PROG "memtirl-executor"

enum wait_result { W_OK = 0, W_TIMEOUT, W_STOP, W_SIM_LOST, W_RESTART };
enum step_result { STEP_OK = 0, STEP_BREAK, STEP_STOP, STEP_SIM_LOST, STEP_RESTART, STEP_IDLE };

typedef struct options {
    const char *lcm_url;
    int mode; /* executor_status_t.MODE_* */
    int episodes;
    int steps;
    int min_steps;
    uint64_t seed;
    const char *model_file;
    const char *experts_file;
    int batches;
    int reset_expert;
    double sim_speed;
    double result_timeout;
    double world_timeout;
    double sim_timeout;
    double startup_timeout;
    double recover_timeout;
    double model_timeout;
    double idle_timeout;
    int max_interruptions;
    int max_failures;
    int64_t demo_id_base;
    int verbose;
    const char *key_file;
    int no_auth;
    int multi_host;
    int follow_models; /* evaluate --follow: models to evaluate, 0 = until a signal, -1 = no --follow */
} options_t;

/* The one state struct of the process. */
typedef struct executor {
    options_t opt;
    lcm_t *lcm;
    memtirl_bus_auth_t *auth; /* signs every message sent, verifies every one received */
    memtirl_bus_local_t local;
    int64_t start_us;
    om_rng_t rng_target, rng_behaviour, rng_policy;

    /* latest world */
    ex_world_t world;
    int have_world;
    int64_t world_rx_us;
    int64_t world_count;
    int64_t run_id;          /* run the executor is working in */
    int expect_reset;        /* a RESET we sent is pending: the next run_id is ours */
    int restart_pending;     /* run_id changed without our RESET */
    int sim_silent;          /* set while the simulator is considered down */
    int lockstep;            /* the latest WORLD_STATE says the simulator runs in lockstep */
    double batch_time_left;  /* of the latest WORLD_STATE, simulated seconds */

    /* the pending command */
    int64_t pending_id;
    int have_result;
    int8_t result_status;
    int32_t result_target;
    int64_t result_world_count;

    /* model */
    ex_model_t model;
    int have_model;
    int behaviour_index[EX_MAX_BEHAVIOURS]; /* index into the experts file */
    ex_follow_t follow;                     /* evaluate --follow: the next model */

    /* batch accounting of the current evaluation run */
    int collecting;
    int64_t collect_run_id;
    int batches_this_run;
    ex_outcome_t outcome;

    /* focus and recording */
    ex_focus_t focus;
    ex_demo_t demo;
    int demo_active;
    ex_inspected_t inspected; /* onions judged by close inspection */

    /* status */
    int8_t state;
    int32_t behaviour;
    int32_t episode;
    int64_t status_seq, command_seq, demo_seq, label_seq, outcome_seq, control_seq;
    int64_t last_status_us;
    int64_t next_command_id;
    int64_t next_demo_id;
    int64_t sender_id; /* demonstration_t.sender_id: this run's first demo_id */
    int consecutive_failures;
    int64_t done_seen_us; /* when the world first showed the pending command done */
    int64_t steps, commands_sent, results_timed_out, results_failed, retries;
    int64_t inadmissible_actions, onions_vanished, sim_restarts, demonstrations_published;
    int64_t models_rejected, messages_rejected, unmodelled, resyncs, demonstrations_dropped;
    int64_t focus_handovers; /* failed steps whose onion left, continued with an equal one */
    int64_t wire_rejected[MEMTIRL_WIRE_NUM_COUNTERS]; /* by memtirl_wire_reason_t - 1 */
    mt_log_t log; /* errors for EXECUTOR_STATUS, printed at most once a second unless --verbose */
} executor_t;

#define report(st, ...) mt_log_error(&(st)->log, __VA_ARGS__)

static void info(executor_t *st, const char *fmt, ...)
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

static void on_world(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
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

static void on_arm_result(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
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
            info(st, "command %" PRId64 " (%s) failed: status %d %s", m.command_id,
                 om_action_name(m.action) ? om_action_name(m.action) : "?", m.status, m.detail);
    }
    /* results of other commands (late ones we gave up on, other senders) are ignored */
    memtirl_arm_result_t_decode_cleanup(&m);
}

static void on_batch(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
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
            info(st, "batch %d: %d onions, running TP %d FP %d FN %d TN %d", m.batch_id,
                 m.num_onions, o.tp, o.fp, o.fn, o.tn);
        }
    }
    memtirl_batch_result_t_decode_cleanup(&m);
}

static void on_model(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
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
            info(st, "model %" PRId64 " heard; evaluated after the current one", m.model_id);
        return;
    }
    st->model = m;
    st->have_model = 1;
    info(st, "model %" PRId64 " (%s) with %d behaviours", m.model_id, m.method, m.num_behaviours);
}

/* ------------------------------------------------------------------ status */

static void publish_status(executor_t *st)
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

/* -------------------------------------------------------------------- pump */

typedef int (*cond_fn)(executor_t *st, const void *arg);

/* Handles LCM traffic until cond() holds or something ends the wait. */
static int pump_until(executor_t *st, cond_fn cond, const void *arg, double timeout_s)
{
    int64_t deadline = mt_monotonic_us() + (int64_t)(timeout_s * 1e6);
    int fd = lcm_get_fileno(st->lcm);
    for (;;) {
        if (mt_signals_received())
            return W_STOP;
        if (st->restart_pending)
            return W_RESTART;
        if (cond && cond(st, arg))
            return W_OK;
        int64_t t = mt_monotonic_us();
        if (t - st->last_status_us >= 1000000)
            publish_status(st);
        if (st->have_world && !st->sim_silent &&
            t - st->world_rx_us > (int64_t)(st->opt.sim_timeout * 1e6)) {
            st->sim_silent = 1;
            report(st, "no WORLD_STATE for %.1f s: simulator lost", st->opt.sim_timeout);
            return W_SIM_LOST;
        }
        if (t >= deadline)
            return W_TIMEOUT;
        int64_t wait_ms = (deadline - t) / 1000 + 1;
        if (wait_ms > 100)
            wait_ms = 100;
        struct pollfd p[2] = {{.fd = fd, .events = POLLIN}, {.fd = mt_signals_fd(), .events = POLLIN}};
        int rc = poll(p, 2, (int)wait_ms);
        if (rc < 0 && errno != EINTR) {
            report(st, "poll: %s", strerror(errno));
            return W_STOP;
        }
        if (rc > 0 && (p[0].revents & POLLIN)) {
            if (lcm_handle(st->lcm) != 0) {
                report(st, "lcm_handle failed");
                return W_STOP;
            }
        }
    }
}

static int cond_have_world(executor_t *st, const void *arg)
{
    (void)arg;
    return st->have_world && !st->sim_silent;
}

static int cond_world_after(executor_t *st, const void *arg)
{
    const int64_t *count = arg;
    return st->world_count > *count && !st->world.arm_busy;
}

static int cond_result_or_idle(executor_t *st, const void *arg)
{
    const int64_t *sent_count = arg;
    if (st->have_result)
        return 1;
    /* A lost ARM_RESULT: the world says our command finished. Two newer
     * states are required so that one published just before the command was
     * taken cannot be mistaken for its end, and the result gets a grace
     * period in case it is merely behind the world state. */
    if (st->world_count > *sent_count + 1 && !st->world.arm_busy &&
        st->world.active_command_id == st->pending_id) {
        int64_t t = mt_monotonic_us();
        if (st->done_seen_us == 0)
            st->done_seen_us = t;
        return t - st->done_seen_us > 500000;
    }
    return 0;
}

static int cond_run_changed(executor_t *st, const void *arg)
{
    const int64_t *old = arg;
    return st->have_world && !st->expect_reset && st->world.run_id != *old;
}

typedef struct idle_arg {
    int32_t max_onion_id;
    int64_t run_id;
    int target_batches;
} idle_arg_t;

/* Highest onion id in the world state: the belt brings onions into the cell
 * in id order, so a higher one is a new onion. */
static int32_t max_onion_id(const executor_t *st)
{
    int32_t m = -1;
    for (int i = 0; i < st->world.num_onions; ++i)
        if (st->world.onions[i].id > m)
            m = st->world.onions[i].id;
    return m;
}

static int cond_claim_possible(executor_t *st, const void *arg)
{
    const idle_arg_t *a = arg;
    if (a->target_batches > 0 && st->batches_this_run >= a->target_batches)
        return 1;
    /* Onions never become unknown again, so only an onion entering the
     * cell (or a new run) can bring a claimable one; waiting for it cannot spin. */
    return st->world.run_id != a->run_id || max_onion_id(st) > a->max_onion_id;
}

/* Waits for the simulator after it went silent or restarted. */
static int wait_for_sim(executor_t *st, double timeout_s)
{
    int8_t saved = st->state;
    st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_WAITING;
    int64_t deadline = mt_monotonic_us() + (int64_t)(timeout_s * 1e6);
    int r;
    do {
        /* the simulator coming back with a new run is what we wait for */
        st->restart_pending = 0;
        r = pump_until(st, cond_have_world, NULL, (deadline - mt_monotonic_us()) / 1e6);
    } while (r == W_RESTART);
    st->restart_pending = 0;
    st->state = saved;
    return r;
}

/* ---------------------------------------------------------------- commands */

static void send_control(executor_t *st, int8_t command, int64_t seed, double speed)
{
    memtirl_sim_control_t c;
    memset(&c, 0, sizeof c);
    c.utime = mt_wall_us();
    c.seq = st->control_seq++;
    c.command = command;
    c.seed = seed;
    c.speed = speed;
    memtirl_sim_control_t_publish_signed(st->auth, st->lcm, "SIM_CONTROL", &c);
}

/* Lockstep: lets the simulator's idle clock run @p seconds of simulated time
 * past the latest world (it stops earlier at a batch change). Returns the
 * simulated time granted up to, or -1 when the simulator runs in real time
 * and time passes by itself. */
static void send_step(executor_t *st, int64_t until_us)
{
    memtirl_sim_control_t c;
    memset(&c, 0, sizeof c);
    c.utime = mt_wall_us();
    c.seq = st->control_seq++;
    c.command = MEMTIRL_SIM_CONTROL_T_COMMAND_STEP;
    c.until_sim_utime = until_us;
    memtirl_sim_control_t_publish_signed(st->auth, st->lcm, "SIM_CONTROL", &c);
}

static int64_t grant_time(executor_t *st, double seconds)
{
    if (!st->lockstep)
        return -1;
    const int64_t until = st->world.sim_utime + (int64_t)llround(seconds * 1e6);
    send_step(st, until);
    return until;
}

typedef struct grant_arg {
    int64_t until_us;      /* the grant's end */
    int64_t run_id;
    int32_t batch_id;
} grant_arg_t;

static int cond_done_or_granted(executor_t *st, const void *arg)
{
    const grant_arg_t *g = arg;
    /* Only a used-up grant ends the wait, never @p done seen in a WORLD_STATE
     * published while the grant runs: which of those arrive before the clock
     * stops depends on wall time, and a command sent then would start at a
     * simulated time the machine's speed chose. The grant is used up when the
     * clock stopped at its end or at a batch change. */
    return !st->world.arm_busy && (st->world.sim_utime >= g->until_us || st->world.run_id != g->run_id ||
                                   st->world.batch_id != g->batch_id);
}

/* Lockstep: waits for @p done while granting the clock @p step_s simulated
 * seconds at a time, for at most @p budget_s simulated seconds. Returns W_OK
 * when @p done holds (or, for a NULL @p done, after the first grant),
 * W_TIMEOUT when the budget is spent or the simulator stops honouring grants,
 * or why the wait was interrupted. */
static int wait_granting(executor_t *st, cond_fn done, const void *done_arg, double step_s, double budget_s)
{
    const int64_t end_us = st->world.sim_utime + (int64_t)llround(budget_s * 1e6);
    for (;;) {
        if (done && done(st, done_arg))
            return W_OK;
        if (st->world.sim_utime >= end_us)
            return W_TIMEOUT;
        double s = step_s;
        if ((double)(end_us - st->world.sim_utime) / 1e6 < s)
            s = (double)(end_us - st->world.sim_utime) / 1e6;
        grant_arg_t g = {grant_time(st, s), st->world.run_id, st->world.batch_id};
        /* A slow machine only makes the grant take longer: while simulated
         * time moves, keep waiting. A grant that moved nothing within
         * --world-timeout was lost: send the same one again (the simulator
         * ignores a repeat), and give up after three. */
        int w, stalled = 0;
        for (;;) {
            const int64_t t = st->world.sim_utime;
            w = pump_until(st, cond_done_or_granted, &g, st->opt.world_timeout);
            if (w != W_TIMEOUT)
                break;
            stalled = st->world.sim_utime == t ? stalled + 1 : 0;
            if (stalled > 3)
                break;
            if (stalled)
                send_step(st, g.until_us);
        }
        if (w != W_OK)
            return w;
        if (!done)
            return W_OK;
    }
}

/* Resets the simulator with @p seed and waits for the new run. */
static int reset_sim(executor_t *st, int64_t seed)
{
    for (int attempt = 0; attempt < 3; ++attempt) {
        int64_t old = st->have_world ? st->world.run_id : INT64_MIN;
        st->expect_reset = 1;
        st->restart_pending = 0;
        send_control(st, MEMTIRL_SIM_CONTROL_T_COMMAND_RESET, seed, 0.0);
        int r = pump_until(st, cond_run_changed, &old, 10.0);
        st->restart_pending = 0;
        if (r == W_OK) {
            if (st->opt.sim_speed >= 0)
                send_control(st, MEMTIRL_SIM_CONTROL_T_COMMAND_SET_SPEED, 0, st->opt.sim_speed);
            ex_focus_set(&st->focus, -1, 0);
            st->demo_active = 0;
            return W_OK;
        }
        if (r == W_STOP)
            return r;
        st->retries++;
        report(st, "simulator did not reset (attempt %d)", attempt + 1);
        if (r == W_SIM_LOST && wait_for_sim(st, st->opt.recover_timeout) != W_OK)
            return W_SIM_LOST;
    }
    st->expect_reset = 0;
    return W_TIMEOUT;
}

/* ------------------------------------------------------------ demonstrations */

static void finish_demo(executor_t *st)
{
    if (!st->demo_active)
        return;
    st->demo_active = 0;
    if (st->opt.mode != MEMTIRL_EXECUTOR_STATUS_T_MODE_EXPERT)
        return;
    if (st->demo.n < st->opt.min_steps) {
        if (st->demo.n > 0)
            st->demonstrations_dropped++;
        return;
    }
    memtirl_demonstration_t d;
    memset(&d, 0, sizeof d);
    d.utime = mt_wall_us();
    d.seq = st->demo_seq++;
    d.demo_id = st->next_demo_id++;
    d.mdp_num_states = OM_NUM_STATES;
    d.num_actions = st->demo.n;
    d.actions = st->demo.actions;
    d.num_states = st->demo.n + 1;
    d.states = st->demo.states;
    d.sender_id = st->sender_id;
    memtirl_demonstration_t_publish_signed(st->auth, st->lcm, "DEMONSTRATION", &d);

    const ex_behaviour_t *b = &st->model.behaviours[st->behaviour];
    memtirl_demonstration_label_t l;
    memset(&l, 0, sizeof l);
    l.utime = d.utime;
    l.seq = st->label_seq++;
    l.demo_id = d.demo_id;
    l.behaviour = st->behaviour_index[st->behaviour];
    l.behaviour_name = (char *)b->name;
    memtirl_demonstration_label_t_publish_signed(st->auth, st->lcm, "DEMONSTRATION_LABEL", &l);
    st->demonstrations_published++;
    info(st, "demonstration %" PRId64 ": %d steps of %s", d.demo_id, d.num_actions, b->name);
}

/* Ends the current segment because the world left the MDP's story. */
static void resync(executor_t *st)
{
    st->resyncs++;
    finish_demo(st);
}

/* -------------------------------------------------------------------- step */

static int step_from_wait(int w)
{
    switch (w) {
    case W_STOP: return STEP_STOP;
    case W_SIM_LOST: return STEP_SIM_LOST;
    case W_RESTART: return STEP_RESTART;
    default: return STEP_OK;
    }
}

/* Chooses a new onion in focus without acting (episode start, lost focus). */
static int refocus(executor_t *st)
{
    /* An onion in the gripper is the only one the MDP's state can be about. */
    int32_t id = st->world.held_onion;
    int from_list = 0;
    if (id < 0)
        id = ex_pick_new_onion(&st->world, &st->inspected, &st->rng_target);
    if (id < 0) {
        id = ex_next_in_list(&st->world, -1);
        from_list = 1;
    }
    ex_focus_set(&st->focus, id, from_list);
    ex_focus_update(&st->focus, &st->world);
    return id >= 0 ? 0 : -1;
}

/* After a failed step whose onion left the belt: a new focus like the one
 * lost (a listed onion for a listed one); 0 when its state equals @p s. */
static int hand_over_focus(executor_t *st, int s)
{
    om_state_t f;
    om_state_decode(s, &f);
    int32_t id = -1;
    if (f.prediction == OM_PRED_BLEMISHED && f.list == OM_LIST_NOT_EMPTY && st->world.held_onion < 0)
        id = ex_next_in_list(&st->world, -1);
    if (id >= 0) {
        ex_focus_set(&st->focus, id, 1);
        ex_focus_update(&st->focus, &st->world);
    } else if (refocus(st) != 0) {
        return -1;
    }
    int s2;
    return ex_map_state(&st->world, &st->focus, &st->inspected, &s2) == EX_MAP_OK && s2 == s ? 0 : -1;
}

/* Waits until a claim can find an onion, i.e. for the belt to bring one into
 * the cell. Never records a step. */
static int idle_for_onions(executor_t *st, int target_batches)
{
    idle_arg_t a = {max_onion_id(st), st->world.run_id, target_batches};
    int w;
    if (st->lockstep) {
        /* Grants of at most half a simulated second, up to the batch end
         * (the clock stops there): the claim is decided only when a grant is
         * used up, so this is how late after an onion's arrival it can be. */
        double step = st->batch_time_left > 0 ? st->batch_time_left + 0.01 : 1.0;
        if (step > 0.5)
            step = 0.5;
        w = wait_granting(st, cond_claim_possible, &a, step, st->opt.idle_timeout);
    } else {
        w = pump_until(st, cond_claim_possible, &a, st->opt.idle_timeout);
    }
    if (w == W_TIMEOUT) {
        report(st, "no onion to claim for %.0f %s s", st->opt.idle_timeout,
               st->lockstep ? "simulated" : "wall");
        return STEP_IDLE;
    }
    return w == W_OK ? STEP_IDLE : step_from_wait(w);
}

/*
 * One step of behaviour @p b: map, act, wait, map again, record.
 * Returns STEP_OK when a step was recorded, STEP_BREAK when the segment
 * ended (it has been finished), STEP_IDLE when nothing was done but waiting,
 * or why the wait was interrupted.
 */
static int run_step(executor_t *st, const ex_behaviour_t *b, int target_batches)
{
    if (st->world.arm_busy) {
        int64_t c = st->world_count;
        int w = pump_until(st, cond_world_after, &c, st->opt.world_timeout);
        if (w != W_OK && w != W_TIMEOUT)
            return step_from_wait(w);
        if (w == W_TIMEOUT)
            return STEP_IDLE;
    }
    int s;
    int m = ex_map_state(&st->world, &st->focus, &st->inspected, &s);
    if (m != EX_MAP_OK) {
        if (m == EX_MAP_FOCUS_GONE)
            st->onions_vanished++;
        if (m == EX_MAP_INCONSISTENT)
            report(st, "world state is no MDP state (focus %d)", st->focus.id);
        /* The MDP's state is about an onion, not a particular one: if the
         * new focus has the factors of the last recorded state, the segment
         * goes on (checked below); else it ends there. */
        if (refocus(st) != 0) {
            if (st->demo_active)
                resync(st);
            return idle_for_onions(st, target_batches);
        }
        m = ex_map_state(&st->world, &st->focus, &st->inspected, &s);
        if (m != EX_MAP_OK) {
            /* wait for a newer world rather than spin on an inconsistent one */
            int64_t c = st->world_count;
            int w = st->lockstep ? wait_granting(st, NULL, NULL, 0.05, 0.05)
                                 : pump_until(st, cond_world_after, &c, st->opt.world_timeout);
            return w == W_OK || w == W_TIMEOUT ? STEP_IDLE : step_from_wait(w);
        }
    }
    if (st->demo_active && s != st->demo.states[st->demo.n]) {
        info(st, "world moved outside an action (state %d, expected %d)", s,
             st->demo.states[st->demo.n]);
        resync(st);
    }
    if (!st->demo_active) {
        ex_demo_start(&st->demo, s);
        st->demo_active = 1;
    }

    const int64_t run_at_s = st->world.run_id;
    int replaced = 0;
    int a = ex_policy_action(b, s, &st->rng_policy, &replaced);
    if (replaced) {
        st->inadmissible_actions++;
        char name[96];
        report(st, "policy action %d not admissible in %s; took %s", b->policy[s],
               om_state_name(s, name, sizeof name) ? name : "?", om_action_name(a));
    }
    om_state_t f;
    om_state_decode(s, &f);
    int32_t claimed = -1;
    int claimed_from_list = 0;
    if (a == OM_ACT_CLAIM_NEW_ONION ||
        (a == OM_ACT_CLAIM_NEXT_IN_LIST && f.list != OM_LIST_NOT_EMPTY)) {
        claimed = ex_pick_new_onion(&st->world, &st->inspected, &st->rng_target);
    } else if (a == OM_ACT_CLAIM_NEXT_IN_LIST) {
        claimed = ex_next_in_list(&st->world, st->focus.id);
        claimed_from_list = 1;
    }
    if ((a == OM_ACT_CLAIM_NEW_ONION || a == OM_ACT_CLAIM_NEXT_IN_LIST) && claimed < 0)
        return idle_for_onions(st, target_batches);

    int result_ok = 0;
    for (int attempt = 0;; ++attempt) {
        memtirl_arm_command_t c;
        memset(&c, 0, sizeof c);
        c.utime = mt_wall_us();
        c.seq = st->command_seq++;
        c.command_id = st->next_command_id++;
        c.action = (int8_t)a;
        c.target_onion = ex_command_target(a, st->focus.id, claimed);
        st->pending_id = c.command_id;
        st->have_result = 0;
        st->done_seen_us = 0;
        int64_t sent_count = st->world_count;
        memtirl_arm_command_t_publish_signed(st->auth, st->lcm, "ARM_COMMAND", &c);
        st->commands_sent++;
        int w;
        for (;;) {
            /* In lockstep a slow machine only makes the action take longer in
             * wall time: while its simulated time moves, keep waiting. */
            const int64_t t = st->world.sim_utime;
            w = pump_until(st, cond_result_or_idle, &sent_count, st->opt.result_timeout);
            if (w != W_TIMEOUT || !st->lockstep || st->world.sim_utime == t || !st->world.arm_busy)
                break;
        }
        if (w != W_OK && w != W_TIMEOUT) {
            st->pending_id = -1;
            return step_from_wait(w);
        }
        if (w == W_TIMEOUT || !st->have_result) {
            st->results_timed_out++;
            report(st, "no ARM_RESULT for command %" PRId64 " (%s)%s", c.command_id,
                   om_action_name(a), w == W_TIMEOUT ? " within the timeout" : "; world shows it done");
            if (w == W_TIMEOUT) {
                /* The outcome is unknown: a segment cannot vouch for it. */
                st->pending_id = -1;
                if (st->demo_active)
                    resync(st);
                return STEP_BREAK;
            }
            result_ok = 1; /* judged from the world below */
            st->result_world_count = st->world_count;
            break;
        }
        if (st->result_status == MEMTIRL_ARM_RESULT_T_STATUS_BUSY && attempt < 3) {
            st->retries++;
            int64_t cnt = st->world_count;
            int w2 = pump_until(st, cond_world_after, &cnt, st->opt.world_timeout);
            if (w2 != W_OK && w2 != W_TIMEOUT)
                return step_from_wait(w2);
            continue;
        }
        result_ok = st->result_status == MEMTIRL_ARM_RESULT_T_STATUS_OK;
        if (!result_ok) {
            st->results_failed++;
            st->outcome.failed_actions++;
            if (st->result_status == MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE)
                st->onions_vanished++;
        }
        st->consecutive_failures = result_ok ? 0 : st->consecutive_failures + 1;
        break;
    }
    st->pending_id = -1;

    int64_t after = st->result_world_count;
    int w = pump_until(st, cond_world_after, &after, st->opt.world_timeout);
    if (w != W_OK) {
        if (w == W_TIMEOUT) {
            st->results_timed_out++;
            report(st, "no WORLD_STATE after command result");
            if (st->demo_active)
                resync(st);
            return STEP_BREAK;
        }
        return step_from_wait(w);
    }

    if (result_ok && (a == OM_ACT_CLAIM_NEW_ONION || a == OM_ACT_CLAIM_NEXT_IN_LIST)) {
        ex_focus_set(&st->focus, claimed, claimed_from_list);
    } else if (result_ok && a == OM_ACT_PLACE_IN_BIN && st->focus.id == st->result_target) {
        /* Its batch may be resolved (and the onion no longer shown) before
         * the next world state: the bin is absorbing, so it stays there. */
        st->focus.last_location = OM_ONION_IN_BIN;
    } else if (result_ok && a == OM_ACT_INSPECT_AFTER_PICKING) {
        ex_inspected_add(&st->inspected, st->focus.id);
    } else if (result_ok && a == OM_ACT_INSPECT_WITHOUT_PICKING) {
        /* The MDP's roll moves the focus to the first onion it lists, or to
         * an onion it left unknown when it found no blemish. */
        int32_t next = ex_next_in_list(&st->world, -1);
        if (next >= 0)
            ex_focus_set(&st->focus, next, 1);
        else if ((next = ex_pick_new_onion(&st->world, &st->inspected, &st->rng_target)) >= 0)
            ex_focus_set(&st->focus, next, 0);
    }
    int s2 = -1;
    m = ex_map_state(&st->world, &st->focus, &st->inspected, &s2);
    if (m != EX_MAP_OK) {
        s2 = -1;
        if (m == EX_MAP_FOCUS_GONE)
            st->onions_vanished++;
        /* A failed action whose onion left the belt meanwhile (over the
         * end, during the approach) is the MDP's no-op if another onion
         * with the same factors can take the focus: the state is about an
         * onion, not a particular one. Anything else ends the segment. */
        const int same = !result_ok && m == EX_MAP_FOCUS_GONE && hand_over_focus(st, s) == 0;
        if (same)
            s2 = s;
        if (!same) {
            char n1[96], n2[96];
            info(st, "focus lost after %s (%s): %s, then %s", om_action_name(a), result_ok ? "ok" : "failed",
                 om_state_name(s, n1, sizeof n1),
                 ex_map_state(&st->world, &st->focus, &st->inspected, &s2) == EX_MAP_OK
                     ? om_state_name(s2, n2, sizeof n2) : "no onion");
            resync(st);
            return STEP_BREAK;
        }
        st->focus_handovers++;
    }
    if (a == OM_ACT_PICK && f.onion == OM_ONION_PLACED && result_ok)
        st->outcome.pick_place_cycles++;
    ex_focus_update(&st->focus, &st->world);
    if (ex_demo_append(&st->demo, a, s2) != 0) {
        char n1[96], n2[96];
        if (st->world.run_id != run_at_s) {
            /* the simulator was reset while the command was on its way */
            info(st, "run changed during %s: new segment", om_action_name(a));
            resync(st);
            return STEP_BREAK;
        }
        st->unmodelled++;
        report(st, "unmodelled transition %s -%s-> %s", om_state_name(s, n1, sizeof n1),
               om_action_name(a), om_state_name(s2, n2, sizeof n2));
        resync(st);
        return STEP_BREAK;
    }
    st->steps++;
    if (st->consecutive_failures >= st->opt.max_failures) {
        /* A deterministic policy in an unchanged state repeats the failing
         * action; end the segment and let the next batch change the world. */
        report(st, "%s failed %d times in a row: waiting for the next batch", om_action_name(a),
               st->consecutive_failures);
        st->consecutive_failures = 0;
        resync(st);
        int r = idle_for_onions(st, target_batches);
        return r == STEP_IDLE ? STEP_BREAK : r;
    }
    return STEP_OK;
}

/* ------------------------------------------------------------------- modes */

/* Recovers from a lost or restarted simulator. Returns 0 or an exit code. */
static int recover(executor_t *st, int why)
{
    if (st->demo_active)
        resync(st);
    ex_focus_set(&st->focus, -1, 0);
    if (why == STEP_SIM_LOST) {
        if (wait_for_sim(st, st->opt.recover_timeout) != W_OK)
            return mt_signals_received() ? MT_EXIT_OK : MT_EXIT_PEER_LOST;
    }
    st->restart_pending = 0;
    return 0;
}

static int run_expert(executor_t *st)
{
    if (st->opt.reset_expert && reset_sim(st, (int64_t)st->opt.seed) != W_OK)
        return mt_signals_received() ? MT_EXIT_OK : MT_EXIT_PEER_LOST;
    int interruptions = 0;
    st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_RUNNING;
    while (!mt_signals_received() && (st->opt.episodes == 0 || st->demonstrations_published < st->opt.episodes)) {
        st->behaviour = (int32_t)om_rng_below(&st->rng_behaviour, (uint32_t)st->model.num_behaviours);
        st->episode = (int32_t)st->demonstrations_published;
        const ex_behaviour_t *b = &st->model.behaviours[st->behaviour];
        int64_t published = st->demonstrations_published;
        int idle = 0;
        /* An episode lasts until one demonstration of it is published. */
        while (!mt_signals_received() && st->demonstrations_published == published) {
            int r = run_step(st, b, 0);
            if (r == STEP_STOP)
                break;
            if (r == STEP_SIM_LOST || r == STEP_RESTART) {
                if (++interruptions > st->opt.max_interruptions) {
                    report(st, "simulator interrupted %d times: giving up", interruptions);
                    return MT_EXIT_PEER_LOST;
                }
                int rc = recover(st, r);
                if (rc != 0)
                    return rc;
                continue;
            }
            if (r == STEP_IDLE) {
                if (++idle > 3 && st->demo_active && st->demo.n >= st->opt.min_steps)
                    finish_demo(st); /* the world has nothing more to show this episode */
                continue;
            }
            idle = 0;
            if (st->demo_active && st->demo.n >= st->opt.steps)
                finish_demo(st);
        }
    }
    finish_demo(st);
    st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_DONE;
    publish_status(st);
    return MT_EXIT_OK;
}

static void print_double(double v)
{
    if (isnan(v))
        printf(" %7s", "-");
    else
        printf(" %7.1f", v);
}

static int run_evaluate(executor_t *st)
{
    int interruptions = 0;
    printf("# model %" PRId64 " (%s), %d batches per behaviour, simulator seed %" PRIu64 "\n",
           st->model.model_id, st->model.method, st->opt.batches, st->opt.seed);
    printf("%-24s %3s %3s %3s %3s %7s %7s %6s %6s %6s %6s\n", "behaviour", "TP", "FP", "FN", "TN",
           "P%", "R%", "onions", "failed", "cycles", "steps");
    fflush(stdout);
    for (int bi = 0; bi < st->model.num_behaviours && !mt_signals_received(); ++bi) {
        const ex_behaviour_t *b = &st->model.behaviours[bi];
        st->behaviour = bi;
        st->episode = bi;
    again:
        if (mt_signals_received())
            break;
        int r = reset_sim(st, (int64_t)st->opt.seed);
        if (r != W_OK)
            return mt_signals_received() ? MT_EXIT_OK : MT_EXIT_PEER_LOST;
        memset(&st->outcome, 0, sizeof st->outcome);
        st->batches_this_run = 0;
        st->collect_run_id = st->world.run_id;
        st->collecting = 1;
        st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_RUNNING;
        int64_t steps0 = st->steps;
        while (!mt_signals_received() && st->batches_this_run < st->opt.batches) {
            int s = run_step(st, b, st->opt.batches);
            if (s == STEP_STOP)
                break;
            if (s == STEP_SIM_LOST || s == STEP_RESTART) {
                st->collecting = 0;
                if (++interruptions > st->opt.max_interruptions) {
                    report(st, "simulator interrupted %d times: giving up", interruptions);
                    return MT_EXIT_PEER_LOST;
                }
                printf("# %s: simulator %s during the run; restarting this behaviour\n", b->name,
                       s == STEP_SIM_LOST ? "lost" : "restarted");
                fflush(stdout);
                int rc = recover(st, s);
                if (rc != 0)
                    return rc;
                goto again;
            }
        }
        st->collecting = 0;
        if (mt_signals_received())
            break;
        finish_demo(st);
        const ex_outcome_t *o = &st->outcome;
        memtirl_sort_outcome_t so;
        memset(&so, 0, sizeof so);
        so.utime = mt_wall_us();
        so.seq = st->outcome_seq++;
        so.model_id = st->model.model_id;
        so.behaviour = bi;
        so.behaviour_name = (char *)b->name;
        so.batches = o->batches;
        so.tp = o->tp;
        so.fp = o->fp;
        so.fn = o->fn;
        so.tn = o->tn;
        so.precision = ex_outcome_precision(o);
        so.recall = ex_outcome_recall(o);
        so.onions_seen = o->onions_seen;
        so.failed_actions = o->failed_actions;
        so.pick_place_cycles = o->pick_place_cycles;
        memtirl_sort_outcome_t_publish_signed(st->auth, st->lcm, "SORT_OUTCOME", &so);
        printf("%-24s %3d %3d %3d %3d", b->name, o->tp, o->fp, o->fn, o->tn);
        print_double(so.precision);
        print_double(so.recall);
        printf(" %6d %6d %6d %6" PRId64 "\n", o->onions_seen, o->failed_actions,
               o->pick_place_cycles, st->steps - steps0);
        fflush(stdout);
    }
    if (interruptions)
        printf("# simulator interruptions: %d\n", interruptions);
    st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_DONE;
    publish_status(st);
    return MT_EXIT_OK;
}

/* ----------------------------------------------------------------- options */

static void usage(FILE *f)
{
    fprintf(f,
"Usage: memtirl-executor [options]\n"
"Runs policy tables of the onion-sorting MDP on memtirl-sim's arm.\n"
"\n"
"Modes:\n"
"  expert    run the behaviours of the model (the experts' optimal policies from\n"
"            memtirl-solve --model-out), switching behaviour at random per episode;\n"
"            publish each episode on DEMONSTRATION and its behaviour on\n"
"            DEMONSTRATION_LABEL\n"
"  evaluate  run each behaviour of the model on freshly reset, seeded simulator\n"
"            batches and publish SORT_OUTCOME per behaviour; print the table\n"
"\n"
"Options:\n"
"  --lcm-url URL          LCM provider (default: $LCM_DEFAULT_URL or LCM's default);\n"
"                         keep ttl=0\n"
"  --mode expert|evaluate default expert\n"
"  --model FILE           policy tables: LCM-encoded learned_model_t bytes (as written\n"
"                         by memtirl-solve --model-out). Without it the first valid\n"
"                         LEARNED_MODEL message is used\n"
"  --experts FILE         expert behaviours file (config/experts.ini format); labels\n"
"                         then carry each behaviour's index in this file, matched by\n"
"                         name. Default: the model's own behaviour order\n"
"  --episodes N           expert: demonstrations to publish, 0..10^8 (default 10; 0 =\n"
"                         until SIGINT/SIGTERM)\n"
"  --steps N              expert: steps per demonstration (default 50, at most 1000)\n"
"  --min-steps N          expert: shortest segment published when the world breaks an\n"
"                         episode early (default 4); shorter ones are dropped\n"
"  --batches N            evaluate: simulator batches per behaviour, 1..100000 (default 3)\n"
"  --follow [N]           evaluate: after each table wait for a newer LEARNED_MODEL\n"
"                         (a learner in incremental mode publishes one per update)\n"
"                         and evaluate it too, the newest heard, until N models are\n"
"                         done (1..10^6; default: until SIGINT/SIGTERM); not with --model\n"
"  --seed N               seed of targets, behaviour switching and the simulator reset,\n"
"                         0..2^63-1 (default 1)\n"
"  --no-reset             expert: run in the simulator's current run instead of\n"
"                         resetting it with --seed first\n"
"  --sim-speed X          send SET_SPEED X, [0, 1000], after each reset (default: leave it)\n"
"  Timeouts below are seconds in [0.01, 1000000]. Against a simulator in lockstep\n"
"  (memtirl-sim --lockstep) the executor grants the simulated time it waits for,\n"
"  so the wall-clock ones only detect a lost simulator and never change a run.\n"
"  --result-timeout S     wall seconds to wait for an ARM_RESULT (default 60; in lockstep,\n"
"                         wall seconds in which the action's simulated time does not move)\n"
"  --world-timeout S      wall seconds to wait for a WORLD_STATE after a result or\n"
"                         for the arm to become idle (default 10)\n"
"  --sim-timeout S        wall seconds without WORLD_STATE before the simulator is\n"
"                         considered lost (default 3)\n"
"  --startup-timeout S    wall seconds to wait for the simulator at start (default 30)\n"
"  --recover-timeout S    wall seconds to wait for a lost simulator (default 60)\n"
"  --model-timeout S      wall seconds to wait for a LEARNED_MODEL (default 60)\n"
"  --idle-timeout S       seconds to wait for an onion to claim (default 120): simulated\n"
"                         seconds against a simulator in lockstep, else wall seconds\n"
"  --max-interruptions N  simulator losses or restarts tolerated, 0..1000000 (default 5)\n"
"  --max-failures N       consecutive failed actions before the segment ends and the\n"
"                         executor waits for the next batch, 1..1000000 (default 10)\n"
"  --demo-id-base N       first demo_id, 0..2^63-1 (default: wall-clock microseconds\n"
"                         at start)\n"
"  --verbose              log every demonstration, batch, failed command and error\n"
"                         (errors are otherwise printed at most once a second)\n"
MEMTIRL_BUS_OPTIONS_HELP
"  --help                 this text\n"
"\n"
"Channels:\n"
"  subscribes WORLD_STATE, ARM_RESULT, BATCH_RESULT, LEARNED_MODEL (without --model)\n"
"  publishes  ARM_COMMAND, SIM_CONTROL (reset, speed; step grants in lockstep),\n"
"             DEMONSTRATION,\n"
"             DEMONSTRATION_LABEL, SORT_OUTCOME, EXECUTOR_STATUS (1 Hz)\n"
"\n"
"Exit codes:\n"
"  0   finished, or stopped by SIGINT/SIGTERM\n"
"  64  bad command line (unknown option, malformed or out-of-range value;\n"
"      also a ttl above 0 without --multi-host)\n"
"  65  the --model file is not a valid learned_model_t\n"
"  66  the --model or --experts file cannot be read\n"
"  69  LCM could not be created, its UDP port bound, or a channel subscribed\n"
"  75  no valid LEARNED_MODEL within --model-timeout, or no WORLD_STATE within\n"
"      --startup-timeout\n"
"  78  the --experts file is invalid or lacks a behaviour of the model; no bus\n"
"      key given, or the key file was refused (docs/security.md)\n"
"  79  the simulator was lost beyond --recover-timeout, did not answer a reset, or\n"
"      was interrupted more than --max-interruptions times\n"
MT_EXIT_SEE_README "\n");
}

/* Timeouts are bounded so that seconds * 1e6 fits the int64 deadlines. */
#define MAX_TIMEOUT_S 1e6

static int parse_options(int argc, char **argv, options_t *o)
{
    enum { O_MODEL = 256, O_EXPERTS, O_EPISODES, O_STEPS, O_MIN_STEPS, O_BATCHES, O_SEED,
           O_NO_RESET, O_SIM_SPEED, O_RESULT_TO, O_WORLD_TO, O_SIM_TO, O_STARTUP_TO,
           O_RECOVER_TO, O_MODEL_TO, O_IDLE_TO, O_MAX_INT, O_MAX_FAIL, O_DEMO_BASE, O_LCM, O_MODE,
           O_KEY, O_NOAUTH, O_MULTI, O_FOLLOW };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {"verbose", no_argument, NULL, 'v'},
        {"lcm-url", required_argument, NULL, O_LCM},
        {"mode", required_argument, NULL, O_MODE},
        {"model", required_argument, NULL, O_MODEL},
        {"experts", required_argument, NULL, O_EXPERTS},
        {"episodes", required_argument, NULL, O_EPISODES},
        {"steps", required_argument, NULL, O_STEPS},
        {"min-steps", required_argument, NULL, O_MIN_STEPS},
        {"batches", required_argument, NULL, O_BATCHES},
        {"seed", required_argument, NULL, O_SEED},
        {"no-reset", no_argument, NULL, O_NO_RESET},
        {"sim-speed", required_argument, NULL, O_SIM_SPEED},
        {"result-timeout", required_argument, NULL, O_RESULT_TO},
        {"world-timeout", required_argument, NULL, O_WORLD_TO},
        {"sim-timeout", required_argument, NULL, O_SIM_TO},
        {"startup-timeout", required_argument, NULL, O_STARTUP_TO},
        {"recover-timeout", required_argument, NULL, O_RECOVER_TO},
        {"model-timeout", required_argument, NULL, O_MODEL_TO},
        {"idle-timeout", required_argument, NULL, O_IDLE_TO},
        {"max-interruptions", required_argument, NULL, O_MAX_INT},
        {"max-failures", required_argument, NULL, O_MAX_FAIL},
        {"demo-id-base", required_argument, NULL, O_DEMO_BASE},
        {"key-file", required_argument, NULL, O_KEY},
        {"no-auth", no_argument, NULL, O_NOAUTH},
        {"multi-host", no_argument, NULL, O_MULTI},
        {"follow", optional_argument, NULL, O_FOLLOW},
        {NULL, 0, NULL, 0}};
    int c, bad = 0, li = -1;
    while ((c = getopt_long(argc, argv, "hv", longopts, &li)) != -1) {
        const char *a = optarg;
        char n[40]; /* the option as written, for the error message */
        snprintf(n, sizeof n, "--%s", li >= 0 ? longopts[li].name : "?");
        li = -1;
        switch (c) {
        case 'h': usage(stdout); exit(MT_EXIT_OK);
        case 'v': o->verbose = 1; break;
        case O_LCM: o->lcm_url = a; break;
        case O_MODE:
            if (!strcmp(a, "expert"))
                o->mode = MEMTIRL_EXECUTOR_STATUS_T_MODE_EXPERT;
            else if (!strcmp(a, "evaluate"))
                o->mode = MEMTIRL_EXECUTOR_STATUS_T_MODE_EVALUATE;
            else
                bad = fprintf(stderr, "memtirl-executor: --mode is expert or evaluate\n");
            break;
        case O_MODEL: o->model_file = a; break;
        case O_KEY: o->key_file = a; break;
        case O_NOAUTH: o->no_auth = 1; break;
        case O_MULTI: o->multi_host = 1; break;
        case O_FOLLOW:
            o->follow_models = 0;
            if (a)
                bad |= mt_opt_int(PROG, n, a, 1, 1000000, &o->follow_models);
            break;
        case O_EXPERTS: o->experts_file = a; break;
        case O_EPISODES: bad |= mt_opt_int(PROG, n, a, 0, 100000000, &o->episodes); break;
        case O_STEPS: bad |= mt_opt_int(PROG, n, a, 1, EX_MAX_STEPS, &o->steps); break;
        case O_MIN_STEPS: bad |= mt_opt_int(PROG, n, a, 1, EX_MAX_STEPS, &o->min_steps); break;
        case O_BATCHES: bad |= mt_opt_int(PROG, n, a, 1, 100000, &o->batches); break;
        /* SIM_CONTROL carries the seed as int64 and the simulator refuses negative ones. */
        case O_SEED: bad |= mt_opt_uint64(PROG, n, a, 0, INT64_MAX, &o->seed); break;
        case O_NO_RESET: o->reset_expert = 0; break;
        case O_SIM_SPEED: bad |= mt_opt_double(PROG, n, a, 0.0, 1000.0, 0, &o->sim_speed); break;
        case O_RESULT_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->result_timeout); break;
        case O_WORLD_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->world_timeout); break;
        case O_SIM_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->sim_timeout); break;
        case O_STARTUP_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->startup_timeout); break;
        case O_RECOVER_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->recover_timeout); break;
        case O_MODEL_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->model_timeout); break;
        case O_IDLE_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->idle_timeout); break;
        case O_MAX_INT: bad |= mt_opt_int(PROG, n, a, 0, 1000000, &o->max_interruptions); break;
        case O_MAX_FAIL: bad |= mt_opt_int(PROG, n, a, 1, 1000000, &o->max_failures); break;
        case O_DEMO_BASE: bad |= mt_opt_int64(PROG, n, a, 0, INT64_MAX, &o->demo_id_base); break;
        default: usage(stderr); return -1;
        }
        if (bad)
            return -1; /* the message is printed */
    }
    if (optind < argc) {
        fprintf(stderr, "memtirl-executor: unexpected argument '%s'\n", argv[optind]);
        return -1;
    }
    if (o->min_steps > o->steps)
        o->min_steps = o->steps;
    if (o->follow_models >= 0 && (o->mode != MEMTIRL_EXECUTOR_STATUS_T_MODE_EVALUATE || o->model_file)) {
        fprintf(stderr, "memtirl-executor: --follow needs --mode evaluate and no --model\n");
        return -1;
    }
    return 0;
}

/* Labels carry the index of each behaviour in the experts file. Returns 0
 * or an exit code. */
static int match_experts(executor_t *st)
{
    for (int b = 0; b < st->model.num_behaviours; ++b)
        st->behaviour_index[b] = b;
    if (!st->opt.experts_file)
        return 0;
    if (mt_input_readable(PROG, "--experts", st->opt.experts_file) != MT_EXIT_OK)
        return MT_EXIT_NOINPUT;
    om_behaviour_set_t set;
    char err[256];
    if (om_behaviours_load(st->opt.experts_file, &set, err, sizeof err) != 0) {
        fprintf(stderr, "memtirl-executor: %s\n", err);
        return MT_EXIT_CONFIG;
    }
    for (int b = 0; b < st->model.num_behaviours; ++b) {
        int found = -1;
        for (int k = 0; k < set.count; ++k)
            if (!strcmp(set.items[k].name, st->model.behaviours[b].name))
                found = k;
        if (found < 0) {
            fprintf(stderr, "memtirl-executor: model behaviour '%s' is not in %s\n",
                    st->model.behaviours[b].name, st->opt.experts_file);
            return MT_EXIT_CONFIG;
        }
        st->behaviour_index[b] = found;
    }
    return 0;
}

static int cond_next_model(executor_t *st, const void *arg)
{
    (void)arg;
    return st->follow.have_next;
}

/* evaluate --follow: one table per model, the next being the newest model
 * heard meanwhile (memtirl/follow.h). */
static int run_evaluate_follow(executor_t *st)
{
    ex_follow_init(&st->follow, st->model.model_id);
    for (int done = 1;; ++done) {
        int rc = run_evaluate(st);
        if (rc != MT_EXIT_OK || mt_signals_received() ||
            (st->opt.follow_models > 0 && done >= st->opt.follow_models))
            return rc;
        st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_WAITING;
        publish_status(st);
        /* Idle between tables: a simulator restart meanwhile is not ours to
         * handle (the next table resets it anyway). */
        int w = W_TIMEOUT;
        while (!st->follow.have_next && w != W_STOP) {
            st->restart_pending = 0;
            w = pump_until(st, cond_next_model, NULL, MAX_TIMEOUT_S);
        }
        if (!ex_follow_take(&st->follow, &st->model))
            return MT_EXIT_OK; /* a signal */
        if ((rc = match_experts(st)) != MT_EXIT_OK)
            return rc;
    }
}

static int cond_have_model(executor_t *st, const void *arg)
{
    (void)arg;
    return st->have_model;
}

int main(int argc, char **argv)
{
    static executor_t st; /* the one state struct; static for its size */
    memset(&st, 0, sizeof st);
    options_t *o = &st.opt;
    o->mode = MEMTIRL_EXECUTOR_STATUS_T_MODE_EXPERT;
    o->episodes = 10;
    o->steps = 50;
    o->min_steps = 4;
    o->batches = 3;
    o->seed = 1;
    o->reset_expert = 1;
    o->sim_speed = -1;
    o->result_timeout = 60;
    o->world_timeout = 10;
    o->sim_timeout = 3;
    o->startup_timeout = 30;
    o->recover_timeout = 60;
    o->model_timeout = 60;
    o->idle_timeout = 120;
    o->max_interruptions = 5;
    o->max_failures = 10;
    o->demo_id_base = -1;
    o->follow_models = -1;
    if (parse_options(argc, argv, o) != 0)
        return MT_EXIT_USAGE;
    mt_log_init(&st.log, PROG, 1.0);
    st.log.verbose = o->verbose;

    st.start_us = mt_monotonic_us();
    st.behaviour = -1;
    ex_focus_set(&st.focus, -1, 0);
    st.pending_id = -1;
    st.next_command_id = mt_wall_us(); /* distinct from any earlier executor's ids */
    st.next_demo_id = o->demo_id_base >= 0 ? o->demo_id_base : mt_wall_us();
    st.sender_id = st.next_demo_id; /* one sender per run, for the learner's per-sender share */
    om_rng_seed(&st.rng_target, o->seed);
    om_rng_seed(&st.rng_behaviour, o->seed ^ 0x9e3779b97f4a7c15ULL);
    om_rng_seed(&st.rng_policy, o->seed ^ 0xd1b54a32d192ed03ULL);

    if (o->model_file) {
        char err[400];
        if (mt_input_readable(PROG, "--model", o->model_file) != MT_EXIT_OK)
            return MT_EXIT_NOINPUT;
        if (ex_model_load_file(o->model_file, &st.model, err, sizeof err) != 0) {
            fprintf(stderr, "memtirl-executor: invalid model: %s\n", err);
            return MT_EXIT_DATAERR;
        }
        st.have_model = 1;
    }

    if (mt_signals_install() != 0) {
        fprintf(stderr, "memtirl-executor: cannot install signal handlers: %s\n", strerror(errno));
        return MT_EXIT_OSERR;
    }

    char berr[512];
    if (memtirl_bus_url_check(o->lcm_url, o->multi_host, berr, sizeof berr) != 0) {
        fprintf(stderr, "memtirl-executor: %s\n", berr);
        return MT_EXIT_USAGE;
    }
    st.auth = memtirl_bus_auth_from_options(o->key_file, o->no_auth, berr, sizeof berr);
    if (!st.auth) {
        fprintf(stderr, "memtirl-executor: %s\n", berr);
        return MT_EXIT_CONFIG;
    }
    memtirl_bus_auth_set_name(st.auth, "memtirl-executor");
    if (o->no_auth)
        fprintf(stderr, "memtirl-executor: --no-auth: any process on the bus may feed it models and worlds\n");
    st.lcm = lcm_create(o->lcm_url);
    if (!st.lcm) {
        memtirl_bus_auth_destroy(st.auth);
        fprintf(stderr, "memtirl-executor: cannot create LCM (%s)\n",
                o->lcm_url ? o->lcm_url : "default URL");
        return MT_EXIT_UNAVAILABLE;
    }
    /* udpm binds its receive socket lazily; a port held by another program's
     * socket shows here (and as failed subscriptions below). */
    if (lcm_get_fileno(st.lcm) < 0) {
        fprintf(stderr, "memtirl-executor: cannot receive on %s: LCM could not bind its UDP port\n",
                o->lcm_url ? o->lcm_url : "the default URL");
        lcm_destroy(st.lcm);
        memtirl_bus_auth_destroy(st.auth);
        return MT_EXIT_UNAVAILABLE;
    }
    lcm_subscription_t *subs[4];
    int nsubs = 0;
    subs[nsubs++] = memtirl_bus_subscribe(st.auth, st.lcm, "WORLD_STATE", on_world, &st);
    subs[nsubs++] = memtirl_bus_subscribe(st.auth, st.lcm, "ARM_RESULT", on_arm_result, &st);
    subs[nsubs++] = memtirl_bus_subscribe(st.auth, st.lcm, "BATCH_RESULT", on_batch, &st);
    if (!o->model_file)
        subs[nsubs++] = memtirl_bus_subscribe(st.auth, st.lcm, "LEARNED_MODEL", on_model, &st);
    for (int i = 0; i < nsubs; ++i) {
        if (!subs[i]) {
            fprintf(stderr, "memtirl-executor: LCM subscription failed\n");
            lcm_destroy(st.lcm);
            memtirl_bus_auth_destroy(st.auth);
            return MT_EXIT_UNAVAILABLE;
        }
        /* Only the newest world matters; bursts of older ones are dropped. */
        lcm_subscription_set_queue_capacity(subs[i], 64);
    }
    if (!o->multi_host && memtirl_bus_local_only(o->lcm_url, &st.local, berr, sizeof berr) != 0) {
        fprintf(stderr, "memtirl-executor: %s\n", berr);
        lcm_destroy(st.lcm);
        memtirl_bus_auth_destroy(st.auth);
        return MT_EXIT_UNAVAILABLE;
    }

    int rc = MT_EXIT_OK;
    st.state = MEMTIRL_EXECUTOR_STATUS_T_STATE_WAITING;
    publish_status(&st);
    if (!st.have_model) {
        int w = pump_until(&st, cond_have_model, NULL, o->model_timeout);
        if (w != W_OK) {
            if (!mt_signals_received()) {
                fprintf(stderr, "memtirl-executor: no valid LEARNED_MODEL within %.0f s\n",
                        o->model_timeout);
                rc = MT_EXIT_TEMPFAIL;
            }
            goto out;
        }
    }
    if ((rc = match_experts(&st)) != MT_EXIT_OK)
        goto out;
    int w = pump_until(&st, cond_have_world, NULL, o->startup_timeout);
    st.restart_pending = 0;
    if (w != W_OK) {
        if (!mt_signals_received()) {
            fprintf(stderr, "memtirl-executor: no WORLD_STATE within %.0f s\n", o->startup_timeout);
            rc = MT_EXIT_TEMPFAIL;
        }
        goto out;
    }
    rc = o->mode == MEMTIRL_EXECUTOR_STATUS_T_MODE_EXPERT ? run_expert(&st)
         : o->follow_models >= 0                          ? run_evaluate_follow(&st)
                                                          : run_evaluate(&st);

out:
    if (rc != MT_EXIT_OK)
        st.state = MEMTIRL_EXECUTOR_STATUS_T_STATE_ERROR;
    publish_status(&st);
    mt_log_flush(&st.log);
    for (int i = 0; i < nsubs; ++i)
        lcm_unsubscribe(st.lcm, subs[i]);
    lcm_destroy(st.lcm);
    memtirl_bus_auth_destroy(st.auth);
    fprintf(stderr,
            "memtirl-executor: steps %" PRId64 ", commands %" PRId64 ", demonstrations %" PRId64
            ", result timeouts %" PRId64 ", failed %" PRId64 ", unmodelled %" PRId64
            ", resyncs %" PRId64 ", focus handovers %" PRId64 ", simulator restarts %" PRId64
            ", inadmissible %" PRId64 ", rejected %" PRId64 "\n",
            st.steps, st.commands_sent, st.demonstrations_published, st.results_timed_out,
            st.results_failed, st.unmodelled, st.resyncs, st.focus_handovers, st.sim_restarts,
            st.inadmissible_actions, st.messages_rejected);
    return rc;
}
