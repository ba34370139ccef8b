/* Seeded sampling on the onion MDP (xoshiro256** with splitmix64 seeding). */
#include "memtirl/trajectory.h"

#include <string.h>

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void om_rng_seed(om_rng_t *rng, uint64_t seed)
{
    uint64_t x = seed;
    for (int i = 0; i < 4; ++i)
        rng->s[i] = splitmix64(&x);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t om_rng_next(om_rng_t *rng)
{
    uint64_t *s = rng->s;
    uint64_t result = rotl(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

double om_rng_uniform(om_rng_t *rng) { return (double)(om_rng_next(rng) >> 11) * 0x1.0p-53; }

uint32_t om_rng_below(om_rng_t *rng, uint32_t n)
{
    /* Lemire's multiply-shift with rejection: unbiased for every n. */
    uint64_t m = (uint64_t)(uint32_t)(om_rng_next(rng) >> 32) * n;
    uint32_t low = (uint32_t)m;
    if (low < n) {
        uint32_t threshold = (uint32_t)(-n) % n;
        while (low < threshold) {
            m = (uint64_t)(uint32_t)(om_rng_next(rng) >> 32) * n;
            low = (uint32_t)m;
        }
    }
    return (uint32_t)(m >> 32);
}

int om_rng_categorical(om_rng_t *rng, const double *w, int n)
{
    double total = 0.0;
    int last = -1;
    for (int i = 0; i < n; ++i) {
        if (w[i] > 0.0) {
            total += w[i];
            last = i;
        }
    }
    if (last < 0)
        return -1;
    double u = om_rng_uniform(rng) * total;
    for (int i = 0; i < n; ++i) {
        if (w[i] > 0.0) {
            if (u < w[i])
                return i;
            u -= w[i];
        }
    }
    return last; /* rounding left u at the very top */
}

int om_sample_next_state(int s, int a, om_rng_t *rng)
{
    om_outcome_t out[OM_MAX_OUTCOMES];
    int n = om_transition(s, a, out);
    if (n < 0)
        return -1;
    double w[OM_MAX_OUTCOMES];
    for (int i = 0; i < n; ++i)
        w[i] = out[i].prob;
    return out[om_rng_categorical(rng, w, n)].next_state;
}

int om_sample_trajectory(const double *policy, int start_state, int steps, om_rng_t *rng,
                         int32_t *states, int32_t *actions)
{
    if (start_state < 0 || start_state >= OM_NUM_STATES || steps < 0)
        return -1;
    int s = start_state;
    states[0] = s;
    for (int t = 0; t < steps; ++t) {
        double w[OM_NUM_ACTIONS];
        for (int a = 0; a < OM_NUM_ACTIONS; ++a)
            w[a] = om_action_admissible(s, a) ? policy[s * OM_NUM_ACTIONS + a] : 0.0;
        int a = om_rng_categorical(rng, w, OM_NUM_ACTIONS);
        if (a < 0)
            return -1;
        s = om_sample_next_state(s, a, rng);
        actions[t] = a;
        states[t + 1] = s;
    }
    return 0;
}

void om_policy_from_table(const int8_t table[OM_NUM_STATES], double *policy)
{
    memset(policy, 0, sizeof(double) * OM_NUM_STATES * OM_NUM_ACTIONS);
    for (int s = 0; s < OM_NUM_STATES; ++s)
        if (table[s] >= 0 && table[s] < OM_NUM_ACTIONS)
            policy[s * OM_NUM_ACTIONS + table[s]] = 1.0;
}

int om_trajectory_check(const int32_t *states, const int32_t *actions, int steps)
{
    for (int t = 0; t <= steps; ++t)
        if (states[t] < 0 || states[t] >= OM_NUM_STATES)
            return -(t + 1);
    for (int t = 0; t < steps; ++t) {
        if (!om_action_admissible(states[t], actions[t]))
            return t + 1;
        if (om_transition_prob(states[t], actions[t], states[t + 1]) <= 0.0)
            return t + 1;
    }
    return 0;
}
