#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <random>

#include <sys/resource.h>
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

uint64_t file_size(const std::string &p)
{
    struct stat st;
    return stat(p.c_str(), &st) == 0 ? uint64_t(st.st_size) : 0;
}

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

// Most tests here damage the log to test its recovery rules, which apply
// when no intact copy exists: remove the mirror first (MirrorRestores* test
// the mirror itself).
void drop_mirror(const std::string &log) { ::unlink((log + ".mirror").c_str()); }

StageResult stage(DemoStore &s, int64_t id, int steps = 50)
{
    auto m = random_demo(id, steps, uint64_t(id) * 31 + 1);
    auto buf = encode(m);
    Demo d;
    EXPECT_EQ(parse_demonstration(buf.data(), buf.size(), &d, nullptr), Reject::kNone);
    return s.stage(std::move(d), buf.data(), buf.size());
}

std::vector<uint8_t> encode_model(int64_t id, int8_t status)
{
    memtirl::learned_model_t m{};
    m.model_id = id;
    m.request_id = id * 10;
    m.method = "memtirl";
    m.status = status;
    m.num_behaviours = 0;
    m.num_demos = 0;
    std::vector<uint8_t> buf(size_t(m.getEncodedSize()));
    m.encode(buf.data(), 0, int(buf.size()));
    return buf;
}

} // namespace

TEST(Crc32, KnownValue)
{
    // The standard check value of CRC-32/ISO-HDLC.
    EXPECT_EQ(crc32(0, "123456789", 9), 0xCBF43926u);
    EXPECT_EQ(crc32(crc32(0, "1234", 4), "56789", 5), 0xCBF43926u);
    EXPECT_EQ(crc32(0, "", 0), 0u);
}

namespace {
// The store's own table-driven CRC-32 from before it used zlib's (commit
// a11c1ce): every store written since the store's first version carries it.
uint32_t crc32_before_zlib(uint32_t crc, const uint8_t *p, size_t n)
{
    uint32_t t[256];
    for (uint32_t i = 0; i < 256; ++i) {
        uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        t[i] = c;
    }
    uint32_t c = crc ^ 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) c = t[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}
} // namespace

TEST(Crc32, SameAsTheStoresOwnCrcOnRandomDataAndSplits)
{
    std::mt19937_64 rng(13);
    std::vector<uint8_t> buf(70000);
    for (auto &b : buf) b = uint8_t(rng());
    for (size_t n : {size_t(1), size_t(3), size_t(15), size_t(16), size_t(17), size_t(63), size_t(64),
                     size_t(65), size_t(204), size_t(1000), size_t(3054), size_t(65537), buf.size()}) {
        const uint32_t want = crc32_before_zlib(0, buf.data(), n);
        ASSERT_EQ(crc32(0, buf.data(), n), want) << n << " bytes";
        // Continued over two pieces, as record_crc does (header, then payload).
        const size_t cut = size_t(rng() % (n + 1));
        ASSERT_EQ(crc32(crc32(0, buf.data(), cut), buf.data() + cut, n - cut), want) << n << " cut " << cut;
        // And from a non-zero start value.
        ASSERT_EQ(crc32(0x12345678u, buf.data(), n), crc32_before_zlib(0x12345678u, buf.data(), n));
    }
}

