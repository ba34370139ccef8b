/**
 * @file sampling.hpp
 * @brief Seeded sampling of demonstrations from deterministic expert policies
 *        on any TabularMdp (the generator is domain's xoshiro256**, so a seed
 *        gives the same demonstrations on every platform).
 */
#ifndef MEMTIRL_LEARNER_SAMPLING_HPP
#define MEMTIRL_LEARNER_SAMPLING_HPP

#include <cstdint>
#include <vector>

#include "memtirl/learner/solvers.hpp"
#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::learner {

/** @p n demonstrations of @p steps steps: behaviour b contributes n/B of them
 *  (the first n mod B behaviours one more), each starts in a state drawn from
 *  mdp.start and follows policies[b]; the set is shuffled. label = behaviour,
 *  id = position in the returned set. */
Expected<std::vector<Trajectory>> sample_demonstrations(const TabularMdp &mdp,
                                                        const std::vector<Policy> &policies,
                                                        int n, int steps, uint64_t seed);

} // namespace memtirl::learner
#endif
