/* memtirl-executor: the LCM loop and every wait. Everything is a bounded
 * wait: exd_pump_until() polls LCM's file descriptor with a timeout of at most
 * 100 ms, dispatches messages to the handlers (handlers.c), publishes
 * EXECUTOR_STATUS every second, and returns on its condition, its deadline, a
 * signal, a simulator restart or a silent simulator.
 *
 * Against a simulator in lockstep the world holds while the arm is idle: a
 * wait that needs simulated time to pass without a command first grants it
 * with a SIM_CONTROL STEP (exd_wait_granting), so what happens depends on the
 * world alone, never on how fast this process runs. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <string.h>

#include "daemon.h"
#include "memtirl_sim_control_t.h"

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_sim_control_t)


/* Handles LCM traffic until cond() holds or something ends the wait. */
int exd_pump_until(executor_t *st, exd_cond_fn cond, const void *arg, double timeout_s)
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
            exd_publish_status(st);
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

int exd_cond_have_world(executor_t *st, const void *arg)
{
    (void)arg;
    return st->have_world && !st->sim_silent;
}

int exd_cond_world_after(executor_t *st, const void *arg)
{
    const int64_t *count = arg;
    return st->world_count > *count && !st->world.arm_busy;
}

int exd_cond_result_or_idle(executor_t *st, const void *arg)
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
int exd_wait_for_sim(executor_t *st, double timeout_s)
{
    int8_t saved = st->state;
    st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_WAITING;
    int64_t deadline = mt_monotonic_us() + (int64_t)(timeout_s * 1e6);
    int r;
    do {
        /* the simulator coming back with a new run is what we wait for */
        st->restart_pending = 0;
        r = exd_pump_until(st, exd_cond_have_world, NULL, (deadline - mt_monotonic_us()) / 1e6);
    } while (r == W_RESTART);
    st->restart_pending = 0;
    st->state = saved;
    return r;
}

/* ---------------------------------------------------------------- commands */

/* One SIM_CONTROL; the fields a command does not use stay 0. */
static void send_control_full(executor_t *st, int8_t command, int64_t seed, double speed, int64_t until_us)
{
    memtirl_sim_control_t c;
    memset(&c, 0, sizeof c);
    c.utime = mt_wall_us();
    c.seq = st->control_seq++;
    c.command = command;
    c.seed = seed;
    c.speed = speed;
    c.until_sim_utime = until_us;
    memtirl_sim_control_t_publish_signed(st->auth, st->lcm, "SIM_CONTROL", &c);
}

static void send_control(executor_t *st, int8_t command, int64_t seed, double speed)
{
    send_control_full(st, command, seed, speed, 0);
}

static void send_step(executor_t *st, int64_t until_us)
{
    send_control_full(st, MEMTIRL_SIM_CONTROL_T_COMMAND_STEP, 0, 0.0, until_us);
}

/* Lockstep: lets the simulator's idle clock run @p seconds of simulated time
 * past the latest world (it stops earlier at a batch change). Returns the
 * simulated time granted up to, or -1 when the simulator runs in real time
 * and time passes by itself. */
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
int exd_wait_granting(executor_t *st, exd_cond_fn done, const void *done_arg, double step_s, double budget_s)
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
            w = exd_pump_until(st, cond_done_or_granted, &g, st->opt.world_timeout);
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
int exd_reset_sim(executor_t *st, int64_t seed)
{
    for (int attempt = 0; attempt < 3; ++attempt) {
        int64_t old = st->have_world ? st->world.run_id : INT64_MIN;
        st->expect_reset = 1;
        st->restart_pending = 0;
        send_control(st, MEMTIRL_SIM_CONTROL_T_COMMAND_RESET, seed, 0.0);
        int r = exd_pump_until(st, cond_run_changed, &old, 10.0);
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
        if (r == W_SIM_LOST && exd_wait_for_sim(st, st->opt.recover_timeout) != W_OK)
            return W_SIM_LOST;
    }
    st->expect_reset = 0;
    return W_TIMEOUT;
}

/* The step result for a wait interrupted by @p w. */
int exd_step_from_wait(int w)
{
    switch (w) {
    case W_STOP: return STEP_STOP;
    case W_SIM_LOST: return STEP_SIM_LOST;
    case W_RESTART: return STEP_RESTART;
    default: return STEP_OK;
    }
}

/* Waits until a claim can find an onion, i.e. for the belt to bring one into
 * the cell. Never records a step. */
int exd_idle_for_onions(executor_t *st, int target_batches)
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
        w = exd_wait_granting(st, cond_claim_possible, &a, step, st->opt.idle_timeout);
    } else {
        w = exd_pump_until(st, cond_claim_possible, &a, st->opt.idle_timeout);
    }
    if (w == W_TIMEOUT) {
        report(st, "no onion to claim for %.0f %s s", st->opt.idle_timeout,
               st->lockstep ? "simulated" : "wall");
        return STEP_IDLE;
    }
    return w == W_OK ? STEP_IDLE : exd_step_from_wait(w);
}

/* Recovers from a lost or restarted simulator. Returns 0 or an exit code. */
int exd_recover(executor_t *st, int why)
{
    if (st->demo_active)
        exd_resync(st);
    ex_focus_set(&st->focus, -1, 0);
    if (why == STEP_SIM_LOST) {
        if (exd_wait_for_sim(st, st->opt.recover_timeout) != W_OK)
            return mt_signals_received() ? MT_EXIT_OK : MT_EXIT_PEER_LOST;
    }
    st->restart_pending = 0;
    return 0;
}