// A store written by memtirl-learner built from commit a11c1ce (before zlib):
// 12 demonstrations (ids 500..511, sender 3) and two MaxEnt models,
// learner/daemon/tests/data/store-before-zlib. It must load as written: no
// CRC mismatch, no damage, nothing cut, and the model ids carry on.
TEST(Store, AStoreWrittenBeforeZlibLoadsUnchanged)
{
    const std::string src = MEMTIRL_DAEMON_TEST_DATA "/store-before-zlib";
    TempDir dir;
    for (const char *f : {"store.log", "model-id"}) {
        auto bytes = read_file(src + "/" + f);
        ASSERT_FALSE(bytes.empty()) << src << "/" << f;
        write_file(dir.path + "/" + f, bytes);
    }
    const auto before = read_file(dir.path + "/store.log");
    // Every record's CRC, recomputed over the old bytes.
    size_t records = 0;
    for (size_t at = sizeof kStoreMagic; at < before.size(); ++records) {
        ASSERT_LE(at + kRecordHeaderBytes, before.size());
        const uint8_t *h = before.data() + at;
        const uint32_t len = uint32_t(h[8]) | uint32_t(h[9]) << 8 | uint32_t(h[10]) << 16 | uint32_t(h[11]) << 24;
        const uint32_t stored = uint32_t(h[12]) | uint32_t(h[13]) << 8 | uint32_t(h[14]) << 16 | uint32_t(h[15]) << 24;
        ASSERT_LE(at + kRecordHeaderBytes + len, before.size());
        EXPECT_EQ(crc32(crc32(0, h + 4, 8), h + kRecordHeaderBytes, len), stored) << "record at " << at;
        at += kRecordHeaderBytes + len;
    }
    EXPECT_EQ(records, 14u);
    DemoStore s;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
    EXPECT_FALSE(rep.log.truncated);
    EXPECT_TRUE(rep.log.damaged.empty());
    EXPECT_EQ(rep.log.records, 14u);
    EXPECT_FALSE(rep.id_mark_damaged);
    EXPECT_FALSE(s.degraded());
    EXPECT_EQ(rep.demos, 12u);
    // Its two models are of the learned_model_t before the incremental
    // fields were appended: intact, superseded, not damage.
    EXPECT_EQ(rep.models, 0u);
    EXPECT_EQ(rep.superseded_models, 2u);
    ASSERT_EQ(s.demos().size(), 12u);
    for (size_t i = 0; i < 12; ++i) {
        EXPECT_EQ(s.demos()[i].id, int64_t(500 + i));
        EXPECT_EQ(s.demos()[i].sender, 3);
        EXPECT_EQ(s.demos()[i].actions.size(), 50u);
    }
    EXPECT_TRUE(s.last_model().empty());
    EXPECT_EQ(s.last_model_id(), rep.id_from_mark);
    EXPECT_GE(rep.id_from_mark, 2);
    // Nothing was rewritten, the store got its mirror, and a new id follows the old ones.
    EXPECT_EQ(read_file(dir.path + "/store.log"), before);
    EXPECT_TRUE(s.log().has_mirror());
    EXPECT_EQ(read_file(dir.path + "/store.log.mirror"), before);
    auto next = s.reserve_model_id();
    ASSERT_TRUE(next.has_value());
    EXPECT_EQ(*next, rep.id_from_mark + 1);
}

TEST(Store, AppendCommitAndReload)
{
    TempDir dir;
    {
        DemoStore s;
        DemoStore::OpenReport rep;
        ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
        EXPECT_EQ(rep.demos, 0u);
        for (int64_t id = 1; id <= 10; ++id) EXPECT_EQ(stage(s, id), StageResult::kStaged);
        // Nothing is visible before the commit.
        EXPECT_EQ(s.demos().size(), 0u);
        auto n = s.commit();
        ASSERT_TRUE(n.has_value());
        EXPECT_EQ(*n, 10u);
        EXPECT_EQ(s.demos().size(), 10u);
        auto mb = encode_model(4, memtirl::learned_model_t::STATUS_OK);
        ASSERT_TRUE(s.append_model(mb.data(), mb.size(), 4, true).is_ok());
        auto fb = encode_model(5, memtirl::learned_model_t::STATUS_CANCELLED);
        ASSERT_TRUE(s.append_model(fb.data(), fb.size(), 5, false).is_ok());
        EXPECT_EQ(stage(s, 11), StageResult::kStaged);
        ASSERT_TRUE(s.commit().has_value());
    }
    DemoStore s;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
    EXPECT_FALSE(rep.log.truncated);
    EXPECT_EQ(rep.demos, 11u);
    EXPECT_EQ(rep.models, 2u);
    ASSERT_EQ(s.demos().size(), 11u);
    for (size_t i = 0; i < 11; ++i) {
        EXPECT_EQ(s.demos()[i].id, int64_t(i + 1));
        auto m = random_demo(int64_t(i + 1), 50, (i + 1) * 31 + 1);
        for (size_t t = 0; t < 51; ++t) ASSERT_EQ(s.demos()[i].states[t], m.states[t]);
    }
    // The served model is the last successful one; ids continue after the highest.
    memtirl::learned_model_t last;
    ASSERT_GT(last.decode(s.last_model().data(), 0, int(s.last_model().size())), 0);
    EXPECT_EQ(last.model_id, 4);
    EXPECT_EQ(s.last_model_id(), 5);
}

