/* memtirl-executor: runs policy tables of the onion-sorting MDP on the
 * simulated arm.
 *
 * One thread. Everything is a sequence of bounded waits (bus_loop.c): the
 * control loop sends one ARM_COMMAND, then waits with a condition and a
 * deadline while the handlers (handlers.c) only validate and copy into the
 * one state struct (daemon.h). Nothing waits without a deadline.
 *
 * Against a simulator in lockstep (WORLD_STATE.lockstep) the world holds
 * while the arm is idle: every wait that needs simulated time to pass without
 * a command (for the next batch, for a newer world) first grants it with a
 * SIM_CONTROL STEP, so what happens depends on the world alone, never on how
 * fast this process runs. Its wall-clock timeouts then only detect a lost
 * simulator.
 *
 * Expert mode (mode_collect.c) publishes one DEMONSTRATION (and its
 * DEMONSTRATION_LABEL) per episode; evaluate mode (mode_evaluate.c) resets
 * the simulator with a seed for each behaviour, runs it for a number of
 * batches and publishes SORT_OUTCOME. One step of either is step.c. See
 * --help and docs/executor.md.
 *
 * This file: setup (model file, signals, bus), the run, teardown. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "daemon.h"

#define MAX_SUBS 4

typedef struct bus_subs {
    lcm_subscription_t *subs[MAX_SUBS];
    int n;
} bus_subs_t;

static void init_state(executor_t *st)
{
    const options_t *o = &st->opt;
    mt_log_init(&st->log, PROG, 1.0);
    st->log.verbose = o->verbose;
    st->start_us = mt_monotonic_us();
    st->behaviour = -1;
    ex_focus_set(&st->focus, -1, 0);
    st->pending_id = -1;
    st->next_command_id = mt_wall_us(); /* distinct from any earlier executor's ids */
    st->next_demo_id = o->demo_id_base >= 0 ? o->demo_id_base : mt_wall_us();
    st->sender_id = st->next_demo_id; /* one sender per run, for the learner's per-sender share */
    om_rng_seed(&st->rng_target, o->seed);
    om_rng_seed(&st->rng_behaviour, o->seed ^ 0x9e3779b97f4a7c15ULL);
    om_rng_seed(&st->rng_policy, o->seed ^ 0xd1b54a32d192ed03ULL);
}

/* --model: returns MT_EXIT_OK or an exit code (message printed). */
static int load_model_file(executor_t *st)
{
    char err[400];
    if (mt_input_readable(PROG, "--model", st->opt.model_file) != MT_EXIT_OK)
        return MT_EXIT_NOINPUT;
    if (ex_model_load_file(st->opt.model_file, &st->model, err, sizeof err) != 0) {
        fprintf(stderr, "memtirl-executor: invalid model: %s\n", err);
        return MT_EXIT_DATAERR;
    }
    st->have_model = 1;
    return MT_EXIT_OK;
}

/* On a failed setup: LCM frees the subscriptions made so far with itself. */
static void destroy_bus(executor_t *st)
{
    lcm_destroy(st->lcm);
    st->lcm = NULL;
    memtirl_bus_auth_destroy(st->auth);
    st->auth = NULL;
}

static int subscribe_all(executor_t *st, bus_subs_t *b)
{
    b->subs[b->n++] = memtirl_bus_subscribe(st->auth, st->lcm, "WORLD_STATE", exd_on_world, st);
    b->subs[b->n++] = memtirl_bus_subscribe(st->auth, st->lcm, "ARM_RESULT", exd_on_arm_result, st);
    b->subs[b->n++] = memtirl_bus_subscribe(st->auth, st->lcm, "BATCH_RESULT", exd_on_batch, st);
    if (!st->opt.model_file)
        b->subs[b->n++] = memtirl_bus_subscribe(st->auth, st->lcm, "LEARNED_MODEL", exd_on_model, st);
    for (int i = 0; i < b->n; ++i) {
        if (!b->subs[i]) {
            fprintf(stderr, "memtirl-executor: LCM subscription failed\n");
            return -1;
        }
        /* Only the newest world matters; bursts of older ones are dropped. */
        lcm_subscription_set_queue_capacity(b->subs[i], 64);
    }
    return 0;
}

/* The bus key, LCM and the subscriptions. Returns MT_EXIT_OK, or an exit
 * code with everything opened closed again and the message printed. */
