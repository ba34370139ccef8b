/**
 * @file store.hpp
 * @brief The learner daemon's durable store: an append-only log of framed,
 *        checksummed records (docs/learner-daemon.md, "Store format").
 *
 * RecordLog is the byte-level log (framing, CRC32, group commit, torn-tail
 * repair, resync past damage). IdMark is the model-id high-water mark kept
 * beside it. DemoStore sits on top: it keeps the accepted demonstrations in
 * memory (bounded), ignores duplicate ids, enforces the quota and the
 * per-sender share, saves damage aside and rewrites the log without it,
 * hands out model ids, and remembers the last model.
 * Nothing here throws; every call that can fail returns a Status.
 */
#ifndef MEMTIRL_DAEMON_STORE_HPP
#define MEMTIRL_DAEMON_STORE_HPP

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "memtirl/learner/status.hpp"

namespace memtirl::learner {
struct TabularMdp;
}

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

/** A byte range of the store file. */
struct Span {
    uint64_t offset = 0;
    uint64_t length = 0;
};

/** What opening a log found. */
struct LoadReport {
    size_t records = 0;        ///< valid records read
    bool truncated = false;    ///< a torn or corrupt tail was cut off
    uint64_t valid_bytes = 0;  ///< end of the last valid record (file size after repair)
    uint64_t cut_bytes = 0;    ///< bytes removed from the tail
    size_t cut_records = 0;    ///< records in a torn tail (0 or 1: what an interrupted append leaves)
    /** Records lost in a cut tail that held more than one record: not a torn
     *  append but damage (saved to a damage file, the store degraded). */
    size_t tail_lost_records = 0;
    bool tail_damage_saved = false; ///< that tail is in the damage file @ref saved_tail
    std::string problem;       ///< what was wrong with the tail (empty if nothing)
    std::string saved_tail;    ///< where the cut bytes were saved (PATH.corrupt-* or a damage file; may be empty)
    /** Damaged regions followed by valid records (never the tail). The
     *  records in them are lost; the valid records after them were read. */
    std::vector<Span> damaged;
    size_t lost_records = 0;   ///< records lost in @ref damaged (record magics found there, at least 1 per region)
    std::string damage_problem; ///< what was wrong with the first damaged region
    /** Records damaged in the log but intact in its mirror
     *  (PATH.mirror), restored in place before anything else was read. */
    size_t mirror_repaired = 0;
    uint64_t mirror_first_repair = 0; ///< offset of the first of them
    size_t mirror_fixed = 0;          ///< records of the mirror rewritten from the log
    /** Why the log has no mirror from now on (empty when it has one). */
    std::string mirror_problem;
};

/**
 * Append-only record log in one file. Record layout (little-endian):
 * u32 magic "MREC", u32 type, u32 payload length, u32 CRC-32 over the type,
 * the length and the payload; then the payload.
 *
 * Every commit writes the same bytes to a second file, PATH.mirror, at the
 * same offset, and syncs both before it returns: an acknowledged record has
 * two copies, so damage to any one region of either file loses nothing
 * (open() restores each record from whichever copy is intact).
 */
class RecordLog {
public:
    RecordLog() = default;
    ~RecordLog();
    RecordLog(const RecordLog &) = delete;
    RecordLog &operator=(const RecordLog &) = delete;
    RecordLog(RecordLog &&other) noexcept;
    RecordLog &operator=(RecordLog &&other) noexcept;

    /** Gets every valid record in file order with its offset (of the header). */
    using Visitor = std::function<bool(uint32_t type, const uint8_t *payload, uint32_t len, uint64_t offset)>;

    /**
     * Opens (creating it if absent) the log at @p path and feeds every valid
     * record to @p visit in order. A record that is incomplete, has a bad
     * magic, an oversize length or a CRC mismatch, or that @p visit refuses
     * (returns false), starts a damaged region, which ends at the next
     * offset where a complete record with a valid CRC starts (a resync
     * scan). A damaged region with valid records after it is reported in
     * LoadReport::damaged and left in the file (the caller rewrites the
     * store without it); a damaged region that reaches the end of the file
     * is cut off with ftruncate + fsync: when it holds one record it is the
     * torn tail of an interrupted append, copied to PATH.corrupt-<unix time>;
     * when it holds more it is damage, saved to DIR/store.log.damaged-*.
     * Before all that, the records are compared with the mirror's, and each
     * one valid in only one of the two files is copied into the other; at
     * the end the mirror is made equal to the log (created if absent).
     * Fails only on I/O errors or when the file is not a store.
     */
    Status open(const std::string &path, const Visitor &visit, LoadReport *report);

