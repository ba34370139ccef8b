/*
 * The simulator's clock: when simulated time may advance, and by how much.
 *
 * Two modes (docs/simulator.md, "Timing and determinism"):
 *  - lockstep: the world advances only while a macro-action runs (up to the
 *    step on which it ends) or while a SIM_CONTROL STEP grant is open (up to
 *    its simulated time, or a batch end or start, whichever comes first); in
 *    between the clock holds until the controller acts. How fast the
 *    controller answers, or how loaded the machine is, changes nothing in
 *    the world: the same seeds give the same run anywhere.
 *  - real time: simulated time follows the wall clock times --speed, or at
 *    speed 0 runs as fast as possible with the idle clock of --idle-realtime.
 *
 * The clock only decides; main.c owns the world, LCM and the publishing,
 * and hands each step's events to the callback.
 */
#ifndef MEMTIRL_SIM_CLOCK_H
#define MEMTIRL_SIM_CLOCK_H

#include <stdint.h>

#include "memtirl/sim/sim.h"

typedef struct sim_clock {
    int lockstep;
    double speed;         /* real time: 1 = real time, 0 = as fast as possible */
    double idle_realtime; /* real time at speed 0: wall seconds of idle real time after an event */
    double anchor_wall, anchor_sim;
    double settle_until;     /* wall time until which an idle arm's clock runs at real time */
    double effective_speed;  /* the speed the last turn ran at (-1: none yet) */
    int64_t grant_until_us;  /* lockstep: the open STEP grant's end (simulated us); none if <= now */
    int64_t steps_granted;   /* grants that extended the clock */
    int held;                /* lockstep: the last turn ended with the clock holding */
    double dt;               /* the physics step, s */
} sim_clock_t;

/* Called with the SIM_EV_* bits of every step taken. */
typedef void (*sim_clock_events_fn)(void *user, int events);

void sim_clock_init(sim_clock_t *c, int lockstep, double speed, double idle_realtime, double dt);

/** Restarts the wall/sim anchors (after a reset, a resume, a speed change). */
void sim_clock_reanchor(sim_clock_t *c, const sim_t *sim);

/** Something a controller reacts to happened (real time at speed 0 only). */
void sim_clock_settle(sim_clock_t *c);

/** A reset: a new run starts at simulated time 0 with no grant open. */
void sim_clock_reset(sim_clock_t *c, const sim_t *sim);

/** A STEP grant up to @p until_us of simulated time. Returns 1 if it extends
 *  the clock, 0 if it is stale or repeated (which is harmless). */
int sim_clock_grant(sim_clock_t *c, const sim_t *sim, int64_t until_us);

/**
 * Advances the world as far as the clock allows in this loop turn (at most
 * about 5 ms of wall time when running as fast as possible) and returns the
 * poll timeout in milliseconds until the next turn is due (0: at once).
 */
int sim_clock_advance(sim_clock_t *c, sim_t *sim, int paused, sim_clock_events_fn on_events, void *user,
                      void (*on_slip)(void *user, double speed));

/** Simulated time in the microseconds of world_state_t.sim_utime. */
int64_t sim_clock_now_us(const sim_t *sim);

#endif