static int open_bus(executor_t *st, bus_subs_t *b)
{
    const options_t *o = &st->opt;
    char berr[512];
    if (memtirl_bus_url_check(o->lcm_url, o->multi_host, berr, sizeof berr) != 0) {
        fprintf(stderr, "memtirl-executor: %s\n", berr);
        return MT_EXIT_USAGE;
    }
    st->auth = memtirl_bus_auth_from_options(o->key_file, o->no_auth, berr, sizeof berr);
    if (!st->auth) {
        fprintf(stderr, "memtirl-executor: %s\n", berr);
        return MT_EXIT_CONFIG;
    }
    memtirl_bus_auth_set_name(st->auth, "memtirl-executor");
    if (o->no_auth)
        fprintf(stderr, "memtirl-executor: --no-auth: any process on the bus may feed it models and worlds\n");
    st->lcm = lcm_create(o->lcm_url);
    if (!st->lcm) {
        memtirl_bus_auth_destroy(st->auth);
        fprintf(stderr, "memtirl-executor: cannot create LCM (%s)\n",
                o->lcm_url ? o->lcm_url : "default URL");
        return MT_EXIT_UNAVAILABLE;
    }
    /* udpm binds its receive socket lazily; a port held by another program's
     * socket shows here (and as failed subscriptions below). */
    if (lcm_get_fileno(st->lcm) < 0) {
        fprintf(stderr, "memtirl-executor: cannot receive on %s: LCM could not bind its UDP port\n",
                o->lcm_url ? o->lcm_url : "the default URL");
        destroy_bus(st);
        return MT_EXIT_UNAVAILABLE;
    }
    if (subscribe_all(st, b) != 0) {
        destroy_bus(st);
        return MT_EXIT_UNAVAILABLE;
    }
    if (!o->multi_host && memtirl_bus_local_only(o->lcm_url, &st->local, berr, sizeof berr) != 0) {
        fprintf(stderr, "memtirl-executor: %s\n", berr);
        destroy_bus(st);
        return MT_EXIT_UNAVAILABLE;
    }
    return MT_EXIT_OK;
}

static int cond_have_model(executor_t *st, const void *arg)
{
    (void)arg;
    return st->have_model;
}

/* Waits for a model (without --model) and the first world, then runs the
 * mode. Returns an exit code. */
static int run(executor_t *st)
{
    const options_t *o = &st->opt;
    st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_WAITING;
    exd_publish_status(st);
    if (!st->have_model) {
        int w = exd_pump_until(st, cond_have_model, NULL, o->model_timeout);
        if (w != W_OK) {
            if (mt_signals_received())
                return MT_EXIT_OK;
            fprintf(stderr, "memtirl-executor: no valid LEARNED_MODEL within %.0f s\n", o->model_timeout);
            return MT_EXIT_TEMPFAIL;
        }
    }
    int rc = exd_match_experts(st);
    if (rc != MT_EXIT_OK)
        return rc;
    int w = exd_pump_until(st, exd_cond_have_world, NULL, o->startup_timeout);
    st->restart_pending = 0;
    if (w != W_OK) {
        if (mt_signals_received())
            return MT_EXIT_OK;
        fprintf(stderr, "memtirl-executor: no WORLD_STATE within %.0f s\n", o->startup_timeout);
        return MT_EXIT_TEMPFAIL;
    }
    return o->mode == MEMTIRL_EXECUTOR_STATUS_T_MODE_EXPERT ? exd_run_expert(st)
           : o->follow_models >= 0                          ? exd_run_evaluate_follow(st)
                                                            : exd_run_evaluate(st);
}

static void print_summary(const executor_t *st)
{
    fprintf(stderr,
            "memtirl-executor: steps %" PRId64 ", commands %" PRId64 ", demonstrations %" PRId64
            ", result timeouts %" PRId64 ", failed %" PRId64 ", unmodelled %" PRId64
            ", resyncs %" PRId64 ", focus handovers %" PRId64 ", simulator restarts %" PRId64
            ", inadmissible %" PRId64 ", rejected %" PRId64 "\n",
            st->steps, st->commands_sent, st->demonstrations_published, st->results_timed_out,
            st->results_failed, st->unmodelled, st->resyncs, st->focus_handovers, st->sim_restarts,
            st->inadmissible_actions, st->messages_rejected);
}

int main(int argc, char **argv)
{
    static executor_t st; /* the one state struct; static for its size */
    memset(&st, 0, sizeof st);
    exd_options_default(&st.opt);
    if (exd_parse_options(argc, argv, &st.opt) != 0)
        return MT_EXIT_USAGE;
    init_state(&st);
    if (st.opt.model_file) {
        int rc = load_model_file(&st);
        if (rc != MT_EXIT_OK)
            return rc;
    }
    if (mt_signals_install() != 0) {
        fprintf(stderr, "memtirl-executor: cannot install signal handlers: %s\n", strerror(errno));
        return MT_EXIT_OSERR;
    }
    bus_subs_t subs = {.n = 0};
    int rc = open_bus(&st, &subs);
    if (rc != MT_EXIT_OK)
        return rc;

    rc = run(&st);

    if (rc != MT_EXIT_OK)
        st.state = MEMTIRL_EXECUTOR_STATUS_T_STATE_ERROR;
    exd_publish_status(&st);
    mt_log_flush(&st.log);
    for (int i = 0; i < subs.n; ++i)
        lcm_unsubscribe(st.lcm, subs.subs[i]);
    lcm_destroy(st.lcm);
    memtirl_bus_auth_destroy(st.auth);
    print_summary(&st);
    return rc;
}