TEST(Store, DuplicatesAreIgnoredInAndAcrossBatches)
{
    TempDir dir;
    DemoStore s;
    ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
    EXPECT_EQ(stage(s, 1), StageResult::kStaged);
    EXPECT_EQ(stage(s, 1), StageResult::kDuplicate); // same batch
    ASSERT_TRUE(s.commit().has_value());
    EXPECT_EQ(stage(s, 1), StageResult::kDuplicate); // already held
    EXPECT_EQ(stage(s, 2), StageResult::kStaged);
    ASSERT_TRUE(s.commit().has_value());
    EXPECT_EQ(s.demos().size(), 2u);
    DemoStore r;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(r.open(dir.path, 100, &rep).is_ok());
    EXPECT_EQ(rep.demos, 2u);
    EXPECT_EQ(rep.duplicates, 0u); // duplicates never reached the disk
}

TEST(Store, CapacityIsBounded)
{
    TempDir dir;
    DemoStore s;
    ASSERT_TRUE(s.open(dir.path, 3, nullptr).is_ok());
    EXPECT_EQ(stage(s, 1), StageResult::kStaged);
    EXPECT_EQ(stage(s, 2), StageResult::kStaged);
    ASSERT_TRUE(s.commit().has_value());
    EXPECT_EQ(stage(s, 3), StageResult::kStaged);
    EXPECT_EQ(stage(s, 4), StageResult::kFull);
    ASSERT_TRUE(s.commit().has_value());
    EXPECT_EQ(s.demos().size(), 3u);
}

TEST(Store, TornTailIsCutAtEveryPossibleLength)
{
    TempDir dir;
    const std::string log = dir.path + "/store.log";
    uint64_t good = 0, full = 0;
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
        for (int64_t id = 1; id <= 3; ++id) stage(s, id);
        ASSERT_TRUE(s.commit().has_value());
        good = file_size(log);
        stage(s, 4);
        ASSERT_TRUE(s.commit().has_value());
        full = file_size(log);
    }
    const auto bytes = read_file(log);
    ASSERT_EQ(bytes.size(), full);
    // Every prefix that ends inside the last record is a torn write.
    for (uint64_t cut = good + 1; cut < full; ++cut) {
        drop_mirror(log); // the damage path: no second copy
        write_file(log, std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(cut)));
        DemoStore s;
        DemoStore::OpenReport rep;
        ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
        EXPECT_TRUE(rep.log.truncated) << cut;
        EXPECT_FALSE(rep.log.problem.empty());
        EXPECT_EQ(rep.log.cut_bytes, cut - good);
        EXPECT_EQ(s.demos().size(), 3u) << cut;
        EXPECT_EQ(file_size(log), good) << "the tail must be cut off on disk";
        // The repaired store accepts appends again.
        EXPECT_EQ(stage(s, 4), StageResult::kStaged);
        ASSERT_TRUE(s.commit().has_value());
        EXPECT_EQ(file_size(log), full);
        EXPECT_EQ(read_file(log), bytes);
    }
}

TEST(Store, CorruptionInTheMiddleLosesOnlyTheDamagedRecordAndDegrades)
{
    TempDir dir;
    const std::string log = dir.path + "/store.log";
    uint64_t after_two = 0;
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
        stage(s, 1);
        stage(s, 2);
        ASSERT_TRUE(s.commit().has_value());
        after_two = file_size(log);
        stage(s, 3);
        stage(s, 4);
        ASSERT_TRUE(s.commit().has_value());
        EXPECT_FALSE(s.degraded());
    }
    auto bytes = read_file(log);
    bytes[after_two + kRecordHeaderBytes + 40] ^= 0x01; // one bit in record 3's payload
    drop_mirror(log); // the damage path: no second copy
    write_file(log, bytes);
    {
        DemoStore s;
        DemoStore::OpenReport rep;
        ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
        EXPECT_FALSE(rep.log.truncated);
        ASSERT_EQ(rep.log.damaged.size(), 1u);
        EXPECT_EQ(rep.log.damaged[0].offset, after_two);
        EXPECT_EQ(rep.log.lost_records, 1u);
        EXPECT_NE(rep.log.damage_problem.find("CRC"), std::string::npos) << rep.log.damage_problem;
        EXPECT_TRUE(rep.repaired);
        ASSERT_EQ(s.demos().size(), 3u);
        EXPECT_EQ(s.demos()[2].id, 4); // the record after the damage is read
        EXPECT_TRUE(s.degraded());
        EXPECT_EQ(s.lost_records(), 1u);
        EXPECT_EQ(s.damaged_bytes(), rep.log.damaged[0].length);
        // The damaged bytes are saved aside, after a header.
        ASSERT_FALSE(rep.damage_file.empty());
        const auto saved = read_file(rep.damage_file);
        ASSERT_EQ(saved.size(), 32u + 16u + rep.log.damaged[0].length);
        EXPECT_EQ(std::memcmp(saved.data(), kDamageMagic, 8), 0);
        EXPECT_TRUE(std::equal(saved.begin() + 48, saved.end(), bytes.begin() + long(after_two)));
        // The rewritten log has no damage and takes appends.
        EXPECT_EQ(file_size(log), bytes.size() - rep.log.damaged[0].length);
        EXPECT_EQ(stage(s, 5), StageResult::kStaged);
        ASSERT_TRUE(s.commit().has_value());
    }
    {
        DemoStore s;
        DemoStore::OpenReport rep;
        ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
        EXPECT_TRUE(rep.log.damaged.empty());
        EXPECT_FALSE(rep.log.truncated);
        EXPECT_EQ(s.demos().size(), 4u);
        // Still degraded (the loss is remembered) until the damage file is removed.
        EXPECT_TRUE(s.degraded());
        EXPECT_EQ(s.lost_records(), 1u);
        ASSERT_EQ(::unlink(rep.damage_file.empty() ? "" : rep.damage_file.c_str()), -1); // none new
    }
    // Removing the damage files clears the state.
    ASSERT_EQ(std::system(("rm -f '" + dir.path + "'/store.log.damaged-*").c_str()), 0);
    DemoStore s;
    ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
    EXPECT_FALSE(s.degraded());
    EXPECT_EQ(s.lost_records(), 0u);
}

