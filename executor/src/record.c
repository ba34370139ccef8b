/* memtirl-executor: the recording side of a step: publishing a finished
 * segment as DEMONSTRATION and DEMONSTRATION_LABEL, ending a segment the
 * world broke, and choosing the onion in focus outside an action. */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <string.h>

#include "daemon.h"
#include "memtirl_demonstration_label_t.h"
#include "memtirl_demonstration_t.h"

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_demonstration_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_demonstration_label_t)

void exd_finish_demo(executor_t *st)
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
    exd_info(st, "demonstration %" PRId64 ": %d steps of %s", d.demo_id, d.num_actions, b->name);
}

/* Ends the current segment because the world left the MDP's story. */
void exd_resync(executor_t *st)
{
    st->resyncs++;
    exd_finish_demo(st);
}

/* Chooses a new onion in focus without acting (episode start, lost focus). */
int exd_refocus(executor_t *st)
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
int exd_hand_over_focus(executor_t *st, int s)
{
    om_state_t f;
    om_state_decode(s, &f);
    int32_t id = -1;
    if (f.prediction == OM_PRED_BLEMISHED && f.list == OM_LIST_NOT_EMPTY && st->world.held_onion < 0)
        id = ex_next_in_list(&st->world, -1);
    if (id >= 0) {
        ex_focus_set(&st->focus, id, 1);
        ex_focus_update(&st->focus, &st->world);
    } else if (exd_refocus(st) != 0) {
        return -1;
    }
    int s2;
    return ex_map_state(&st->world, &st->focus, &st->inspected, &s2) == EX_MAP_OK && s2 == s ? 0 : -1;
}
