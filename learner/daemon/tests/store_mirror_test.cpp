// The store's mirror (DIR/store.log.mirror): damage to any one region of
// either file loses no acknowledged record, and stores without a mirror
// get one.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <random>

#include <sys/stat.h>
#include <unistd.h>

#include "memtirl/daemon/store.hpp"
#include "memtirl/daemon/validate.hpp"
#include "memtirl/learned_model_t.hpp"
#include "test_util.hpp"

using namespace memtirl::daemon;
using memtirl::daemon::test::encode;
using memtirl::daemon::test::random_demo;
using memtirl::daemon::test::TempDir;

namespace {

std::vector<uint8_t> read_file(const std::string &p)
{
    std::ifstream f(p, std::ios::binary);
    return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), {});
}

void write_file(const std::string &p, const std::vector<uint8_t> &b)
{
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char *>(b.data()), std::streamsize(b.size()));
}

void stage(DemoStore &s, int64_t id, int steps)
{
    auto buf = encode(random_demo(id, steps, uint64_t(id) * 31 + 1));
    Demo d;
    ASSERT_EQ(parse_demonstration(buf.data(), buf.size(), &d, nullptr), Reject::kNone);
    ASSERT_EQ(s.stage(std::move(d), buf.data(), buf.size()), StageResult::kStaged);
}

std::vector<uint8_t> encode_model(int64_t id)
{
    memtirl::learned_model_t m{};
    m.model_id = id;
    m.method = "memtirl";
    m.status = memtirl::learned_model_t::STATUS_OK;
    std::vector<uint8_t> buf(size_t(m.getEncodedSize()));
    m.encode(buf.data(), 0, int(buf.size()));
    return buf;
}

/** 40 demonstrations in 8 commits of varied lengths, and 2 models. */
void build(const std::string &dir)
{
    DemoStore s;
    ASSERT_TRUE(s.open(dir, 1000, nullptr).is_ok());
    int64_t id = 1;
    for (int batch = 0; batch < 8; ++batch) {
        for (int k = 0; k < 5; ++k, ++id) stage(s, id, 5 + int(id * 7 % 60));
        ASSERT_TRUE(s.commit().has_value());
        if (batch == 3 || batch == 7) {
            auto mid = s.reserve_model_id();
            ASSERT_TRUE(mid.has_value());
            auto mb = encode_model(*mid);
            ASSERT_TRUE(s.append_model(mb.data(), mb.size(), *mid, true).is_ok());
        }
    }
}

void expect_all(const DemoStore &s, const DemoStore::OpenReport &rep, const std::string &what)
{
    EXPECT_EQ(s.demos().size(), 40u) << what;
    for (size_t i = 0; i < s.demos().size(); ++i) EXPECT_EQ(s.demos()[i].id, int64_t(i + 1)) << what;
    EXPECT_EQ(rep.models, 2u) << what;
    EXPECT_TRUE(rep.log.damaged.empty()) << what;
    EXPECT_EQ(rep.log.lost_records, 0u) << what;
    EXPECT_FALSE(rep.log.truncated) << what;
    EXPECT_FALSE(s.degraded()) << what;
    EXPECT_TRUE(s.log().has_mirror()) << what;
}

} // namespace

TEST(StoreMirror, EveryCommitWritesTheSameBytesToBothFiles)
{
    TempDir dir;
    build(dir.path);
    const auto log = read_file(dir.path + "/store.log");
    EXPECT_GT(log.size(), 2000u);
    EXPECT_EQ(read_file(dir.path + "/store.log.mirror"), log);
}