TEST(Store, ACrashBetweenSavingTheDamageAndTheRewriteCountsItOnce)
{
    TempDir dir;
    const std::string log = dir.path + "/store.log";
    uint64_t after_two = 0;
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
        stage(s, 1);
        stage(s, 2);
        ASSERT_TRUE(s.commit().has_value());
        after_two = file_size(log);
        stage(s, 3);
        stage(s, 4);
        ASSERT_TRUE(s.commit().has_value());
    }
    auto bytes = read_file(log);
    bytes[after_two + kRecordHeaderBytes + 40] ^= 0x01;
    drop_mirror(log); // the damage path: no second copy
    write_file(log, bytes);
    std::string first_file;
    {
        DemoStore s;
        DemoStore::OpenReport rep;
        ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
        first_file = rep.damage_file;
        ASSERT_FALSE(first_file.empty());
    }
    drop_mirror(log); // the damage path: no second copy
    write_file(log, bytes); // as if the rename of the rewritten log never happened
    DemoStore s;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
    EXPECT_EQ(rep.damage_file, first_file);
    EXPECT_EQ(s.lost_records(), 1u);
    EXPECT_EQ(s.demos().size(), 3u);
    EXPECT_EQ(std::system(("test $(ls '" + dir.path + "' | grep -c damaged) -eq 1").c_str()), 0);
}

TEST(Store, ATailOfSeveralBadRecordsIsDamageNotATornAppend)
{
    TempDir dir;
    const std::string log = dir.path + "/store.log";
    std::vector<uint64_t> ends;
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
        for (int64_t id = 1; id <= 5; ++id) {
            stage(s, id);
            ASSERT_TRUE(s.commit().has_value());
            ends.push_back(file_size(log));
        }
    }
    auto bytes = read_file(log);
    bytes[ends[2]] ^= 0xFF;                          // record 4's magic
    bytes[ends[3] + kRecordHeaderBytes + 30] ^= 0x01; // record 5's payload
    drop_mirror(log); // the damage path: no second copy
    write_file(log, bytes);
    DemoStore s;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
    EXPECT_TRUE(rep.log.truncated);
    EXPECT_EQ(rep.log.tail_lost_records, 2u);
    EXPECT_EQ(rep.log.cut_records, 0u);
    EXPECT_TRUE(rep.log.tail_damage_saved);
    EXPECT_NE(rep.log.saved_tail.find("store.log.damaged-"), std::string::npos) << rep.log.saved_tail;
    EXPECT_EQ(s.demos().size(), 3u);
    EXPECT_EQ(file_size(log), ends[2]);
    EXPECT_TRUE(s.degraded());
    EXPECT_EQ(s.lost_records(), 2u);
    EXPECT_EQ(s.damaged_bytes(), bytes.size() - ends[2]);
    EXPECT_EQ(file_size(rep.log.saved_tail), 32u + 16u + (bytes.size() - ends[2]));
}

