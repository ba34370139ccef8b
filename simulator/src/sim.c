/*
 * The workcell simulator's core: one physics step. Every step the feed may
 * add a batch; the arm is measured; contacts are generated in the dynamics
 * space; the active macro-action's Cartesian reference is advanced, turned
 * into joint references by analytic IK and tracked by the motors; gravity
 * feed-forward and suction add their forces; the world takes one
 * dWorldQuickStep; and every tenth step the onions' whereabouts and the
 * batches are checked. The other files of this folder hold the pieces
 * (docs/simulator.md, "Source layout").
 */
#include "sim_internal.h"

int sim_global_init(void) { return dInitODE2(0) ? 0 : -1; }
void sim_global_shutdown(void) { dCloseODE(); }

/* Advances the active plan by one step (joint references by IK) and sends
 * the motors their velocity commands. */
static void arm_control(sim_t *s)
{
    double qnext[NJ];
    memcpy(qnext, s->qref, sizeof qnext);
    if (s->busy)
        command_step(s, qnext);
    arm_drive(s, qnext);
}

int sim_step(sim_t *s)
{
    s->events = 0;
    if (!s->finished)
        conveyor_feed(s);
    arm_measure(s);
    world_collide(s);
    arm_control(s);
    arm_gravity_feed_forward(s);
    gripper_apply_suction(s);
    world_advance(s);
    conveyor_carry_sleepers(s);
    s->steps++;
    s->t = s->steps * s->cfg.step;
    if (s->steps % 10 == 0) {
        conveyor_check_onions(s);
        conveyor_resolve_batches(s);
    }
    if (s->t >= s->next_ws_pub - 1e-9) {
        s->events |= SIM_EV_WORLD_STATE;
        s->next_ws_pub += WORLD_STATE_PERIOD;
    }
    if (s->t >= s->next_map + s->cfg.octomap_period - 1e-9) {
        s->next_map = s->t;
        sim_update_octomap(s);
    }
    return s->events;
}