    /** Queues a record for the next commit() (nothing is written yet). */
    Status stage(uint32_t type, const uint8_t *payload, size_t len);
    size_t staged_records() const { return staged_count_; }
    size_t staged_bytes() const { return staged_.size(); }

    /**
     * Writes every staged record with one write and one fdatasync. On
     * failure the file is cut back to its previous size, the staged
     * records are dropped and the error is returned.
     */
    Status commit();

    /** Drops the staged records without writing them. */
    void discard_staged();

    /** Copies @p spans of this file, in order, into @p fd (bounded buffer). */
    Status copy_spans(const std::vector<Span> &spans, int fd, const std::string &dest) const;

    uint64_t size() const { return size_; }
    const std::string &path() const { return path_; }
    /** The open file, for copying damaged regions out before a rewrite. */
    int fd_for_damage() const { return fd_; }
    bool is_open() const { return fd_ >= 0; }
    /** False when the mirror could not be created or written (one copy only). */
    bool has_mirror() const { return mirror_fd_ >= 0; }
    void close();

private:
    int fd_ = -1;
    int mirror_fd_ = -1;
    std::string path_;
    uint64_t size_ = 0;
    std::vector<uint8_t> staged_;
    size_t staged_count_ = 0;
};

/**
 * The model-id high-water mark, DIR/model-id: the highest model_id ever
 * handed out, kept apart from the log so that no damage to the log can
 * make an id come back. Two 32-byte slots (magic, id, generation, CRC)
 * written alternately in place with pwrite + fdatasync: a torn write can
 * spoil only the slot being written, and the other keeps the previous
 * value. In-place writes need no new disk block, so they work on a full
 * disk. Reading takes the highest id of the valid slots.
 */
class IdMark {
public:
    IdMark() = default;
    ~IdMark();
    IdMark(const IdMark &) = delete;
    IdMark &operator=(const IdMark &) = delete;

    /** Opens or creates @p path. @p damaged is set when the file exists but
     *  has no valid slot or one bad slot (reported, not fatal: the log is the
     *  other source of the id). */
    Status open(const std::string &path, bool *damaged);
    /** Highest id recorded (0 if none). */
    int64_t value() const { return value_; }
    /** Records @p id durably (no-op when it is not higher than value()). */
    Status advance(int64_t id);
    bool is_open() const { return fd_ >= 0; }
    void close();

    static constexpr size_t kSlotBytes = 32;

private:
    int fd_ = -1;
    std::string path_;
    int64_t value_ = 0;
    uint64_t generation_ = 0;
};

/** One accepted demonstration as the learner sees it. */
struct Demo {
    int64_t id = 0;
    int64_t sender = 0;           ///< demonstration_t.sender_id (or the authenticated sender)
    std::vector<int16_t> states;  ///< steps + 1
    std::vector<int8_t> actions;  ///< steps
};

/** DemoStore::open compacts the log once it holds more model records than this. */
constexpr size_t kCompactModels = 16;

/** Outcome of DemoStore::stage(). */
enum class StageResult {
    kStaged,
    kDuplicate,
    kFull,        ///< max_demos held
    kQuota,       ///< the store file would exceed max_store_bytes
    kSenderFull,  ///< this sender holds max_per_sender demonstrations
    kError,
};

/** Limits of a DemoStore (docs/learner-daemon.md, "Quota"). */
struct StoreLimits {
    /** The MDP stored demonstrations are checked against on reopening (null:
     *  the onion MDP); memtirl-learner --mdp. */
    const learner::TabularMdp *mdp = nullptr;
    size_t max_demos = 20000;
    uint64_t max_store_bytes = 256ull << 20; ///< demonstrations are refused beyond this file size; 0 = none
    size_t max_per_sender = 0;               ///< demonstrations held per sender at most; 0 = no share
};

/**
 * Demonstrations and models on top of a RecordLog, in directory DIR
 * (files DIR/store.log and DIR/model-id). Demonstrations are held in
 * memory up to max_demos; stage() + commit() is the group commit of the
 * daemon.
 */
