/* memtirl-executor's private header: the one state struct of the process and
 * the functions its source files share. Not installed, not part of the
 * memtirl_executor library (executor/include/memtirl/executor.h is).
 *
 * The files, by concern:
 *   options.c        the command line, its defaults and --help
 *   handlers.c       LCM receive handlers (validate and copy into the state),
 *                    EXECUTOR_STATUS
 *   bus_loop.c       pump_until() and its conditions, SIM_CONTROL (reset, speed,
 *                    lockstep grants), waits for a lost simulator
 *   step.c           one step: map -> choose -> target -> command -> observe ->
 *                    record
 *   record.c         focus changes outside a step, publishing demonstrations
 *   mode_collect.c   --mode expert: episodes of demonstrations
 *   mode_evaluate.c  --mode evaluate (and --follow): SORT_OUTCOME per behaviour
 *   main.c           setup of the bus, the run, teardown
 * The only include order is daemon.h -> library headers; no file includes
 * another's .c. */
#ifndef MEMTIRL_EXECUTOR_DAEMON_H
#define MEMTIRL_EXECUTOR_DAEMON_H

#include <stdint.h>
#include <stdio.h>

#include <lcm/lcm.h>

#include "memtirl/bus_lcm.h"
#include "memtirl/executor.h"
#include "memtirl/follow.h"
#include "memtirl/proc.h"
#include "memtirl_executor_status_t.h"

#define PROG "memtirl-executor"

/* Timeouts are bounded so that seconds * 1e6 fits the int64 deadlines. */
#define MAX_TIMEOUT_S 1e6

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

/* Prints to stderr only with --verbose. */
void exd_info(executor_t *st, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* options.c */
void exd_options_default(options_t *o);
void exd_usage(FILE *f);
/* Returns 0, or -1 with the message printed (exit MT_EXIT_USAGE). */
int exd_parse_options(int argc, char **argv, options_t *o);
/* Labels carry the index of each behaviour in the experts file. Returns 0
 * or an exit code. */
int exd_match_experts(executor_t *st);

/* handlers.c */
void exd_on_world(const lcm_recv_buf_t *rbuf, const char *channel, void *user);
void exd_on_arm_result(const lcm_recv_buf_t *rbuf, const char *channel, void *user);
void exd_on_batch(const lcm_recv_buf_t *rbuf, const char *channel, void *user);
void exd_on_model(const lcm_recv_buf_t *rbuf, const char *channel, void *user);
void exd_publish_status(executor_t *st);

/* bus_loop.c */
typedef int (*exd_cond_fn)(executor_t *st, const void *arg);
/* Handles LCM traffic until cond() holds or something ends the wait
 * (enum wait_result). */
int exd_pump_until(executor_t *st, exd_cond_fn cond, const void *arg, double timeout_s);
int exd_cond_have_world(executor_t *st, const void *arg);
/* arg: const int64_t *: a world received after that count with the arm idle */
int exd_cond_world_after(executor_t *st, const void *arg);
/* arg: const int64_t *: the world count when the pending command was sent */
int exd_cond_result_or_idle(executor_t *st, const void *arg);
int exd_wait_for_sim(executor_t *st, double timeout_s);
int exd_wait_granting(executor_t *st, exd_cond_fn done, const void *done_arg, double step_s, double budget_s);
/* Waits until a claim can find an onion (enum step_result; STEP_IDLE when
 * it can or the wait timed out). */
int exd_idle_for_onions(executor_t *st, int target_batches);
int exd_reset_sim(executor_t *st, int64_t seed);
int exd_step_from_wait(int w);
/* Recovers from a lost or restarted simulator. Returns 0 or an exit code. */
int exd_recover(executor_t *st, int why);

/* record.c */
void exd_finish_demo(executor_t *st);
/* Ends the current segment because the world left the MDP's story. */
void exd_resync(executor_t *st);
int exd_refocus(executor_t *st);
int exd_hand_over_focus(executor_t *st, int s);

/* step.c */
int exd_run_step(executor_t *st, const ex_behaviour_t *b, int target_batches);

/* mode_collect.c, mode_evaluate.c */
int exd_run_expert(executor_t *st);
int exd_run_evaluate(executor_t *st);
int exd_run_evaluate_follow(executor_t *st);

#endif
