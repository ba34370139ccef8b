/**
 * @file trajectory.h
 * @brief Seeded random numbers and trajectory sampling on the onion MDP.
 *
 * The generator is xoshiro256** seeded through splitmix64, so a seed gives the
 * same stream on every platform. Nothing here allocates: callers own buffers.
 */
#ifndef MEMTIRL_TRAJECTORY_H
#define MEMTIRL_TRAJECTORY_H

#include <stdint.h>
#include "memtirl/onion_mdp.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct om_rng {
    uint64_t s[4];
} om_rng_t;

void om_rng_seed(om_rng_t *rng, uint64_t seed);
uint64_t om_rng_next(om_rng_t *rng);
/** Uniform in [0, 1). */
double om_rng_uniform(om_rng_t *rng);
/** Uniform integer in [0, n), n > 0. */
uint32_t om_rng_below(om_rng_t *rng, uint32_t n);
/** Index drawn from weights w[0..n-1] (non-negative, not all zero); -1 if none. */
int om_rng_categorical(om_rng_t *rng, const double *w, int n);

/** Samples a next state of (s, a) from om_transition(); -1 if inadmissible. */
int om_sample_next_state(int s, int a, om_rng_t *rng);

/**
 * Samples @p steps steps from @p start_state under @p policy, a row-major
 * OM_NUM_STATES x OM_NUM_ACTIONS table of action probabilities (rows need not
 * be normalised; inadmissible actions must have weight 0). Writes
 * states[0..steps] and actions[0..steps-1]. Returns 0, or -1 if a visited
 * state has no admissible action with positive weight.
 */
int om_sample_trajectory(const double *policy, int start_state, int steps, om_rng_t *rng,
                         int32_t *states, int32_t *actions);

/** Expands a deterministic table (one action per state, -1 = none) into
 *  policy probabilities (OM_NUM_STATES x OM_NUM_ACTIONS). */
void om_policy_from_table(const int8_t table[OM_NUM_STATES], double *policy);

/**
 * Checks that a trajectory is possible in the MDP: indices in range, every
 * action admissible, every transition of positive probability. Returns 0, or
 * the 1-based step that fails (negated when the failing thing is a state index).
 */
int om_trajectory_check(const int32_t *states, const int32_t *actions, int steps);

#ifdef __cplusplus
}
#endif
#endif
