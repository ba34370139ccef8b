/* memtirl-executor --mode expert: the behaviours of the model demonstrate,
 * switching at random per episode; each episode is published as one
 * DEMONSTRATION and its DEMONSTRATION_LABEL (record.c). */
#define _POSIX_C_SOURCE 200809L
#include "daemon.h"

int exd_run_expert(executor_t *st)
{
    if (st->opt.reset_expert && exd_reset_sim(st, (int64_t)st->opt.seed) != W_OK)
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
            int r = exd_run_step(st, b, 0);
            if (r == STEP_STOP)
                break;
            if (r == STEP_SIM_LOST || r == STEP_RESTART) {
                if (++interruptions > st->opt.max_interruptions) {
                    report(st, "simulator interrupted %d times: giving up", interruptions);
                    return MT_EXIT_PEER_LOST;
                }
                int rc = exd_recover(st, r);
                if (rc != 0)
                    return rc;
                continue;
            }
            if (r == STEP_IDLE) {
                if (++idle > 3 && st->demo_active && st->demo.n >= st->opt.min_steps)
                    exd_finish_demo(st); /* the world has nothing more to show this episode */
                continue;
            }
            idle = 0;
            if (st->demo_active && st->demo.n >= st->opt.steps)
                exd_finish_demo(st);
        }
    }
    exd_finish_demo(st);
    st->state = MEMTIRL_EXECUTOR_STATUS_T_STATE_DONE;
    exd_publish_status(st);
    return MT_EXIT_OK;
}

