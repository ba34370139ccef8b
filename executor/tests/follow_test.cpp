// Evaluate mode's --follow: only newer models are taken, the newest wins.
#include <gtest/gtest.h>

#include <cstring>

#include "memtirl/follow.h"

namespace {

ex_model_t model(int64_t id)
{
    ex_model_t m;
    std::memset(&m, 0, sizeof m);
    m.model_id = id;
    m.num_behaviours = 1;
    return m;
}

} // namespace

TEST(Follow, TakesOnlyNewerModelsAndTheNewestOfThem)
{
    ex_follow_t f;
    ex_follow_init(&f, 5);
    ex_model_t out = model(0);
    auto offer = [&](int64_t id) {
        ex_model_t m = model(id);
        return ex_follow_offer(&f, &m);
    };
    EXPECT_EQ(ex_follow_take(&f, &out), 0);
    EXPECT_EQ(offer(5), 0); // re-published: already evaluated
    EXPECT_EQ(offer(3), 0);
    EXPECT_EQ(offer(7), 1);
    EXPECT_EQ(offer(9), 1); // replaces 7 before its turn
    EXPECT_EQ(offer(8), 0);
    EXPECT_EQ(f.skipped, 1);
    EXPECT_EQ(f.offered, 5);
    ASSERT_EQ(ex_follow_take(&f, &out), 1);
    EXPECT_EQ(out.model_id, 9);
    EXPECT_EQ(ex_follow_take(&f, &out), 0);
    EXPECT_EQ(offer(9), 0); // taken: not again
}