class DemoStore {
public:
    struct OpenReport {
        LoadReport log;
        size_t demos = 0;          ///< demonstrations reloaded
        size_t models = 0;         ///< model records seen
        /// Model records of an earlier learned_model_t (another fingerprint):
        /// intact (their CRC holds) but no longer decodable, so not served and
        /// not damage; their ids stay reserved by DIR/model-id.
        size_t superseded_models = 0;
        size_t duplicates = 0;     ///< duplicate demonstration records skipped
        size_t over_capacity = 0;  ///< demonstrations beyond max_demos skipped (kept on disk)
        bool compacted = false;    ///< the log was rewritten (more than kCompactModels models)
        bool repaired = false;     ///< the log was rewritten without its damaged regions
        uint64_t bytes_before_compaction = 0;
        uint64_t bytes_after_compaction = 0;
        std::string damage_file;   ///< where this start saved the damaged regions (empty if none)
        bool id_mark_damaged = false; ///< DIR/model-id had a bad slot
        int64_t id_from_mark = 0;  ///< highest id in DIR/model-id
        int64_t id_from_log = 0;   ///< highest id among the model records
        std::string rewrite_error; ///< a repair or compaction that could not be done (not fatal)
    };

    /** Opens or creates DIR (one level of mkdir) and reloads it. Damage in
     *  the middle of the log is saved to DIR/store.log.damaged-<unix time>
     *  and the log is rewritten without it (temp file, fsync, rename, fsync
     *  of DIR); the same rewrite compacts a log of more than kCompactModels
     *  models. An empty @p dir keeps everything in memory only. */
    Status open(const std::string &dir, const StoreLimits &limits, OpenReport *report);
    Status open(const std::string &dir, size_t max_demos, OpenReport *report)
    {
        StoreLimits l;
        l.max_demos = max_demos;
        return open(dir, l, report);
    }

    /**
     * Validates nothing (the caller has); checks the id against the held and
     * staged ids, the capacity, the file quota and the sender's share, and
     * frames @p encoded (the LCM encoding of the demonstration) into the
     * pending batch. Not accepted until commit().
     */
    StageResult stage(Demo demo, const uint8_t *encoded, size_t len);

    /** Flushes the pending batch (one fdatasync) and, only then, makes its
     *  demonstrations visible in demos(). Returns how many became accepted. */
    Expected<size_t> commit();
    size_t pending() const { return pending_.size(); }

    /** Hands out the next model id: records it in DIR/model-id (fdatasync)
     *  before returning it, so it is never handed out again, whatever
     *  happens to the log. Fails (and hands out nothing) if that write fails. */
    Expected<int64_t> reserve_model_id();

    /** Appends one model record (LCM encoding of learned_model_t) and syncs;
     *  @p ok says whether it is a successful model (the one to serve). */
    Status append_model(const uint8_t *encoded, size_t len, int64_t model_id, bool ok);

    const std::vector<Demo> &demos() const { return demos_; }
    bool contains(int64_t id) const { return ids_.count(id) != 0; }
    size_t max_demos() const { return limits_.max_demos; }
    const StoreLimits &limits() const { return limits_; }
    /** Demonstrations held from @p sender. */
    size_t held_from(int64_t sender) const;
    /** LCM encoding of the last successful model, empty if none. */
    const std::vector<uint8_t> &last_model() const { return last_model_; }
    /** Highest model_id handed out or stored (any status, every source), 0 if none. */
    int64_t last_model_id() const { return last_model_id_; }
    const RecordLog &log() const { return log_; }
    bool persistent() const { return log_.is_open(); }

    /** Records lost to damage and bytes saved aside, over every
     *  DIR/store.log.damaged-* file (so the count survives restarts until an
     *  operator removes the files). */
    uint64_t lost_records() const { return lost_records_; }
    uint64_t damaged_bytes() const { return damaged_bytes_; }
    bool degraded() const { return damage_files_ > 0; }

private:
    Status rewrite(const std::string &path, const std::vector<Span> &keep, OpenReport *rep);
    void scan_damage_files(const std::string &dir);

    RecordLog log_;
    IdMark mark_;
    StoreLimits limits_;
    std::vector<Demo> demos_;
    std::unordered_set<int64_t> ids_;
    std::unordered_map<int64_t, size_t> per_sender_;
    std::vector<Demo> pending_;
    std::unordered_set<int64_t> pending_ids_;
    std::vector<uint8_t> last_model_;
    int64_t last_model_id_ = 0;
    uint64_t lost_records_ = 0;
    uint64_t damaged_bytes_ = 0;
    size_t damage_files_ = 0;
};

/** Magic at the start of a DIR/store.log.damaged-* file (format in docs). */
constexpr char kDamageMagic[8] = {'M', 'T', 'I', 'R', 'L', 'D', 'M', '1'};

} // namespace memtirl::daemon
#endif
