/**
 * @file incremental.hpp
 * @brief The learner daemon's incremental mode, the parts that need no bus:
 *        when to update, the warm start taken from the last model, and the
 *        change of a model against its predecessor (docs/learner-daemon.md,
 *        "Incremental mode").
 */
#ifndef MEMTIRL_DAEMON_INCREMENTAL_HPP
#define MEMTIRL_DAEMON_INCREMENTAL_HPP

#include <cstdint>
#include <vector>

#include "memtirl/learned_model_t.hpp"
#include "memtirl/learner/memtirl.hpp"

namespace memtirl::daemon {

/** What a model changed against its parent. Behaviours are matched one to
 *  one by the demonstrations both models saw: the pair that shares the most
 *  demonstrations first, then the next among those left (a pair must share
 *  at least one). */
struct ModelChange {
    int64_t parent_model_id = 0;
    int32_t demos_added = 0;           ///< in the child, not in the parent
    int32_t demos_moved = 0;           ///< in both, behaviour not the matched one
    double max_weight_change = 0.0;    ///< over matched pairs and features
    int32_t policy_states_changed = 0; ///< over matched pairs: states whose action differs
    int32_t behaviours_added = 0;      ///< child behaviours left unmatched
    int32_t behaviours_removed = 0;    ///< parent behaviours left unmatched
};

ModelChange compare_models(const memtirl::learned_model_t &parent, const memtirl::learned_model_t &child);

/** Writes @p c into the lineage fields of @p m (update is set by the caller). */
void set_change(memtirl::learned_model_t &m, const ModelChange &c);

/** The warm start for demonstrations @p demo_ids from @p parent: its weights
 *  (K x D) and, per demonstration, its behaviour in the parent or -1 for one
 *  the parent did not see. Empty theta when the parent has no behaviour. */
memtirl::learner::MemtirlWarmStart warm_start_from(const memtirl::learned_model_t &parent,
                                                    const std::vector<int64_t> &demo_ids);

/** The rule that starts an update: at least @p every demonstrations the last
 *  model did not see, or at least one and @p seconds (> 0) since the last
 *  update was dispatched. */
bool update_due(int64_t new_demos, int32_t every, double seconds_since_update, int32_t seconds);

} // namespace memtirl::daemon
#endif
