#include "memtirl/follow.h"

#include <string.h>

void ex_follow_init(ex_follow_t *f, int64_t current_id)
{
    memset(f, 0, sizeof *f);
    f->newest_id = current_id;
}

int ex_follow_offer(ex_follow_t *f, const ex_model_t *m)
{
    f->offered++;
    /* The learner re-publishes its last model (at start, --republish): an id
     * not above the newest is a model already evaluated or kept. */
    if (m->model_id <= f->newest_id)
        return 0;
    if (f->have_next)
        f->skipped++;
    f->next = *m;
    f->have_next = 1;
    f->newest_id = m->model_id;
    return 1;
}

int ex_follow_take(ex_follow_t *f, ex_model_t *out)
{
    if (!f->have_next)
        return 0;
    *out = f->next;
    f->have_next = 0;
    return 1;
}