// Random regions of 1 to 600 bytes overwritten with random bytes, in the log
// or in the mirror, one region per round and a reopen after each: nothing is
// lost, the damaged file is repaired, and both files are equal again.
TEST(StoreMirror, ARandomRegionDamagedInEitherFileLosesNothing)
{
    TempDir dir;
    build(dir.path);
    const std::string logp = dir.path + "/store.log", mirp = logp + ".mirror";
    const auto good = read_file(logp);
    std::mt19937_64 rng(20261218);
    size_t restored = 0;
    for (int round = 0; round < 60; ++round) {
        const bool in_log = round % 2 == 0;
        auto bytes = good;
        const size_t len = 1 + rng() % 600;
        const size_t off = rng() % (bytes.size() - 1);
        for (size_t k = off; k < std::min(bytes.size(), off + len); ++k) bytes[k] = uint8_t(rng());
        write_file(in_log ? logp : mirp, bytes);
        DemoStore s;
        DemoStore::OpenReport rep;
        ASSERT_TRUE(s.open(dir.path, 1000, &rep).is_ok()) << round;
        const std::string what = "round " + std::to_string(round) + " offset " + std::to_string(off);
        expect_all(s, rep, what);
        if (in_log) {
            EXPECT_GE(rep.log.mirror_repaired, 1u) << what;
            restored += rep.log.mirror_repaired;
        } else {
            EXPECT_EQ(rep.log.mirror_repaired, 0u) << what;
        }
        EXPECT_EQ(read_file(logp), good) << what;
        EXPECT_EQ(read_file(mirp), good) << what;
    }
    EXPECT_GE(restored, 30u);
}

// A cut log (a lost tail, or the whole file gone) comes back from the
// mirror, and a cut mirror from the log.
TEST(StoreMirror, ATruncatedOrMissingFileIsRestoredFromTheOther)
{
    TempDir dir;
    build(dir.path);
    const std::string logp = dir.path + "/store.log", mirp = logp + ".mirror";
    const auto good = read_file(logp);
    for (size_t keep : {size_t(0), size_t(5), sizeof kStoreMagic, good.size() / 3, good.size() - 1}) {
        for (int which = 0; which < 2; ++which) {
            write_file(which == 0 ? logp : mirp, std::vector<uint8_t>(good.begin(), good.begin() + long(keep)));
            DemoStore s;
            DemoStore::OpenReport rep;
            ASSERT_TRUE(s.open(dir.path, 1000, &rep).is_ok());
            const std::string what = (which == 0 ? "log cut to " : "mirror cut to ") + std::to_string(keep);
            expect_all(s, rep, what);
            EXPECT_EQ(read_file(logp), good) << what;
            EXPECT_EQ(read_file(mirp), good) << what;
        }
    }
    ::unlink(mirp.c_str());
    DemoStore s;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(s.open(dir.path, 1000, &rep).is_ok());
    expect_all(s, rep, "mirror removed");
    EXPECT_EQ(read_file(mirp), good);
}

// The same record damaged in both files is lost (two faults): the log's own
// damage rules apply, and the rewrite leaves a fresh mirror of the new log.
TEST(StoreMirror, TheSameRecordDamagedInBothIsLostAndCounted)
{
    TempDir dir;
    build(dir.path);
    const std::string logp = dir.path + "/store.log", mirp = logp + ".mirror";
    auto bytes = read_file(logp);
    bytes[bytes.size() / 2] ^= 0x40;
    write_file(logp, bytes);
    write_file(mirp, bytes);
    DemoStore s;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(s.open(dir.path, 1000, &rep).is_ok());
    EXPECT_EQ(rep.log.mirror_repaired, 0u);
    EXPECT_EQ(rep.log.damaged.size(), 1u);
    EXPECT_GE(rep.log.lost_records, 1u);
    EXPECT_EQ(s.demos().size() + rep.models, 41u);
    EXPECT_TRUE(s.degraded());
    EXPECT_TRUE(rep.repaired);
    EXPECT_EQ(read_file(mirp), read_file(logp));
}

// A mirror that cannot be made (here a directory has its name) leaves the
// store working with one copy, and the report says so.
TEST(StoreMirror, NoMirrorIsSaidPlainly)
{
    TempDir dir;
    const std::string mirp = dir.path + "/store.log.mirror";
    ASSERT_EQ(::mkdir(mirp.c_str(), 0755), 0); // cannot be opened for writing nor renamed over
    DemoStore s;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(s.open(dir.path, 1000, &rep).is_ok());
    EXPECT_FALSE(s.log().has_mirror());
    EXPECT_FALSE(rep.log.mirror_problem.empty());
    stage(s, 1, 10);
    ASSERT_TRUE(s.commit().has_value());
    EXPECT_EQ(s.demos().size(), 1u);
    ::rmdir(mirp.c_str());
}
