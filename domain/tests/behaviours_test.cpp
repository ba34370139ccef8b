#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <unistd.h>

extern "C" {
#include "memtirl/behaviours.h"
}

namespace {

std::string parse_error(const char *text, int *rc_out = nullptr)
{
    om_behaviour_set_t set;
    set.count = 99;
    char err[256] = "";
    int rc = om_behaviours_parse(text, "test.ini", &set, err, sizeof err);
    if (rc_out)
        *rc_out = rc;
    EXPECT_EQ(set.count, rc == 0 ? set.count : 0) << "nothing half-loaded may be used";
    return rc == 0 ? std::string() : std::string(err);
}

TEST(Behaviours, DefaultFileEqualsEmbeddedDefaults)
{
    om_behaviour_set_t file, def;
    char err[256];
    ASSERT_EQ(om_behaviours_load(MEMTIRL_SOURCE_DIR "/config/experts.ini", &file, err, sizeof err), 0)
        << err;
    om_behaviours_default(&def);
    ASSERT_EQ(file.count, 2);
    ASSERT_EQ(def.count, 2);
    for (int i = 0; i < 2; ++i) {
        EXPECT_STREQ(file.items[i].name, def.items[i].name);
        for (int k = 0; k < OM_NUM_FEATURES; ++k)
            EXPECT_EQ(file.items[i].weights[k], def.items[i].weights[k]);
    }
    EXPECT_STREQ(def.items[0].name, "pick-inspect-place");
    EXPECT_DOUBLE_EQ(def.items[0].weights[5], 0.44);
    EXPECT_DOUBLE_EQ(def.items[1].weights[6], 0.2836);
}

TEST(Behaviours, AnyNumberOfBehaviours)
{
    om_behaviour_set_t set;
    char err[256];
    const char *text =
        "[a]\nweights = 1 2 3 4 5 6 7 8\n"
        "[b] # trailing comment\nweights=0,0,0,0,0,0,0,-1e-3\ndescription = x y\n"
        "[c]\nweights = -1, -2, -3, -4, -5, -6, -7, -8\n";
    ASSERT_EQ(om_behaviours_parse(text, "t", &set, err, sizeof err), 0) << err;
    ASSERT_EQ(set.count, 3);
    EXPECT_EQ(set.items[2].weights[7], -8.0);
    EXPECT_STREQ(set.items[1].description, "x y");
}

TEST(Behaviours, BadFilesNameFileAndLine)
{
    EXPECT_EQ(parse_error("[a]\n\nweights = 1 2 3\n"),
              "test.ini:3: weights has 3 values, expected 8 (one per feature)");
    EXPECT_EQ(parse_error("# x\n[a]\ndescription = no weights\n"),
              "test.ini:2: behaviour 'a' is missing the required key 'weights'");
    EXPECT_EQ(parse_error("[a]\nweights = 1 2 3 4 nan 6 7 8\n"),
              "test.ini:2: weight 5 is not finite");
    EXPECT_EQ(parse_error("[a]\nweights = 1 2 3 4 inf 6 7 8\n"),
              "test.ini:2: weight 5 is not finite");
    EXPECT_EQ(parse_error("[a]\nweights = 1 2 3 4 x 6 7 8\n"),
              "test.ini:2: weight 5 is not a number: 'x 6 7 8'");
    EXPECT_EQ(parse_error("[a]\nweights = 1 2 3 4 5 6 7 8\n[a]\nweights = 1 2 3 4 5 6 7 8\n"),
              "test.ini:3: duplicate behaviour name 'a' (first at line 1)");
    EXPECT_EQ(parse_error("weights = 1 2 3 4 5 6 7 8\n"),
              "test.ini:1: key 'weights' before any [behaviour] section");
    EXPECT_EQ(parse_error("[a]\nweight = 1 2 3 4 5 6 7 8\n"),
              "test.ini:2: unknown key 'weight' (expected 'weights' or 'description')");
    EXPECT_EQ(parse_error("[a b]\n"),
              "test.ini:1: invalid behaviour name 'a b' (use letters, digits, '-', '_', '.')");
    EXPECT_EQ(parse_error("# nothing\n"),
              "test.ini: no behaviours defined (expected a [name] section)");
    EXPECT_EQ(parse_error("[a\n"), "test.ini:1: malformed section header '[a'");
}

TEST(Behaviours, UnreadableFile)
{
    om_behaviour_set_t set;
    char err[256];
    EXPECT_EQ(om_behaviours_load("/nonexistent/experts.ini", &set, err, sizeof err), -1);
    EXPECT_EQ(set.count, 0);
    EXPECT_NE(std::string(err).find("/nonexistent/experts.ini: cannot open"), std::string::npos)
        << err;
}

TEST(Behaviours, SaveLoadRoundTripIsExact)
{
    om_behaviour_set_t def, back;
    om_behaviours_default(&def);
    def.items[1].weights[0] = 0.1 + 0.2;  // not exactly representable in short decimal
    char path[] = "/tmp/memtirl-behavioursXXXXXX";
    int fd = mkstemp(path);
    ASSERT_GE(fd, 0);
    close(fd);
    ASSERT_EQ(om_behaviours_save(path, &def), 0);
    char err[256];
    ASSERT_EQ(om_behaviours_load(path, &back, err, sizeof err), 0) << err;
    std::remove(path);
    ASSERT_EQ(back.count, def.count);
    for (int i = 0; i < def.count; ++i)
        for (int k = 0; k < OM_NUM_FEATURES; ++k)
            EXPECT_EQ(back.items[i].weights[k], def.items[i].weights[k]);
}

}  // namespace
