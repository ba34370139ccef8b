/* memtirl-executor --mode evaluate: each behaviour of the model runs on a
 * freshly reset, seeded simulator for --batches batches; the batch results
 * (handlers.c) add up to one SORT_OUTCOME per behaviour and a printed table.
 * With --follow, one table per model, the next being the newest heard. */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "daemon.h"
#include "memtirl_sort_outcome_t.h"

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_sort_outcome_t)

static void print_double(double v)
{
    if (isnan(v))
        printf(" %7s", "-");
    else
        printf(" %7.1f", v);
}

/* SORT_OUTCOME of behaviour @p bi and its row of the table. */
static void publish_outcome(executor_t *st, int bi, int64_t steps)
{
    const ex_behaviour_t *b = &st->model.behaviours[bi];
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
           o->pick_place_cycles, steps);
    fflush(stdout);
}

int exd_run_evaluate(executor_t *st)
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
        int r = exd_reset_sim(st, (int64_t)st->opt.seed);
        if (r != W_OK)
            return mt_signals_received() ? MT_EXIT_OK : MT_EXIT_PEER_LOST;
        memset(&st->outcome, 0, sizeof st->outcome);
        st->batches_this_run = 0;
        st->collect_run_id = st->world.run_id;
        st->collecting = 1;
        st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_RUNNING;
        int64_t steps0 = st->steps;
        while (!mt_signals_received() && st->batches_this_run < st->opt.batches) {
            int s = exd_run_step(st, b, st->opt.batches);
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
                int rc = exd_recover(st, s);
                if (rc != 0)
                    return rc;
                goto again;
            }
        }
        st->collecting = 0;
        if (mt_signals_received())
            break;
        exd_finish_demo(st);
        publish_outcome(st, bi, st->steps - steps0);
    }
    if (interruptions)
        printf("# simulator interruptions: %d\n", interruptions);
    st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_DONE;
    exd_publish_status(st);
    return MT_EXIT_OK;
}

static int cond_next_model(executor_t *st, const void *arg)
{
    (void)arg;
    return st->follow.have_next;
}

/* evaluate --follow: one table per model, the next being the newest model
 * heard meanwhile (memtirl/follow.h). */
int exd_run_evaluate_follow(executor_t *st)
{
    ex_follow_init(&st->follow, st->model.model_id);
    for (int done = 1;; ++done) {
        int rc = exd_run_evaluate(st);
        if (rc != MT_EXIT_OK || mt_signals_received() ||
            (st->opt.follow_models > 0 && done >= st->opt.follow_models))
            return rc;
        st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_WAITING;
        exd_publish_status(st);
        /* Idle between tables: a simulator restart meanwhile is not ours to
         * handle (the next table resets it anyway). */
        int w = W_TIMEOUT;
        while (!st->follow.have_next && w != W_STOP) {
            st->restart_pending = 0;
            w = exd_pump_until(st, cond_next_model, NULL, MAX_TIMEOUT_S);
        }
        if (!ex_follow_take(&st->follow, &st->model))
            return MT_EXIT_OK; /* a signal */
        if ((rc = exd_match_experts(st)) != MT_EXIT_OK)
            return rc;
    }
}

