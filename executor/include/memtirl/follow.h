/**
 * @file follow.h
 * @brief Evaluate mode's --follow: which LEARNED_MODEL to evaluate next.
 *
 * While a model is being evaluated, newer models heard on LEARNED_MODEL are
 * offered here; only the newest (highest model_id) is kept, so a learner
 * publishing faster than the evaluation runs is sampled, not queued. When the
 * evaluation of a model ends, the executor takes the kept one (if any) and
 * evaluates it, so the sorting table follows the learner over time
 * (docs/executor.md, "Following the learner").
 */
#ifndef MEMTIRL_EXECUTOR_FOLLOW_H
#define MEMTIRL_EXECUTOR_FOLLOW_H

#include <stdint.h>

#include "memtirl/executor.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ex_follow {
    int have_next;
    ex_model_t next;      /**< the newest model not evaluated yet */
    int64_t newest_id;    /**< highest model_id evaluated or kept */
    int64_t offered;      /**< models offered */
    int64_t skipped;      /**< kept models replaced by a newer one before their turn */
} ex_follow_t;

/** Starts following after @p current_id (the model evaluated first). */
void ex_follow_init(ex_follow_t *f, int64_t current_id);

/** Offers a validated model; keeps it when its id is above every id seen.
 *  Returns 1 when kept, 0 when ignored (old, repeated or re-published). */
int ex_follow_offer(ex_follow_t *f, const ex_model_t *m);

/** Moves the kept model into @p *out; returns 1, or 0 when there is none. */
int ex_follow_take(ex_follow_t *f, ex_model_t *out);

#ifdef __cplusplus
}
#endif
#endif
