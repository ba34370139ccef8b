// ME-MTIRL entry points for the warm start (private header): run the
// ascent and the selection moves of memtirl.cpp from a given state instead
// of the seeded restarts (memtirl_warm.cpp builds those states).
#ifndef MEMTIRL_LEARNER_MEMTIRL_INTERNAL_HPP
#define MEMTIRL_LEARNER_MEMTIRL_INTERNAL_HPP

#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "memtirl/learner/memtirl.hpp"

namespace memtirl::learner::detail {

/** A state of the ascent: parameters x (P x D, P = memtirl_param_dim) and
 *  soft assignments v (D x N, columns on the simplex, entries > 0). */
struct MemtirlStart {
    Eigen::MatrixXd x, v;
};

struct MemtirlRefined {
    /** As memtirl_learn returns it (objective = score), but without the
     *  policy tables, demos and mixture weights (finish_result): a value
     *  iteration per behaviour was a fifth of a small warm update, spent
     *  on candidates that are then discarded. */
    MultiTaskResult result;
    Eigen::MatrixXd x;        ///< P x D parameters of result.behaviours, in order
    Eigen::VectorXd demo_ll;  ///< log P of each demonstration under its assigned behaviour
    /** refine's @p bar was not beaten: result.objective is only an upper
     *  bound of the score (the Occam factors were not computed). */
    bool below_bar = false;
};

/** K, or K + 1 when the options learn a noise level per cluster. */
int memtirl_param_dim(const TabularMdp &mdp, const MemtirlOptions &options);

/** The demonstrations prepared once (the likelihood's per-step tables) for
 *  several runs of the ascent from given states. */
class MemtirlSession {
public:
    MemtirlSession();
    ~MemtirlSession();
    MemtirlSession(const MemtirlSession &) = delete;
    MemtirlSession &operator=(const MemtirlSession &) = delete;

    Status prepare(const TabularMdp &mdp, const std::vector<Trajectory> &demos, const MemtirlOptions &options);

    /** log P_{x_d}(y_i), D x N, for every cluster column of @p x (P x D). */
    Expected<Eigen::MatrixXd> log_likelihoods(const Eigen::MatrixXd &x);

    /** Converges the ascent from @p start (at most @p max_outer outer
     *  iterations when > 0, else the options' limit); with @p removal also
     *  runs the cluster-removal moves (the Dirichlet-process evidence
     *  decides). Adds the outer iterations to @p *iterations. Without the
     *  removal moves and with the evidence score, a state whose score cannot
     *  exceed @p bar is returned with below_bar set (its score not computed). */
    Expected<MemtirlRefined> refine(const MemtirlStart &start, bool removal, int max_outer,
                                    const ProgressCallback &progress, int *iterations,
                                    double bar = -std::numeric_limits<double>::infinity());

private:
    Status check_x(const Eigen::MatrixXd &x) const;
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace memtirl::learner::detail
#endif
