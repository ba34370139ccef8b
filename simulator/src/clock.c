/* The simulator's clock (see clock.h). */
#define _POSIX_C_SOURCE 200809L
#include "clock.h"

#include <math.h>

#include "memtirl/proc.h"

void sim_clock_init(sim_clock_t *c, int lockstep, double speed, double idle_realtime, double dt)
{
    c->dt = dt;
    c->lockstep = lockstep;
    c->speed = speed;
    c->idle_realtime = idle_realtime;
    c->anchor_wall = c->anchor_sim = 0;
    c->settle_until = 0;
    c->effective_speed = -1.0;
    c->grant_until_us = 0;
    c->steps_granted = 0;
    c->held = 0;
}

int64_t sim_clock_now_us(const sim_t *sim) { return (int64_t)llround(sim_time(sim) * 1e6); }

void sim_clock_reanchor(sim_clock_t *c, const sim_t *sim)
{
    c->anchor_wall = mt_monotonic_s();
    c->anchor_sim = sim_time(sim);
}

/* At speed 0 in real-time mode, simulated time would otherwise race on at
 * the real-time factor while the controller decides, so its few milliseconds
 * of latency would cost seconds of the batch window. For a short window the
 * idle clock therefore runs at real time, as it would on a workcell. Lockstep
 * does not need this: there the controller's latency costs no simulated time
 * at all. */
void sim_clock_settle(sim_clock_t *c) { c->settle_until = mt_monotonic_s() + c->idle_realtime; }

void sim_clock_reset(sim_clock_t *c, const sim_t *sim)
{
    c->grant_until_us = 0;
    sim_clock_reanchor(c, sim);
    sim_clock_settle(c);
}

int sim_clock_grant(sim_clock_t *c, const sim_t *sim, int64_t until_us)
{
    if (until_us <= sim_clock_now_us(sim) || until_us <= c->grant_until_us)
        return 0;
    c->grant_until_us = until_us;
    c->steps_granted++;
    return 1;
}

/* Lockstep: steps while a command runs or a grant is open, and stops on the
 * step that ends the command or reaches the grant, or on a batch change (the
 * controller must see the new batch before any more time passes). Bounded by
 * 5 ms of wall time so that LCM and the status are served; the next turn
 * continues from exactly the same simulated state, so where the turns split
 * changes nothing in the world. */
static int advance_lockstep(sim_clock_t *c, sim_t *sim, sim_clock_events_fn on_events, void *user)
{
    const double until = mt_monotonic_s() + 0.005;
    int k = 0;
    for (;;) {
        const int busy = sim_arm_busy(sim);
        const int granted = sim_clock_now_us(sim) < c->grant_until_us;
        if (!busy && !granted) {
            c->held = 1;
            return 100;
        }
        c->held = 0;
        const int ev = sim_step(sim);
        on_events(user, ev);
        if (ev & (SIM_EV_BATCH_END | SIM_EV_BATCH_START))
            c->grant_until_us = 0;
        if (++k % 16 == 0 && mt_monotonic_s() >= until)
            return 0;
    }
}

static int advance_realtime(sim_clock_t *c, sim_t *sim, sim_clock_events_fn on_events, void *user,
                            void (*on_slip)(void *user, double speed))
{
    const double now = mt_monotonic_s();
    double speed = c->speed;
    if (speed == 0.0 && !sim_arm_busy(sim) && now < c->settle_until)
        speed = 1.0;
    if (speed != c->effective_speed) {
        sim_clock_reanchor(c, sim);
        c->effective_speed = speed;
    }
    if (speed == 0.0 && sim_finished(sim) && !sim_arm_busy(sim)) {
        /* The last batch is over and the arm idle: nothing would happen, so
         * do not burn a core simulating it. */
        sim_clock_reanchor(c, sim);
        return 100;
    }
    if (speed == 0.0) {
        /* As fast as possible, but look at LCM every 5 ms. */
        const double until = now + 0.005;
        int k = 0;
        do {
            on_events(user, sim_step(sim));
        } while (++k % 16 || mt_monotonic_s() < until);
        return 0;
    }
    const double dt = c->dt;
    const double target = c->anchor_sim + speed * (now - c->anchor_wall);
    long due = (long)floor((target - sim_time(sim)) / dt);
    if (due > (long)(0.25 / dt)) {
        /* Too far behind (slow machine): drop the backlog rather than
         * spiral, and report it. */
        on_slip(user, speed);
        sim_clock_reanchor(c, sim);
        due = (long)(0.25 / dt);
    }
    for (long k = 0; k < due && !mt_signals_received(); ++k)
        on_events(user, sim_step(sim));
    const double next_due = c->anchor_wall + (sim_time(sim) + dt - c->anchor_sim) / speed;
    const double wait = next_due - mt_monotonic_s();
    int timeout_ms = wait <= 0 ? 0 : (int)ceil(wait * 1e3);
    return timeout_ms > 100 ? 100 : timeout_ms;
}

int sim_clock_advance(sim_clock_t *c, sim_t *sim, int paused, sim_clock_events_fn on_events, void *user,
                      void (*on_slip)(void *user, double speed))
{
    if (paused) {
        c->held = c->lockstep;
        return 100;
    }
    if (c->lockstep)
        return advance_lockstep(c, sim, on_events, user);
    return advance_realtime(c, sim, on_events, user, on_slip);
}