TEST(Store, AValidRecordOfUnknownTypeInTheMiddleIsOneLostRecord)
{
    TempDir dir;
    const std::string log = dir.path + "/store.log";
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
        stage(s, 1);
        ASSERT_TRUE(s.commit().has_value());
    }
    // A well-framed record of type 7 (a newer writer), then a good one.
    auto bytes = read_file(log);
    const uint8_t payload[5] = {1, 2, 3, 4, 5};
    uint8_t head[8] = {7, 0, 0, 0, 5, 0, 0, 0};
    const uint32_t crc = crc32(crc32(0, head, 8), payload, 5);
    const uint8_t rec[] = {0x4d, 0x52, 0x45, 0x43, 7, 0, 0, 0, 5, 0, 0, 0, uint8_t(crc), uint8_t(crc >> 8),
                           uint8_t(crc >> 16), uint8_t(crc >> 24), 1, 2, 3, 4, 5};
    bytes.insert(bytes.end(), rec, rec + sizeof rec);
    drop_mirror(log); // the damage path: no second copy
    write_file(log, bytes);
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
        stage(s, 2);
        ASSERT_TRUE(s.commit().has_value());
    }
    // Written as a tail it was cut; now put it in the middle.
    auto good = read_file(log);
    const size_t first_end = bytes.size() - sizeof rec;
    std::vector<uint8_t> mid(good.begin(), good.begin() + long(first_end));
    mid.insert(mid.end(), rec, rec + sizeof rec);
    mid.insert(mid.end(), good.begin() + long(first_end), good.end());
    drop_mirror(log); // the damage path: no second copy
    write_file(log, mid);
    DemoStore s;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
    ASSERT_EQ(rep.log.damaged.size(), 1u);
    EXPECT_EQ(rep.log.damaged[0].length, sizeof rec);
    EXPECT_EQ(rep.log.lost_records, 1u);
    EXPECT_EQ(s.demos().size(), 2u);
    EXPECT_EQ(read_file(log), good); // rewritten without it
}

namespace {

/** A store of demonstrations and models interleaved; returns every model id handed out. */
std::vector<int64_t> build_mixed_store(const std::string &dir, int rounds)
{
    std::vector<int64_t> ids;
    DemoStore s;
    EXPECT_TRUE(s.open(dir, 1000, nullptr).is_ok());
    int64_t demo = 1;
    for (int r = 0; r < rounds; ++r) {
        for (int k = 0; k < 5; ++k) stage(s, demo++, 10);
        EXPECT_TRUE(s.commit().has_value());
        auto id = s.reserve_model_id();
        EXPECT_TRUE(id.has_value());
        ids.push_back(*id);
        auto mb = encode_model(*id, memtirl::learned_model_t::STATUS_OK);
        EXPECT_TRUE(s.append_model(mb.data(), mb.size(), *id, true).is_ok());
    }
    return ids;
}

} // namespace

TEST(Store, ModelIdsAreNeverReusedAfterCorruptionOrTruncationAnywhere)
{
    TempDir dir;
    const auto ids = build_mixed_store(dir.path, 6);
    const int64_t highest = *std::max_element(ids.begin(), ids.end());
    const std::string log = dir.path + "/store.log";
    const auto bytes = read_file(log);
    const auto mark = read_file(dir.path + "/model-id");
    size_t cases = 0;
    // About 70 offsets spread over the whole file, each flipped and cut.
    const size_t stride = std::max<size_t>(1, bytes.size() / 70) | 1;
    for (size_t off = sizeof kStoreMagic; off < bytes.size(); off += stride) {
        for (int mode = 0; mode < 2; ++mode) {
            auto damaged = bytes;
            if (mode == 0) {
                for (size_t k = off; k < std::min(off + 4, damaged.size()); ++k) damaged[k] ^= 0xA5;
            } else {
                damaged.resize(off);
            }
            drop_mirror(log); // the damage path: no second copy
            write_file(log, damaged);
            write_file(dir.path + "/model-id", mark);
            ASSERT_EQ(std::system(("rm -f '" + dir.path + "'/store.log.*").c_str()), 0);
            DemoStore s;
            DemoStore::OpenReport rep;
            ASSERT_TRUE(s.open(dir.path, 1000, &rep).is_ok()) << off;
            EXPECT_GE(s.last_model_id(), highest) << "mode " << mode << " offset " << off;
            auto next = s.reserve_model_id();
            ASSERT_TRUE(next.has_value());
            EXPECT_GT(*next, highest);
            if (mode == 0) {
                // Flipping 4 bytes costs at most the two records they touch.
                EXPECT_GE(s.demos().size() + 2, 30u) << off;
                // Every record is read, counted lost, or counted in the cut tail (30 demonstrations,
                // 6 models); a flipped length byte that still looks plausible can add one.
                const size_t accounted = rep.log.records + rep.log.lost_records + rep.log.cut_records +
                                         rep.log.tail_lost_records;
                EXPECT_GE(accounted, 36u) << off;
                EXPECT_LE(accounted, 37u) << off;
            }
            ++cases;
        }
    }
    EXPECT_GT(cases, 100u);
}

