// Pieces every method shares: finishing a result, reading params.
#include <algorithm>

#include "memtirl/learner/method.hpp"
#include "memtirl/learner/solvers.hpp"

namespace memtirl::learner {

Status finish_result(const TabularMdp &mdp, MultiTaskResult &result)
{
    const int D = static_cast<int>(result.behaviours.size());
    if (D == 0)
        return Status::invalid("a result needs at least one behaviour");
    for (LearnedBehaviour &b : result.behaviours) {
        b.demos.clear();
        Expected<ValueFunction> vf = optimal_policy(mdp, b.theta);
        if (!vf)
            return vf.status();
        Expected<std::vector<int8_t>> table = policy_table(mdp, vf->policy);
        if (!table)
            return table.status();
        b.policy = std::move(*table);
    }
    for (size_t i = 0; i < result.assignment.size(); ++i) {
        int d = result.assignment[i];
        if (d < 0 || d >= D)
            return Status::invalid("assignment refers to a missing behaviour");
        result.behaviours[d].demos.push_back(static_cast<int>(i));
    }
    if (!result.assignment.empty())
        for (LearnedBehaviour &b : result.behaviours)
            b.mixture_weight = static_cast<double>(b.demos.size()) / result.assignment.size();
    return Status::ok();
}

double param_or(const MethodOptions &options, const std::string &key, double fallback)
{
    auto it = options.params.find(key);
    return it == options.params.end() ? fallback : it->second;
}

Status check_params(const MethodOptions &options, const std::vector<std::string> &known)
{
    for (const auto &kv : options.params)
        if (std::find(known.begin(), known.end(), kv.first) == known.end()) {
            std::string list;
            for (const std::string &k : known)
                list += (list.empty() ? "" : ", ") + k;
            return Status::invalid("unknown parameter '" + kv.first + "' (known: " + list + ")");
        }
    return Status::ok();
}

} // namespace memtirl::learner
