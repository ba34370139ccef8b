// Seeded demonstration sampling on a TabularMdp.
#include "memtirl/learner/sampling.hpp"

#include <utility>

extern "C" {
#include "memtirl/trajectory.h"
}

namespace memtirl::learner {

Expected<std::vector<Trajectory>> sample_demonstrations(const TabularMdp &mdp,
                                                        const std::vector<Policy> &policies,
                                                        int n, int steps, uint64_t seed)
{
    if (policies.empty())
        return Status::invalid("sampling needs at least one behaviour");
    if (n < 1 || steps < 1)
        return Status::invalid("sampling needs n >= 1 demonstrations of >= 1 steps");
    for (const Policy &p : policies)
        if ((int)p.size() != mdp.num_states)
            return Status::invalid("every policy needs one action per state");
    om_rng_t rng;
    om_rng_seed(&rng, seed);
    const int B = static_cast<int>(policies.size());
    const int *outer = mdp.P.outerIndexPtr();
    const int *inner = mdp.P.innerIndexPtr();
    const double *prob = mdp.P.valuePtr();
    std::vector<Trajectory> out;
    out.reserve(n);
    for (int b = 0; b < B; ++b) {
        int count = n / B + (b < n % B ? 1 : 0);
        for (int q = 0; q < count; ++q) {
            Trajectory t;
            t.label = b;
            int s = om_rng_categorical(&rng, mdp.start.data(), mdp.num_states);
            if (s < 0)
                return Status::invalid("the start distribution is empty");
            t.states.push_back(s);
            for (int k = 0; k < steps; ++k) {
                int a = policies[b][s];
                int r = mdp.row_of(s, a);
                if (r < 0)
                    return Status::invalid("policy of behaviour " + std::to_string(b) +
                                           " has no admissible action in state " + std::to_string(s));
                int j = outer[r] + om_rng_categorical(&rng, prob + outer[r], outer[r + 1] - outer[r]);
                s = inner[j];
                t.actions.push_back(a);
                t.states.push_back(s);
            }
            out.push_back(std::move(t));
        }
    }
    for (int i = n - 1; i > 0; --i) // Fisher-Yates
        std::swap(out[i], out[om_rng_below(&rng, static_cast<uint32_t>(i + 1))]);
    for (int i = 0; i < n; ++i)
        out[i].id = i;
    return out;
}

} // namespace memtirl::learner