TEST(Store, TheIdMarkAloneOrTheLogAloneIsEnough)
{
    TempDir dir;
    const auto ids = build_mixed_store(dir.path, 3);
    const std::string markp = dir.path + "/model-id";
    // The log alone: the mark is gone or spoilt.
    for (int variant = 0; variant < 2; ++variant) {
        if (variant == 0) ::unlink(markp.c_str());
        else write_file(markp, std::vector<uint8_t>(64, 0x11));
        DemoStore s;
        DemoStore::OpenReport rep;
        ASSERT_TRUE(s.open(dir.path, 1000, &rep).is_ok());
        EXPECT_EQ(rep.id_mark_damaged, variant == 1);
        EXPECT_EQ(s.last_model_id(), ids.back());
    }
    // The mark alone: ids handed out but never stored (a failed store) still count.
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 1000, nullptr).is_ok());
        ASSERT_TRUE(s.reserve_model_id().has_value());
        ASSERT_TRUE(s.reserve_model_id().has_value());
    }
    ASSERT_EQ(std::system(("rm -f '" + dir.path + "'/store.log '" + dir.path + "'/store.log.mirror").c_str()), 0);
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 1000, nullptr).is_ok());
        EXPECT_EQ(s.demos().size(), 0u);
        EXPECT_EQ(s.last_model_id(), ids.back() + 2);
    }
    // One spoilt slot: the other still holds the previous mark (one lower at most).
    auto m = read_file(markp);
    ASSERT_EQ(m.size(), 2 * IdMark::kSlotBytes);
    for (int slot = 0; slot < 2; ++slot) {
        auto spoilt = m;
        spoilt[slot * IdMark::kSlotBytes + 9] ^= 0xFF;
        write_file(markp, spoilt);
        IdMark mk;
        bool damaged = false;
        ASSERT_TRUE(mk.open(markp, &damaged).is_ok());
        EXPECT_TRUE(damaged);
        EXPECT_GE(mk.value(), ids.back() + 1);
    }
}

TEST(Store, QuotaAndSenderShare)
{
    TempDir dir;
    StoreLimits lim;
    lim.max_demos = 100;
    lim.max_per_sender = 3;
    lim.max_store_bytes = 0;
    DemoStore s;
    ASSERT_TRUE(s.open(dir.path, lim, nullptr).is_ok());
    DemoStore *into = &s;
    auto stage_from = [&](int64_t id, int64_t sender) {
        auto m = random_demo(id, 20, uint64_t(id));
        m.sender_id = sender;
        auto buf = encode(m);
        Demo d;
        EXPECT_EQ(parse_demonstration(buf.data(), buf.size(), &d, nullptr), Reject::kNone);
        EXPECT_EQ(d.sender, sender);
        return into->stage(std::move(d), buf.data(), buf.size());
    };
    for (int64_t id = 1; id <= 3; ++id) EXPECT_EQ(stage_from(id, 7), StageResult::kStaged);
    EXPECT_EQ(stage_from(4, 7), StageResult::kSenderFull); // pending ones count
    EXPECT_EQ(stage_from(5, 8), StageResult::kStaged);     // another sender is not locked out
    ASSERT_TRUE(s.commit().has_value());
    EXPECT_EQ(stage_from(6, 7), StageResult::kSenderFull);
    EXPECT_EQ(s.held_from(7), 3u);
    {
        // The share survives a restart.
        DemoStore r;
        ASSERT_TRUE(r.open(dir.path, lim, nullptr).is_ok());
        EXPECT_EQ(r.held_from(7), 3u);
        EXPECT_EQ(r.held_from(8), 1u);
    }
    // The byte quota: nothing beyond it, whoever sends.
    lim.max_per_sender = 0;
    lim.max_store_bytes = file_size(dir.path + "/store.log") + 100;
    DemoStore q;
    ASSERT_TRUE(q.open(dir.path, lim, nullptr).is_ok());
    into = &q;
    EXPECT_EQ(stage_from(10, 9), StageResult::kQuota);
    EXPECT_EQ(q.demos().size(), 4u);
}

