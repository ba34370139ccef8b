/**
 * @file method.hpp
 * @brief The common interface of every multi-task IRL learner and the
 *        registry that makes them by name ("maxent", "memtirl", ...).
 *
 * A learner sees only unlabeled demonstrations (Trajectory::label is never
 * read) and returns one reward per behaviour it found, the mixture weights,
 * the assignment of every demonstration, and each behaviour's optimal
 * (hard, discounted) policy table. learn() may run on a worker thread; it
 * calls the progress callback from that thread, and stops with
 * ErrorCode::kCancelled when the callback returns false.
 */
#ifndef MEMTIRL_LEARNER_METHOD_HPP
#define MEMTIRL_LEARNER_METHOD_HPP

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::learner {

struct Progress {
    int iteration = 0;
    double objective = 0.0;
    double gradient_norm = 0.0;
    int clusters = 0;
    double progress = 0.0; ///< 0..1, an estimate
};

/** Return false to cancel the run. A method may call it again with the same
 *  report while a long iteration runs, so that a cancel is heard promptly. */
using ProgressCallback = std::function<bool(const Progress &)>;

/** Options every method understands; method-specific ones go in params by
 *  name (each method documents its keys; unknown keys are an error). */
struct MethodOptions {
    uint64_t seed = 1;
    int max_clusters = 6;   ///< upper bound on behaviours (methods that fix it use it as the count)
    int max_iterations = 0; ///< 0 = the method's default
    std::map<std::string, double> params;
};

struct LearnedBehaviour {
    Eigen::VectorXd theta;        ///< K reward weights
    double mixture_weight = 0.0;  ///< pi_d, sums to 1 over behaviours
    std::vector<int8_t> policy;   ///< optimal action per state (-1 none), discount mdp.discount
    std::vector<int> demos;       ///< indices of the demonstrations assigned to it
};

struct MultiTaskResult {
    std::string method;
    std::vector<LearnedBehaviour> behaviours;
    std::vector<int> assignment;  ///< behaviour index per demonstration
    int iterations = 0;
    double objective = 0.0;       ///< the method's own objective at the result
    double gradient_norm = 0.0;
    double seconds = 0.0;
};

class Method {
public:
    virtual ~Method() = default;
    virtual std::string name() const = 0;
    /** One line describing the method and its params keys. */
    virtual std::string description() const = 0;
    virtual Expected<MultiTaskResult> learn(const TabularMdp &mdp,
                                            const std::vector<Trajectory> &demos,
                                            const MethodOptions &options,
                                            const ProgressCallback &progress) const = 0;
};

/** A new learner for @p name, or nullptr when no method has that name. */
std::unique_ptr<Method> make_method(const std::string &name);

/** Names make_method() knows, in registry order. */
std::vector<std::string> method_names();

/** Fills behaviours[d].policy (optimal hard policy), .demos and
 *  mixture weights from assignment; shared by every method. */
Status finish_result(const TabularMdp &mdp, MultiTaskResult &result);

/** Reads params[key] or returns @p fallback; used by methods. */
double param_or(const MethodOptions &options, const std::string &key, double fallback);

/** Error if options.params has a key not in @p known. */
Status check_params(const MethodOptions &options, const std::vector<std::string> &known);

} // namespace memtirl::learner
#endif
