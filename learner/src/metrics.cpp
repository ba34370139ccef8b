// ILE, adjusted Rand index, cluster count.
#include "memtirl/learner/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "memtirl/learner/solvers.hpp"

namespace memtirl::learner {

std::vector<int> reachable_states(const TabularMdp &mdp, const std::vector<int> &policy)
{
    std::vector<char> seen(mdp.num_states, 0);
    std::vector<int> stack;
    for (int s = 0; s < mdp.num_states; ++s)
        if (mdp.start(s) > 0.0) {
            seen[s] = 1;
            stack.push_back(s);
        }
    const int *outer = mdp.P.outerIndexPtr();
    const int *inner = mdp.P.innerIndexPtr();
    while (!stack.empty()) {
        int s = stack.back();
        stack.pop_back();
        int r = (s < (int)policy.size() && policy[s] >= 0) ? mdp.row_of(s, policy[s]) : -1;
        if (r < 0)
            continue;
        for (int j = outer[r]; j < outer[r + 1]; ++j)
            if (!seen[inner[j]]) {
                seen[inner[j]] = 1;
                stack.push_back(inner[j]);
            }
    }
    std::vector<int> out;
    for (int s = 0; s < mdp.num_states; ++s)
        if (seen[s])
            out.push_back(s);
    return out;
}

Expected<Ile> inverse_learning_error(const TabularMdp &mdp, const Eigen::VectorXd &theta_true,
                                     const Eigen::VectorXd &theta_learned)
{
    Status st = check_theta(mdp, theta_learned);
    if (!st)
        return Status::invalid("learned " + st.message());
    Expected<ValueFunction> star = optimal_policy(mdp, theta_true);
    if (!star)
        return star.status();
    Expected<ValueFunction> learned = optimal_policy(mdp, theta_learned);
    if (!learned)
        return learned.status();
    Expected<Eigen::VectorXd> vl = evaluate_policy(mdp, theta_true, learned->policy);
    if (!vl)
        return vl.status();
    // V* >= V^{pi_L} up to round-off; the clamp keeps the norm from counting noise.
    Eigen::VectorXd diff = (star->V - *vl).cwiseMax(0.0);
    diff = (diff.array() < 1e-9 * (1.0 + star->V.cwiseAbs().array())).select(0.0, diff);
    Ile out;
    std::vector<int> reach = reachable_states(mdp, star->policy);
    double norm_star = 0.0;
    for (int s : reach) {
        out.ile += diff(s);
        norm_star += std::fabs(star->V(s));
    }
    out.num_states = static_cast<int>(reach.size());
    out.ile_pct = norm_star > 0.0 ? 100.0 * out.ile / norm_star : 0.0;
    out.ile_all = diff.sum();
    double all_star = star->V.cwiseAbs().sum();
    out.ile_all_pct = all_star > 0.0 ? 100.0 * out.ile_all / all_star : 0.0;
    out.ile_start = mdp.start.dot(diff);
    return out;
}

Expected<Ile> mean_inverse_learning_error(const TabularMdp &mdp,
                                          const std::vector<Eigen::VectorXd> &true_thetas,
                                          const std::vector<int> &labels,
                                          const std::vector<Eigen::VectorXd> &learned_thetas,
                                          const std::vector<int> &assignment)
{
    if (labels.empty() || labels.size() != assignment.size())
        return Status::invalid("ILE needs one label and one assignment per demonstration");
    std::map<std::pair<int, int>, Ile> cache;
    Ile mean;
    for (size_t i = 0; i < labels.size(); ++i) {
        int l = labels[i], a = assignment[i];
        if (l < 0 || l >= (int)true_thetas.size() || a < 0 || a >= (int)learned_thetas.size())
            return Status::invalid("ILE: label or assignment out of range");
        auto it = cache.find({l, a});
        if (it == cache.end()) {
            Expected<Ile> e = inverse_learning_error(mdp, true_thetas[l], learned_thetas[a]);
            if (!e)
                return e.status();
            it = cache.emplace(std::make_pair(l, a), *e).first;
        }
        mean.ile += it->second.ile;
        mean.ile_pct += it->second.ile_pct;
        mean.ile_all += it->second.ile_all;
        mean.ile_all_pct += it->second.ile_all_pct;
        mean.ile_start += it->second.ile_start;
        mean.num_states += it->second.num_states;
    }
    const double n = static_cast<double>(labels.size());
    mean.ile /= n;
    mean.ile_pct /= n;
    mean.ile_all /= n;
    mean.ile_all_pct /= n;
    mean.ile_start /= n;
    mean.num_states = static_cast<int>(std::lround(mean.num_states / n));
    return mean;
}

Expected<double> adjusted_rand_index(const std::vector<int> &a, const std::vector<int> &b)
{
    if (a.size() != b.size() || a.empty())
        return Status::invalid("ARI needs two non-empty labelings of equal length");
    std::map<std::pair<int, int>, long> nij;
    std::map<int, long> ai, bj;
    for (size_t q = 0; q < a.size(); ++q) {
        nij[{a[q], b[q]}]++;
        ai[a[q]]++;
        bj[b[q]]++;
    }
    auto c2 = [](long x) { return 0.5 * static_cast<double>(x) * (x - 1); };
    double sum_ij = 0.0, sum_a = 0.0, sum_b = 0.0;
    for (auto &kv : nij)
        sum_ij += c2(kv.second);
    for (auto &kv : ai)
        sum_a += c2(kv.second);
    for (auto &kv : bj)
        sum_b += c2(kv.second);
    double total = c2(static_cast<long>(a.size()));
    double expected = total > 0.0 ? sum_a * sum_b / total : 0.0;
    double max_index = 0.5 * (sum_a + sum_b);
    if (max_index == expected) // both trivial (one cluster, or all singletons): identical structure
        return (ai.size() == bj.size()) ? 1.0 : 0.0;
    return (sum_ij - expected) / (max_index - expected);
}

int count_clusters(const std::vector<int> &assignment)
{
    return static_cast<int>(std::set<int>(assignment.begin(), assignment.end()).size());
}

} // namespace memtirl::learner