TEST(Store, AFailedWriteAcceptsNothingAndAModelIsNotStoredButItsIdIsRetired)
{
    TempDir dir;
    const std::string log = dir.path + "/store.log";
    DemoStore s;
    ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
    stage(s, 1);
    ASSERT_TRUE(s.commit().has_value());
    const uint64_t before = file_size(log);
    // RLIMIT_FSIZE makes writes past it fail (EFBIG), as a full disk would.
    struct rlimit old;
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
    auto old_handler = signal(SIGXFSZ, SIG_IGN);
    struct rlimit lim = old;
    lim.rlim_cur = before + 40;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &lim), 0);
    EXPECT_EQ(stage(s, 2), StageResult::kStaged);
    auto c = s.commit();
    EXPECT_FALSE(c.has_value());
    EXPECT_EQ(s.demos().size(), 1u);
    EXPECT_EQ(file_size(log), before) << "a failed commit must leave the log as it was";
    auto id = s.reserve_model_id(); // in place: works on a full disk
    ASSERT_TRUE(id.has_value());
    auto mb = encode_model(*id, memtirl::learned_model_t::STATUS_OK);
    EXPECT_FALSE(s.append_model(mb.data(), mb.size(), *id, true).is_ok());
    EXPECT_TRUE(s.last_model().empty());
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &old), 0);
    signal(SIGXFSZ, old_handler);
    EXPECT_EQ(file_size(log), before);
    // Space again: a retry succeeds; the id of the model that was not stored is not handed out again.
    EXPECT_EQ(stage(s, 2), StageResult::kStaged);
    ASSERT_TRUE(s.commit().has_value());
    DemoStore r;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(r.open(dir.path, 100, &rep).is_ok());
    EXPECT_FALSE(rep.log.truncated);
    EXPECT_EQ(r.demos().size(), 2u);
    EXPECT_EQ(r.last_model_id(), *id);
    auto next = r.reserve_model_id();
    ASSERT_TRUE(next.has_value());
    EXPECT_EQ(*next, *id + 1);
}

TEST(Store, GarbageAfterTheLastRecordAndBadLengthsAreCut)
{
    TempDir dir;
    const std::string log = dir.path + "/store.log";
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
        stage(s, 1);
        ASSERT_TRUE(s.commit().has_value());
    }
    const auto good = read_file(log);
    for (int variant = 0; variant < 3; ++variant) {
        auto bytes = good;
        std::vector<uint8_t> tail(kRecordHeaderBytes, 0);
        if (variant == 0) tail.assign(40, 0xAB);              // random bytes
        if (variant == 1) tail.assign(kRecordHeaderBytes, 0); // zeros (a preallocated block)
        if (variant == 2) {                                    // a valid magic with a huge length
            tail = {0x4d, 0x52, 0x45, 0x43, 1, 0, 0, 0, 0xff, 0xff, 0xff, 0x7f, 0, 0, 0, 0};
        }
        bytes.insert(bytes.end(), tail.begin(), tail.end());
        drop_mirror(log); // the damage path: no second copy
        write_file(log, bytes);
        DemoStore s;
        DemoStore::OpenReport rep;
        ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
        EXPECT_TRUE(rep.log.truncated) << variant;
        EXPECT_EQ(s.demos().size(), 1u);
        EXPECT_EQ(read_file(log), good);
    }
}

TEST(Store, RefusesAFileThatIsNotAStore)
{
    TempDir dir;
    write_file(dir.path + "/store.log", std::vector<uint8_t>{'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r'});
    DemoStore s;
    EXPECT_FALSE(s.open(dir.path, 100, nullptr).is_ok());
    // ... and leaves it alone.
    EXPECT_EQ(file_size(dir.path + "/store.log"), 9u);
}

TEST(Store, TornCreationIsRepaired)
{
    TempDir dir;
    write_file(dir.path + "/store.log", std::vector<uint8_t>{'M', 'T', 'I'});
    DemoStore s;
    ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
    EXPECT_EQ(file_size(dir.path + "/store.log"), sizeof kStoreMagic);
}

TEST(Store, MemoryOnlyModeKeepsNothingOnDisk)
{
    DemoStore s;
    ASSERT_TRUE(s.open("", 10, nullptr).is_ok());
    EXPECT_EQ(stage(s, 1), StageResult::kStaged);
    ASSERT_TRUE(s.commit().has_value());
    EXPECT_EQ(s.demos().size(), 1u);
    EXPECT_FALSE(s.log().is_open());
}

