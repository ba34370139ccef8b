#include "memtirl/daemon/incremental.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace memtirl::daemon {

ModelChange compare_models(const memtirl::learned_model_t &parent, const memtirl::learned_model_t &child)
{
    ModelChange c;
    c.parent_model_id = parent.model_id;
    const int P = parent.num_behaviours, C = child.num_behaviours;
    std::unordered_map<int64_t, int> before;
    before.reserve(size_t(parent.num_demos));
    for (int32_t i = 0; i < parent.num_demos; ++i) before[parent.demo_ids[size_t(i)]] = parent.assignment[size_t(i)];
    // overlap[c][p]: demonstrations both saw, in child behaviour c and parent behaviour p.
    std::vector<std::vector<int>> overlap(size_t(std::max(C, 0)), std::vector<int>(size_t(std::max(P, 0)), 0));
    std::vector<std::pair<int, int>> shared; // (child behaviour, parent behaviour) per shared demonstration
    for (int32_t i = 0; i < child.num_demos; ++i) {
        auto it = before.find(child.demo_ids[size_t(i)]);
        if (it == before.end()) {
            ++c.demos_added;
            continue;
        }
        const int a = child.assignment[size_t(i)], b = it->second;
        if (a < 0 || a >= C || b < 0 || b >= P) continue; // a checked model never has one
        ++overlap[size_t(a)][size_t(b)];
        shared.emplace_back(a, b);
    }
    std::vector<int> match(size_t(std::max(C, 0)), -1), matched_p(size_t(std::max(P, 0)), -1);
    for (;;) {
        int bc = -1, bp = -1, best = 0;
        for (int x = 0; x < C; ++x)
            for (int y = 0; y < P; ++y)
                if (match[size_t(x)] < 0 && matched_p[size_t(y)] < 0 && overlap[size_t(x)][size_t(y)] > best) {
                    best = overlap[size_t(x)][size_t(y)];
                    bc = x;
                    bp = y;
                }
        if (bc < 0) break;
        match[size_t(bc)] = bp;
        matched_p[size_t(bp)] = bc;
    }
    for (const auto &s : shared)
        if (match[size_t(s.first)] != s.second) ++c.demos_moved;
    for (int x = 0; x < C; ++x) {
        const int y = match[size_t(x)];
        if (y < 0) {
            ++c.behaviours_added;
            continue;
        }
        const auto &bc = child.behaviours[size_t(x)], &bp = parent.behaviours[size_t(y)];
        const int K = std::min(bc.num_features, bp.num_features);
        for (int k = 0; k < K; ++k)
            c.max_weight_change = std::max(c.max_weight_change, std::fabs(bc.weights[size_t(k)] - bp.weights[size_t(k)]));
        const int S = std::min(bc.num_states, bp.num_states);
        for (int s = 0; s < S; ++s) c.policy_states_changed += bc.policy[size_t(s)] != bp.policy[size_t(s)];
    }
    for (int y = 0; y < P; ++y) c.behaviours_removed += matched_p[size_t(y)] < 0;
    return c;
}

void set_change(memtirl::learned_model_t &m, const ModelChange &c)
{
    m.parent_model_id = c.parent_model_id;
    m.demos_added = c.demos_added;
    m.demos_moved = c.demos_moved;
    m.max_weight_change = c.max_weight_change;
    m.policy_states_changed = c.policy_states_changed;
    m.behaviours_added = c.behaviours_added;
    m.behaviours_removed = c.behaviours_removed;
}

memtirl::learner::MemtirlWarmStart warm_start_from(const memtirl::learned_model_t &parent,
                                                    const std::vector<int64_t> &demo_ids)
{
    memtirl::learner::MemtirlWarmStart w;
    w.assignment.assign(demo_ids.size(), -1);
    if (parent.num_behaviours < 1) return w;
    const int K = parent.behaviours[0].num_features;
    for (const auto &b : parent.behaviours)
        if (b.num_features != K) return w;
    w.theta.resize(K, parent.num_behaviours);
    for (int d = 0; d < parent.num_behaviours; ++d)
        for (int k = 0; k < K; ++k) w.theta(k, d) = parent.behaviours[size_t(d)].weights[size_t(k)];
    std::unordered_map<int64_t, int> before;
    before.reserve(size_t(parent.num_demos));
    for (int32_t i = 0; i < parent.num_demos; ++i) before[parent.demo_ids[size_t(i)]] = parent.assignment[size_t(i)];
    for (size_t i = 0; i < demo_ids.size(); ++i) {
        auto it = before.find(demo_ids[i]);
        if (it != before.end() && it->second >= 0 && it->second < parent.num_behaviours) w.assignment[i] = it->second;
    }
    return w;
}

bool update_due(int64_t new_demos, int32_t every, double seconds_since_update, int32_t seconds)
{
    if (new_demos <= 0) return false;
    if (every > 0 && new_demos >= every) return true;
    return seconds > 0 && seconds_since_update >= double(seconds);
}

} // namespace memtirl::daemon
