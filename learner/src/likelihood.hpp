// One interface over the two likelihood models (private header).
#ifndef MEMTIRL_LEARNER_LIKELIHOOD_HPP
#define MEMTIRL_LEARNER_LIKELIHOOD_HPP

#include <memory>
#include <vector>

#include "demo_set.hpp"
#include "memtirl/learner/causal_maxent.hpp"
#include "memtirl/learner/solvers.hpp"

namespace memtirl::learner {

class Likelihood {
public:
    virtual ~Likelihood() = default;
    virtual Status prepare(const std::vector<Trajectory> &demos) = 0;
    /** Solves for theta; afterwards log_likelihoods() and gradient() refer to it. */
    virtual Status evaluate(const Eigen::VectorXd &theta) = 0;
    virtual Eigen::VectorXd log_likelihoods() = 0;
    /** d/dtheta of sum_i w_i log P_theta(y_i). */
    virtual Eigen::VectorXd gradient(const Eigen::VectorXd &w) = 0;
};

std::unique_ptr<Likelihood> make_likelihood(const TabularMdp &mdp, LikelihoodModel model);

} // namespace memtirl::learner
#endif