TEST(Store, CompactsManyModelsAndKeepsEverythingThatMatters)
{
    TempDir dir;
    const std::string log = dir.path + "/store.log";
    const size_t models = kCompactModels + 4;
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
        for (int64_t id = 1; id <= 30; ++id) stage(s, id);
        ASSERT_TRUE(s.commit().has_value());
        for (size_t k = 1; k <= models; ++k) {
            // The highest id is a cancelled run; the last successful one comes before it.
            const bool ok = k < models;
            auto mb = encode_model(int64_t(k), ok ? memtirl::learned_model_t::STATUS_OK
                                                  : memtirl::learned_model_t::STATUS_CANCELLED);
            ASSERT_TRUE(s.append_model(mb.data(), mb.size(), int64_t(k), ok).is_ok());
            stage(s, 100 + int64_t(k)); // demonstrations keep arriving between runs
            ASSERT_TRUE(s.commit().has_value());
        }
    }
    const uint64_t before = file_size(log);
    DemoStore s;
    DemoStore::OpenReport rep;
    ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
    EXPECT_TRUE(rep.compacted);
    EXPECT_EQ(rep.bytes_before_compaction, before);
    EXPECT_LT(file_size(log), before);
    EXPECT_EQ(file_size(log), rep.bytes_after_compaction);
    EXPECT_EQ(s.demos().size(), 30u + models);
    EXPECT_EQ(s.last_model_id(), int64_t(models));
    memtirl::learned_model_t last;
    ASSERT_GT(last.decode(s.last_model().data(), 0, int(s.last_model().size())), 0);
    EXPECT_EQ(last.model_id, int64_t(models) - 1);

    // The compacted file reloads to the same state, needs no further compaction,
    // and takes appends.
    const auto compacted = read_file(log);
    EXPECT_EQ(stage(s, 999), StageResult::kStaged);
    ASSERT_TRUE(s.commit().has_value());
    DemoStore r;
    DemoStore::OpenReport rep2;
    ASSERT_TRUE(r.open(dir.path, 100, &rep2).is_ok());
    EXPECT_FALSE(rep2.compacted);
    EXPECT_FALSE(rep2.log.truncated);
    EXPECT_EQ(rep2.models, 2u);
    EXPECT_EQ(r.demos().size(), 31u + models);
    EXPECT_EQ(r.last_model_id(), int64_t(models));
    for (size_t i = 0; i < s.demos().size(); ++i) EXPECT_EQ(r.demos()[i].id, s.demos()[i].id);
    const auto now = read_file(log);
    ASSERT_GT(now.size(), compacted.size());
    EXPECT_EQ(std::vector<uint8_t>(now.begin(), now.begin() + long(compacted.size())), compacted);
}

TEST(Store, StaleCompactionFileIsIgnored)
{
    TempDir dir;
    {
        DemoStore s;
        ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
        stage(s, 1);
        ASSERT_TRUE(s.commit().has_value());
    }
    write_file(dir.path + "/store.log.compact", std::vector<uint8_t>(100, 0x55));
    DemoStore s;
    ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
    EXPECT_EQ(s.demos().size(), 1u);
    EXPECT_EQ(file_size(dir.path + "/store.log.compact"), 0u); // removed
}

// Found by tests/fuzz/fuzz_store: a model record whose CRC is right but whose
// string length is hostile reached LCM's C++ decoder (which reads far past the
// buffer on 0x80000000 and throws on 0). The record must end the valid prefix.
TEST(Store, ModelRecordWithABadStringLengthIsCutNotDecoded)
{
    for (uint32_t bad : {0x80000000u, 0u, 0xFFFFFFFFu, 0x7FFFFFFFu}) {
        TempDir dir;
        {
            DemoStore s;
            ASSERT_TRUE(s.open(dir.path, 100, nullptr).is_ok());
            stage(s, 1);
            ASSERT_TRUE(s.commit().has_value());
            auto mb = encode_model(7, memtirl::learned_model_t::STATUS_OK);
            // method's int32 length follows the fingerprint and four int64s.
            for (int i = 0; i < 4; ++i) mb[40 + size_t(i)] = uint8_t(bad >> (24 - 8 * i));
            ASSERT_TRUE(s.append_model(mb.data(), mb.size(), 7, true).is_ok());
        }
        DemoStore s;
        DemoStore::OpenReport rep;
        ASSERT_TRUE(s.open(dir.path, 100, &rep).is_ok());
        EXPECT_TRUE(rep.log.truncated) << "length " << bad;
        EXPECT_EQ(rep.models, 0u);
        EXPECT_EQ(s.demos().size(), 1u);
        EXPECT_TRUE(s.last_model().empty());
    }
}
