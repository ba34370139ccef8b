/**
 * @file store.hpp
 * @brief The learner daemon's durable store: an append-only log of framed,
 *        checksummed records (docs/learner-daemon.md, "Store format").
 *
 * RecordLog is the byte-level log (framing, CRC32, group commit, torn-tail
 * repair). DemoStore sits on top: it keeps the accepted demonstrations in
 * memory (bounded), ignores duplicate ids, and remembers the last model.
 * Nothing here throws; every call that can fail returns a Status.
 */
#ifndef MEMTIRL_DAEMON_STORE_HPP
#define MEMTIRL_DAEMON_STORE_HPP

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <unordered_set>
#include <vector>

#include "memtirl/learner/status.hpp"

namespace memtirl::daemon {

using memtirl::learner::Expected;
using memtirl::learner::Status;

/** CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of @p n bytes, continuing @p crc. */
uint32_t crc32(uint32_t crc, const void *data, size_t n);

enum RecordType : uint32_t {
    kRecordDemonstration = 1, ///< payload: LCM encoding of memtirl.demonstration_t
    kRecordModel = 2,         ///< payload: LCM encoding of memtirl.learned_model_t
};

/** 8 bytes at the start of every store file. */
constexpr char kStoreMagic[8] = {'M', 'T', 'I', 'R', 'L', 'S', 'T', '1'};
/** Marks the start of every record (little-endian "MREC"). */
constexpr uint32_t kRecordMagic = 0x4345524du;
constexpr size_t kRecordHeaderBytes = 16;
/** Largest payload accepted; a bigger length field is treated as corruption. */
constexpr uint32_t kMaxRecordPayload = 4u << 20;

/** What opening a log found. */
struct LoadReport {
    size_t records = 0;        ///< valid records read
    bool truncated = false;    ///< a torn or corrupt tail was cut off
    uint64_t valid_bytes = 0;  ///< file size after repair
    uint64_t cut_bytes = 0;    ///< bytes removed from the tail
    std::string problem;       ///< what was wrong with the tail (empty if nothing)
    std::string saved_tail;    ///< where the cut bytes were saved for inspection (may be empty)
};

/**
 * Append-only record log in one file. Record layout (little-endian):
 * u32 magic "MREC", u32 type, u32 payload length, u32 CRC-32 over the type,
 * the length and the payload; then the payload.
 */
class RecordLog {
public:
    RecordLog() = default;
    ~RecordLog();
    RecordLog(const RecordLog &) = delete;
    RecordLog &operator=(const RecordLog &) = delete;
    RecordLog(RecordLog &&other) noexcept;
    RecordLog &operator=(RecordLog &&other) noexcept;

    using Visitor = std::function<bool(uint32_t type, const uint8_t *payload, uint32_t len)>;

    /**
     * Opens (creating it if absent) the log at @p path and feeds every valid
     * record to @p visit in order. The first record that is incomplete, has a
     * bad magic, an oversize length or a CRC mismatch, or that @p visit
     * refuses (returns false), ends the valid prefix: everything from there on
     * is copied to PATH.corrupt-<unix time> and cut off with ftruncate + fsync.
     * Fails only on I/O errors or when the file is not a store.
     */
    Status open(const std::string &path, const Visitor &visit, LoadReport *report);

    /** Queues a record for the next commit() (nothing is written yet). */
    Status stage(uint32_t type, const uint8_t *payload, size_t len);
    size_t staged_records() const { return staged_count_; }

    /**
     * Writes every staged record with one write and one fdatasync. On
     * failure the file is cut back to its previous size, the staged
     * records are dropped and the error is returned.
     */
    Status commit();

    /** Drops the staged records without writing them. */
    void discard_staged();

    uint64_t size() const { return size_; }
    const std::string &path() const { return path_; }
    bool is_open() const { return fd_ >= 0; }
    void close();

private:
    int fd_ = -1;
    std::string path_;
    uint64_t size_ = 0;
    std::vector<uint8_t> staged_;
    size_t staged_count_ = 0;
};

/** One accepted demonstration as the learner sees it. */
struct Demo {
    int64_t id = 0;
    std::vector<int16_t> states;  ///< steps + 1
    std::vector<int8_t> actions;  ///< steps
};

/** DemoStore::open compacts the log once it holds more model records than this. */
constexpr size_t kCompactModels = 16;

/** Outcome of DemoStore::stage(). */
enum class StageResult { kStaged, kDuplicate, kFull, kError };

/**
 * Demonstrations and models on top of a RecordLog, in directory DIR
 * (file DIR/store.log). Demonstrations are held in memory up to
 * max_demos; stage() + commit() is the group commit of the daemon.
 */
class DemoStore {
public:
    struct OpenReport {
        LoadReport log;
        size_t demos = 0;          ///< demonstrations reloaded
        size_t models = 0;         ///< model records seen
        size_t duplicates = 0;     ///< duplicate demonstration records skipped
        size_t over_capacity = 0;  ///< demonstrations beyond max_demos skipped
        bool compacted = false;    ///< the log was rewritten (more than kCompactModels models)
        uint64_t bytes_before_compaction = 0;
        uint64_t bytes_after_compaction = 0;
    };

    /** Opens or creates DIR (one level of mkdir) and reloads it; compacts the
     *  log (temp file, fsync, rename, fsync of DIR) when it holds more than
     *  kCompactModels models. An empty @p dir keeps everything in memory only
     *  (no file, nothing survives). */
    Status open(const std::string &dir, size_t max_demos, OpenReport *report);

    /**
     * Validates nothing (the caller has); checks the id against the held and
     * staged ids and the capacity, encodes @p encoded (the LCM encoding of the
     * demonstration) into the pending batch. Not accepted until commit().
     */
    StageResult stage(Demo demo, const uint8_t *encoded, size_t len);

    /** Flushes the pending batch (one fdatasync) and, only then, makes its
     *  demonstrations visible in demos(). Returns how many became accepted. */
    Expected<size_t> commit();
    size_t pending() const { return pending_.size(); }

    /** Appends one model record (LCM encoding of learned_model_t) and syncs;
     *  @p ok says whether it is a successful model (the one to serve). */
    Status append_model(const uint8_t *encoded, size_t len, int64_t model_id, bool ok);

    const std::vector<Demo> &demos() const { return demos_; }
    bool contains(int64_t id) const { return ids_.count(id) != 0; }
    size_t max_demos() const { return max_demos_; }
    /** LCM encoding of the last successful model, empty if none. */
    const std::vector<uint8_t> &last_model() const { return last_model_; }
    /** Highest model_id stored (any status), 0 if none. */
    int64_t last_model_id() const { return last_model_id_; }
    const RecordLog &log() const { return log_; }

private:
    RecordLog log_;
    size_t max_demos_ = 0;
    std::vector<Demo> demos_;
    std::unordered_set<int64_t> ids_;
    std::vector<Demo> pending_;
    std::unordered_set<int64_t> pending_ids_;
    std::vector<uint8_t> last_model_;
    int64_t last_model_id_ = 0;
};

} // namespace memtirl::daemon
#endif
