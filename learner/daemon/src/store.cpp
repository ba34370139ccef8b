#include "memtirl/daemon/store.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <set>

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include "memtirl/daemon/validate.hpp"
#include "memtirl/learned_model_t.hpp"
#include "memtirl/learner/model_file.hpp"
#include "store_mirror.hpp"

namespace memtirl::daemon {

namespace {

void put32(uint8_t *p, uint32_t v)
{
    p[0] = uint8_t(v);
    p[1] = uint8_t(v >> 8);
    p[2] = uint8_t(v >> 16);
    p[3] = uint8_t(v >> 24);
}
uint32_t get32(const uint8_t *p)
{
    return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}

Status io_error(const std::string &what, const std::string &path)
{
    return Status::error(memtirl::learner::ErrorCode::kIo,
                         what + " " + path + ": " + std::strerror(errno));
}

uint32_t record_crc(uint32_t type, uint32_t len, const uint8_t *payload)
{
    uint8_t head[8];
    put32(head, type);
    put32(head + 4, len);
    uint32_t c = crc32(0, head, sizeof head);
    return crc32(c, payload, len);
}

Status write_all(int fd, const uint8_t *p, size_t n, const std::string &path)
{
    while (n > 0) {
        ssize_t w = ::write(fd, p, n);
        if (w < 0) {
            if (errno == EINTR) continue;
            return io_error("write", path);
        }
        p += w;
        n -= size_t(w);
    }
    return Status::ok();
}

/** Appends one framed record (header + payload) to @p out. */
void frame_record(std::vector<uint8_t> &out, uint32_t type, const uint8_t *payload, size_t len)
{
    uint8_t h[kRecordHeaderBytes];
    put32(h, kRecordMagic);
    put32(h + 4, type);
    put32(h + 8, uint32_t(len));
    put32(h + 12, record_crc(type, uint32_t(len), payload));
    out.insert(out.end(), h, h + sizeof h);
    out.insert(out.end(), payload, payload + len);
}

void sync_dir_of(const std::string &path)
{
    const size_t slash = path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
    int dfd = ::open(dir.empty() ? "/" : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        fsync(dfd);
        ::close(dfd);
    }
}

/** Copies [from, to) of @p fd into a new file @p dest in bounded chunks. */
bool copy_range(int fd, uint64_t from, uint64_t to, const std::string &dest)
{
    int out = ::open(dest.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out < 0) return false;
    std::vector<uint8_t> buf(64 * 1024);
    bool ok = true;
    for (uint64_t pos = from; ok && pos < to;) {
        const size_t n = size_t(std::min<uint64_t>(buf.size(), to - pos));
        ok = mirror::read_at(fd, buf.data(), n, pos) && write_all(out, buf.data(), n, dest);
        pos += n;
    }
    ok = ok && fsync(out) == 0;
    ::close(out);
    return ok;
}

} // namespace

// zlib's CRC-32 is the one the store always used (the same polynomial,
// reflection and final XOR; store_test.cpp checks it against the old code and
// an old store), computed several bytes at a time instead of one.
uint32_t crc32(uint32_t crc, const void *data, size_t n)
{
    if (n == 0) return crc; // zlib wants a non-null pointer only when there are bytes
    return uint32_t(::crc32_z(crc, static_cast<const Bytef *>(data), z_size_t(n)));
}

RecordLog::~RecordLog() { close(); }

RecordLog::RecordLog(RecordLog &&o) noexcept
    : fd_(o.fd_), mirror_fd_(o.mirror_fd_), path_(std::move(o.path_)), size_(o.size_),
      staged_(std::move(o.staged_)), staged_count_(o.staged_count_)
{
    o.fd_ = -1;
    o.mirror_fd_ = -1;
    o.staged_count_ = 0;
}

RecordLog &RecordLog::operator=(RecordLog &&o) noexcept
{
    if (this != &o) {
        close();
        fd_ = o.fd_;
        mirror_fd_ = o.mirror_fd_;
        o.mirror_fd_ = -1;
        path_ = std::move(o.path_);
        size_ = o.size_;
        staged_ = std::move(o.staged_);
        staged_count_ = o.staged_count_;
        o.fd_ = -1;
        o.staged_count_ = 0;
    }
    return *this;
}

void RecordLog::close()
{
    if (fd_ >= 0) ::close(fd_);
    if (mirror_fd_ >= 0) ::close(mirror_fd_);
    fd_ = -1;
    mirror_fd_ = -1;
    staged_.clear();
    staged_count_ = 0;
}

namespace {

enum class Probe { kOk, kTornHeader, kBadMagic, kTooLong, kTornPayload, kBadCrc, kIoError };

/** Checks the record that would start at @p pos; on kOk fills type and payload. */
Probe probe_record(int fd, uint64_t pos, uint64_t file_size, uint32_t *type,
                   std::vector<uint8_t> &payload)
{
    const uint64_t left = file_size - pos;
    if (left < kRecordHeaderBytes) return Probe::kTornHeader;
    uint8_t h[kRecordHeaderBytes];
    if (!mirror::read_at(fd, h, sizeof h, pos)) return Probe::kIoError;
    const uint32_t magic = get32(h), t = get32(h + 4), len = get32(h + 8), crc = get32(h + 12);
    if (magic != kRecordMagic) return Probe::kBadMagic;
    if (len > kMaxRecordPayload) return Probe::kTooLong;
    if (left - kRecordHeaderBytes < len) return Probe::kTornPayload;
    payload.resize(len);
    if (len > 0 && !mirror::read_at(fd, payload.data(), len, pos + kRecordHeaderBytes)) return Probe::kIoError;
    if (record_crc(t, len, payload.data()) != crc) return Probe::kBadCrc;
    *type = t;
    return Probe::kOk;
}

std::string describe(Probe p, int fd, uint64_t pos, uint64_t file_size)
{
    char why[192];
    const unsigned long long at = pos, left = file_size - pos;
    switch (p) {
    case Probe::kTornHeader:
        std::snprintf(why, sizeof why, "torn record header at offset %llu (%llu bytes)", at, left);
        break;
    case Probe::kBadMagic: std::snprintf(why, sizeof why, "bad record magic at offset %llu", at); break;
    case Probe::kTooLong: {
        uint8_t h[12] = {};
        mirror::read_at(fd, h, sizeof h, pos);
        std::snprintf(why, sizeof why, "record length %u at offset %llu exceeds %u", get32(h + 8), at,
                      kMaxRecordPayload);
        break;
    }
    case Probe::kTornPayload: {
        uint8_t h[12] = {};
        mirror::read_at(fd, h, sizeof h, pos);
        std::snprintf(why, sizeof why, "torn record at offset %llu: %llu of %u payload bytes", at,
                      left - kRecordHeaderBytes, get32(h + 8));
        break;
    }
    case Probe::kBadCrc: std::snprintf(why, sizeof why, "CRC mismatch in record at offset %llu", at); break;
    default: std::snprintf(why, sizeof why, "read error at offset %llu", at); break;
    }
    return why;
}

constexpr uint8_t kMagicBytes[4] = {0x4d, 0x52, 0x45, 0x43}; // kRecordMagic, little-endian

/** Offsets in [from, to) where the record magic's bytes occur, in order,
 *  reported to @p each until it returns false; chunked, bounded memory. */
template <class F>
bool scan_magic(int fd, uint64_t from, uint64_t to, F each)
{
    std::vector<uint8_t> buf(64 * 1024);
    uint64_t pos = from;
    while (pos + 4 <= to) {
        const size_t n = size_t(std::min<uint64_t>(buf.size(), to - pos));
        if (!mirror::read_at(fd, buf.data(), n, pos)) return false;
        for (size_t i = 0; i + 4 <= n; ++i)
            if (std::memcmp(buf.data() + i, kMagicBytes, 4) == 0 && !each(pos + i)) return true;
        if (n < 4) break;
        pos += n - 3; // keep 3 bytes of overlap so a magic across chunks is seen
    }
    return true;
}

/**
 * How many records a damaged region [start, end) held: its start, every
 * record magic in it, and every place a header there (magic and a
 * plausible length intact) says the next record begins. A damaged header
 * is found through the length of the one before it, so a 4-byte overwrite
 * across two records counts both.
 */
bool count_records(int fd, uint64_t start, uint64_t end, size_t *count)
{
    std::set<uint64_t> starts{start};
    if (!scan_magic(fd, start, end, [&](uint64_t at) {
            // Bounded: a region of garbage full of magics cannot grow this past the region's size / 4.
            starts.insert(at);
            return true;
        }))
        return false;
    for (auto it = starts.begin(); it != starts.end(); ++it) {
        uint8_t h[12];
        if (*it + sizeof h > end || !mirror::read_at(fd, h, sizeof h, *it)) continue;
        if (get32(h) != kRecordMagic || get32(h + 8) > kMaxRecordPayload) continue;
        const uint64_t next = *it + kRecordHeaderBytes + get32(h + 8);
        if (next < end) starts.insert(next); // greater than *it: visited later
    }
    *count = starts.size();
    return true;
}

constexpr size_t kDamageHeaderBytes = 8 + 8 + 8 + 8; // magic, lost records, regions, bytes

void put64(uint8_t *p, uint64_t v)
{
    put32(p, uint32_t(v));
    put32(p + 4, uint32_t(v >> 32));
}
uint64_t get64(const uint8_t *p) { return uint64_t(get32(p)) | (uint64_t(get32(p + 4)) << 32); }

const char kDamagePrefix[] = "store.log.damaged-";

std::string dir_of(const std::string &path)
{
    const size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
}

/** True if the damage file @p path holds exactly @p spans of @p fd (a save
 *  whose rewrite a crash interrupted: the same damage, not new damage). */
bool same_damage(const std::string &path, int fd, const std::vector<Span> &spans)
{
    int in = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (in < 0) return false;
    uint8_t h[kDamageHeaderBytes];
    bool same = mirror::read_at(in, h, sizeof h, 0) && std::memcmp(h, kDamageMagic, 8) == 0 &&
                get64(h + 16) == spans.size();
    uint64_t pos = kDamageHeaderBytes;
    std::vector<uint8_t> a(64 * 1024), b(64 * 1024);
    for (size_t i = 0; same && i < spans.size(); ++i) {
        uint8_t r[16];
        same = mirror::read_at(in, r, sizeof r, pos) && get64(r) == spans[i].offset && get64(r + 8) == spans[i].length;
        pos += sizeof r;
        for (uint64_t off = spans[i].offset, end = off + spans[i].length; same && off < end;) {
            const size_t n = size_t(std::min<uint64_t>(a.size(), end - off));
            same = mirror::read_at(in, a.data(), n, pos) && mirror::read_at(fd, b.data(), n, off) &&
                   std::memcmp(a.data(), b.data(), n) == 0;
            off += n;
            pos += n;
        }
    }
    struct stat sb;
    same = same && fstat(in, &sb) == 0 && uint64_t(sb.st_size) == pos;
    ::close(in);
    return same;
}

/**
 * Saves @p spans of @p fd to a new DIR/store.log.damaged-<unix time>[-k]
 * (format in docs/learner-daemon.md: header, then offset, length and bytes
 * per region), fsynced with its directory. On failure nothing is left. If a
 * file with exactly this content exists already (a crash came between the
 * save and the rewrite), that one is reused, so the damage is counted once.
 */
Status write_damage_file(int fd, const std::string &dir, const std::vector<Span> &spans, uint64_t lost,
                         std::string *written)
{
    if (DIR *d = opendir(dir.c_str())) {
        std::string found;
        while (struct dirent *e = readdir(d))
            if (std::strncmp(e->d_name, kDamagePrefix, sizeof kDamagePrefix - 1) == 0 &&
                same_damage(dir + "/" + e->d_name, fd, spans)) {
                found = dir + "/" + e->d_name;
                break;
            }
        closedir(d);
        if (!found.empty()) {
            *written = found;
            return Status::ok();
        }
    }
    char name[64];
    std::snprintf(name, sizeof name, "%s%lld", kDamagePrefix, static_cast<long long>(time(nullptr)));
    std::string dpath = dir + "/" + name;
    for (int k = 1; access(dpath.c_str(), F_OK) == 0; ++k) dpath = dir + "/" + name + "-" + std::to_string(k);
    uint64_t bytes = 0;
    for (const Span &sp : spans) bytes += sp.length;
    int out = ::open(dpath.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (out < 0) return io_error("open", dpath);
    uint8_t h[kDamageHeaderBytes];
    std::memcpy(h, kDamageMagic, 8);
    put64(h + 8, lost);
    put64(h + 16, spans.size());
    put64(h + 24, bytes);
    Status w = write_all(out, h, sizeof h, dpath);
    std::vector<uint8_t> buf(64 * 1024);
    for (size_t i = 0; w && i < spans.size(); ++i) {
        uint8_t r[16];
        put64(r, spans[i].offset);
        put64(r + 8, spans[i].length);
        w = write_all(out, r, sizeof r, dpath);
        for (uint64_t pos = spans[i].offset, end = pos + spans[i].length; w && pos < end;) {
            const size_t n = size_t(std::min<uint64_t>(buf.size(), end - pos));
            if (!mirror::read_at(fd, buf.data(), n, pos)) w = io_error("read for", dpath);
            else w = write_all(out, buf.data(), n, dpath);
            pos += n;
        }
    }
    if (w && fsync(out) != 0) w = io_error("fsync", dpath);
    ::close(out);
    if (!w) {
        ::unlink(dpath.c_str());
        return w;
    }
    sync_dir_of(dpath);
    *written = dpath;
    return Status::ok();
}

/** Cuts the damaged tail [start, file_size) off the log, saved aside first:
 *  one bad record is a torn append (PATH.corrupt-*), several are damage
 *  (a damage file). False on an I/O error of the cut itself. */
bool cut_tail(int fd, const std::string &path, uint64_t start, uint64_t file_size,
              const std::string &first_problem, LoadReport *rep)
{
    rep->truncated = true;
    rep->problem = first_problem;
    rep->cut_bytes = file_size - start;
    size_t n = 0;
    if (!count_records(fd, start, file_size, &n)) return false;
    if (n <= 1) {
        // One bad record: what an interrupted append leaves (its complete
        // records before it are valid), never acknowledged. Keep the cut
        // bytes for a human; failing to save them must not stop the repair.
        rep->cut_records = n;
        char suffix[48];
        std::snprintf(suffix, sizeof suffix, ".corrupt-%lld", static_cast<long long>(time(nullptr)));
        const std::string saved = path + suffix;
        if (copy_range(fd, start, file_size, saved)) rep->saved_tail = saved;
    } else {
        // Several records gone at the end cannot come from an interrupted
        // append: damage, saved and counted like damage in the middle.
        rep->tail_lost_records = n;
        Status w = write_damage_file(fd, dir_of(path), {Span{start, file_size - start}}, n, &rep->saved_tail);
        if (!w) rep->problem += " (the damaged tail could not be saved: " + w.message() + ")";
        rep->tail_damage_saved = bool(w);
    }
    return ftruncate(fd, off_t(start)) == 0 && fsync(fd) == 0;
}

} // namespace

Status RecordLog::open(const std::string &path, const Visitor &visit, LoadReport *report)
{
    close();
    LoadReport rep;
    int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return io_error("open", path);
    // The mirror first: whatever it restores is then read like any record.
    int mfd = ::open(mirror::path_of(path).c_str(), O_RDWR | O_CLOEXEC);
    auto fail = [&](Status st) {
        ::close(fd);
        if (mfd >= 0) ::close(mfd);
        return st;
    };
    mirror::Pass pass;
    if (mfd >= 0 && !mirror::reconcile(fd, mfd, &pass)) return fail(io_error("repairing from the mirror", path));
    rep.mirror_repaired = pass.log_repaired;
    rep.mirror_first_repair = pass.first_repair;
    rep.mirror_fixed = pass.mirror_fixed;
    auto attach_mirror = [&](uint64_t size) {
        std::string why;
        mirror_fd_ = mirror::attach(fd, path, size, mfd, pass.problem.empty() ? pass.verified_to : 0, &why);
        mfd = -1;
        rep.mirror_problem = pass.problem.empty() ? why : pass.problem + (why.empty() ? "" : "; " + why);
    };
    struct stat sb;
    if (fstat(fd, &sb) != 0) return fail(io_error("fstat", path));
    const uint64_t file_size = uint64_t(sb.st_size);
    uint8_t head[sizeof kStoreMagic] = {};
    const size_t head_n = size_t(std::min<uint64_t>(file_size, sizeof kStoreMagic));
    if (head_n > 0 && !mirror::read_at(fd, head, head_n, 0)) return fail(io_error("read", path));
    if (std::memcmp(head, kStoreMagic, head_n) != 0)
        return fail(Status::error(memtirl::learner::ErrorCode::kInvalidArgument, // data, not I/O: exit 65
                                  path + " is not a memtirl store (bad magic)"));
    if (file_size < sizeof kStoreMagic) {
        // Empty, or a crash while creating it left a prefix of the magic.
        if (ftruncate(fd, 0) != 0) return fail(io_error("ftruncate", path));
        Status st = write_all(fd, reinterpret_cast<const uint8_t *>(kStoreMagic), sizeof kStoreMagic, path);
        if (!st) return fail(st);
        if (fdatasync(fd) != 0) return fail(io_error("fdatasync", path));
        sync_dir_of(path); // the new file's directory entry must be durable too
        if (lseek(fd, off_t(sizeof kStoreMagic), SEEK_SET) < 0) return fail(io_error("lseek", path));
        fd_ = fd;
        path_ = path;
        size_ = sizeof kStoreMagic;
        rep.valid_bytes = size_;
        attach_mirror(size_);
        if (report) *report = rep;
        return Status::ok();
    }

    // One record at a time through a reused buffer: memory stays bounded by
    // the largest record, whatever the size of the file.
    uint64_t pos = sizeof kStoreMagic, valid = pos;
    std::vector<uint8_t> payload;
    bool in_damage = false;
    uint64_t damage_start = 0;
    std::string first_problem;
    auto close_damage = [&](uint64_t end) -> bool {
        size_t lost = 0;
        if (!count_records(fd, damage_start, end, &lost)) return false;
        rep.damaged.push_back(Span{damage_start, end - damage_start});
        rep.lost_records += lost;
        if (rep.damage_problem.empty()) rep.damage_problem = first_problem;
        in_damage = false;
        return true;
    };
    while (pos < file_size) {
        uint32_t type = 0;
        const Probe p = probe_record(fd, pos, file_size, &type, payload);
        if (p == Probe::kIoError) return fail(io_error("read", path));
        if (p == Probe::kOk) {
            const uint32_t len = uint32_t(payload.size());
            if (visit(type, payload.data(), len, pos)) {
                if (in_damage && !close_damage(pos)) return fail(io_error("read", path));
                ++rep.records;
                pos += kRecordHeaderBytes + len;
                valid = pos;
                continue;
            }
            // A valid CRC but content the reader refuses: its bounds are
            // known, so exactly this record is damaged.
            if (!in_damage) {
                char why[160];
                std::snprintf(why, sizeof why,
                              "record at offset %llu (type %u) has a valid CRC but unusable content",
                              (unsigned long long)pos, type);
                first_problem = why;
                damage_start = pos;
                in_damage = true;
            }
            pos += kRecordHeaderBytes + len;
            continue;
        }
        if (!in_damage) {
            first_problem = describe(p, fd, pos, file_size);
            damage_start = pos;
            in_damage = true;
        }
        // Resync: the next place where the record magic occurs is the next
        // candidate; a false one (the magic inside a payload) fails its CRC.
        uint64_t next = file_size;
        if (!scan_magic(fd, pos + 1, file_size, [&](uint64_t at) { next = at; return false; }))
            return fail(io_error("read", path));
        pos = next;
    }

    if (in_damage) {
        // No valid record follows: the tail is cut off.
        valid = damage_start;
        if (!cut_tail(fd, path, damage_start, file_size, first_problem, &rep))
            return fail(io_error("truncating the corrupt tail of", path));
    }
    if (lseek(fd, off_t(valid), SEEK_SET) < 0) return fail(io_error("lseek", path));
    fd_ = fd;
    path_ = path;
    size_ = valid;
    rep.valid_bytes = valid;
    attach_mirror(valid);
    if (report) *report = rep;
    return Status::ok();
}

Status RecordLog::copy_spans(const std::vector<Span> &spans, int out, const std::string &dest) const
{
    if (fd_ < 0) return Status::error(memtirl::learner::ErrorCode::kInternal, "store not open");
    std::vector<uint8_t> buf(64 * 1024);
    for (const Span &s : spans) {
        for (uint64_t pos = s.offset, end = s.offset + s.length; pos < end;) {
            const size_t n = size_t(std::min<uint64_t>(buf.size(), end - pos));
            if (!mirror::read_at(fd_, buf.data(), n, pos)) return io_error("read", path_);
            Status w = write_all(out, buf.data(), n, dest);
            if (!w) return w;
            pos += n;
        }
    }
    return Status::ok();
}

Status RecordLog::stage(uint32_t type, const uint8_t *payload, size_t len)
{
    if (fd_ < 0) return Status::error(memtirl::learner::ErrorCode::kInternal, "store not open");
    if (len > kMaxRecordPayload)
        return Status::invalid("record of " + std::to_string(len) + " bytes exceeds the maximum");
    frame_record(staged_, type, payload, len);
    ++staged_count_;
    return Status::ok();
}

void RecordLog::discard_staged()
{
    staged_.clear();
    staged_count_ = 0;
}

Status RecordLog::commit()
{
    if (staged_count_ == 0) return Status::ok();
    if (fd_ < 0) return Status::error(memtirl::learner::ErrorCode::kInternal, "store not open");
    const std::string mpath = mirror::path_of(path_);
    Status st = write_all(fd_, staged_.data(), staged_.size(), path_);
    if (st && mirror_fd_ >= 0 && !mirror::write_at(mirror_fd_, staged_.data(), staged_.size(), size_))
        st = io_error("write", mpath);
    if (st && fdatasync(fd_) != 0) st = io_error("fdatasync", path_);
    if (st && mirror_fd_ >= 0 && fdatasync(mirror_fd_) != 0) st = io_error("fdatasync", mpath);
    if (!st) {
        // Cut back so the log never holds records the caller thinks failed;
        // acknowledged means in both copies.
        if (ftruncate(fd_, off_t(size_)) == 0) fdatasync(fd_);
        if (mirror_fd_ >= 0 && ftruncate(mirror_fd_, off_t(size_)) == 0) fdatasync(mirror_fd_);
        lseek(fd_, off_t(size_), SEEK_SET);
        discard_staged();
        return st;
    }
    size_ += staged_.size();
    discard_staged();
    // Group commits of a busy daemon reuse the buffer; only a rare huge batch frees it.
    if (staged_.capacity() > (8u << 20)) std::vector<uint8_t>().swap(staged_);
    return Status::ok();
}

IdMark::~IdMark() { close(); }

void IdMark::close()
{
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
}

namespace {

constexpr char kIdMagic[8] = {'M', 'T', 'I', 'R', 'L', 'I', 'D', '1'};

void encode_slot(uint8_t *p, int64_t id, uint64_t gen)
{
    std::memset(p, 0, IdMark::kSlotBytes);
    std::memcpy(p, kIdMagic, 8);
    put32(p + 8, uint32_t(uint64_t(id)));
    put32(p + 12, uint32_t(uint64_t(id) >> 32));
    put32(p + 16, uint32_t(gen));
    put32(p + 20, uint32_t(gen >> 32));
    put32(p + 24, crc32(0, p, 24));
}

bool decode_slot(const uint8_t *p, int64_t *id, uint64_t *gen)
{
    if (std::memcmp(p, kIdMagic, 8) != 0 || get32(p + 24) != crc32(0, p, 24)) return false;
    *id = int64_t(uint64_t(get32(p + 8)) | (uint64_t(get32(p + 12)) << 32));
    *gen = uint64_t(get32(p + 16)) | (uint64_t(get32(p + 20)) << 32);
    return *id >= 0;
}

} // namespace

Status IdMark::open(const std::string &path, bool *damaged)
{
    close();
    if (damaged) *damaged = false;
    value_ = 0;
    generation_ = 0;
    int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return io_error("open", path);
    struct stat sb;
    if (fstat(fd, &sb) != 0) {
        Status st = io_error("fstat", path);
        ::close(fd);
        return st;
    }
    uint8_t buf[2 * kSlotBytes] = {};
    const size_t have = size_t(std::min<uint64_t>(uint64_t(sb.st_size), sizeof buf));
    if (have > 0 && !mirror::read_at(fd, buf, have, 0)) {
        Status st = io_error("read", path);
        ::close(fd);
        return st;
    }
    int valid = 0;
    for (int k = 0; k < 2; ++k) {
        int64_t id;
        uint64_t gen;
        if (size_t(k + 1) * kSlotBytes <= have && decode_slot(buf + k * kSlotBytes, &id, &gen)) {
            ++valid;
            value_ = std::max(value_, id);
            generation_ = std::max(generation_, gen);
        }
    }
    fd_ = fd;
    path_ = path;
    if (sb.st_size > 0 && valid < 2 && damaged) *damaged = true;
    if (valid == 2) return Status::ok();
    // New (or damaged): write both slots so that later in-place writes never
    // need a new block, and the file's directory entry.
    uint8_t fresh[2 * kSlotBytes];
    encode_slot(fresh, value_, generation_ + 1);
    encode_slot(fresh + kSlotBytes, value_, generation_ + 2);
    generation_ += 2;
    ssize_t w;
    do w = ::pwrite(fd_, fresh, sizeof fresh, 0);
    while (w < 0 && errno == EINTR);
    if (w != ssize_t(sizeof fresh) || fdatasync(fd_) != 0) {
        Status st = io_error("initialising", path);
        close();
        return st;
    }
    sync_dir_of(path);
    return Status::ok();
}

Status IdMark::advance(int64_t id)
{
    if (fd_ < 0) return Status::error(memtirl::learner::ErrorCode::kInternal, "id mark not open");
    if (id <= value_) return Status::ok();
    const uint64_t gen = generation_ + 1;
    uint8_t slot[kSlotBytes];
    encode_slot(slot, id, gen);
    // Alternate slots: a torn write spoils only this one; the other still
    // holds the previous mark.
    const off_t at = off_t((gen % 2) * kSlotBytes);
    ssize_t w;
    do w = ::pwrite(fd_, slot, sizeof slot, at);
    while (w < 0 && errno == EINTR);
    if (w != ssize_t(sizeof slot)) {
        if (w >= 0) errno = EIO;
        return io_error("write", path_);
    }
    if (fdatasync(fd_) != 0) return io_error("fdatasync", path_);
    value_ = id;
    generation_ = gen;
    return Status::ok();
}

namespace {


} // namespace

void DemoStore::scan_damage_files(const std::string &dir)
{
    lost_records_ = 0;
    damaged_bytes_ = 0;
    damage_files_ = 0;
    DIR *d = opendir(dir.c_str());
    if (!d) return;
    while (struct dirent *e = readdir(d)) {
        if (std::strncmp(e->d_name, kDamagePrefix, sizeof kDamagePrefix - 1) != 0) continue;
        ++damage_files_;
        const std::string p = dir + "/" + e->d_name;
        int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
        uint8_t h[kDamageHeaderBytes];
        if (fd >= 0 && mirror::read_at(fd, h, sizeof h, 0) && std::memcmp(h, kDamageMagic, 8) == 0) {
            lost_records_ += get64(h + 8);
            damaged_bytes_ += get64(h + 24);
        } else {
            lost_records_ += 1; // unreadable: at least something was lost
        }
        if (fd >= 0) ::close(fd);
    }
    closedir(d);
}

Status DemoStore::rewrite(const std::string &path, const std::vector<Span> &keep, OpenReport *rep)
{
    const std::string tmp = path + ".compact";
    int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return io_error("open", tmp);
    Status w = write_all(fd, reinterpret_cast<const uint8_t *>(kStoreMagic), sizeof kStoreMagic, tmp);
    if (w) w = log_.copy_spans(keep, fd, tmp);
    if (w && fsync(fd) != 0) w = io_error("fsync", tmp);
    ::close(fd);
    if (!w) {
        ::unlink(tmp.c_str());
        return w;
    }
    const uint64_t before = log_.size();
    log_.close();
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        Status st = io_error("rename", tmp);
        ::unlink(tmp.c_str());
        return st;
    }
    sync_dir_of(path);
    // The old mirror has the old layout: the open below copies the new log.
    ::unlink(mirror::path_of(path).c_str());
    LoadReport again;
    Status s = log_.open(path, [](uint32_t, const uint8_t *, uint32_t, uint64_t) { return true; }, &again);
    if (!s) return s;
    if (!again.mirror_problem.empty()) rep->log.mirror_problem = again.mirror_problem;
    rep->bytes_before_compaction = before;
    rep->bytes_after_compaction = log_.size();
    return Status::ok();
}

Status DemoStore::open(const std::string &dir, const StoreLimits &limits, OpenReport *report)
{
    log_.close();
    mark_.close();
    limits_ = limits;
    demos_.clear();
    ids_.clear();
    per_sender_.clear();
    pending_.clear();
    pending_ids_.clear();
    last_model_.clear();
    last_model_id_ = 0;
    lost_records_ = damaged_bytes_ = 0;
    damage_files_ = 0;
    if (dir.empty()) {
        if (report) *report = OpenReport{};
        return Status::ok();
    }
    if (mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) return io_error("mkdir", dir);
    struct stat st;
    if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
        errno = ENOTDIR;
        return io_error("store directory", dir);
    }
    const std::string path = dir + "/store.log";
    // A crash during a rewrite leaves the old log intact and a partial new one.
    ::unlink((path + ".compact").c_str());
    ::unlink((mirror::path_of(path) + ".tmp").c_str());
    OpenReport rep;
    Status s = mark_.open(dir + "/model-id", &rep.id_mark_damaged);
    if (!s) return s;
    rep.id_from_mark = mark_.value();

    // What a rewrite keeps: every demonstration record but duplicates (in
    // order, also those beyond max_demos), then the last successful model
    // and the model with the highest id.
    std::vector<Span> keep;
    Span served_model, max_id_model;
    int64_t log_max_id = 0;
    auto visit = [&](uint32_t type, const uint8_t *p, uint32_t len, uint64_t off) -> bool {
        const Span whole{off, kRecordHeaderBytes + uint64_t(len)};
        if (type == kRecordDemonstration) {
            Demo d;
            if (parse_demonstration(p, len, &d, nullptr, nullptr, limits_.mdp) != Reject::kNone) return false;
            if (ids_.count(d.id)) {
                ++rep.duplicates;
                return true;
            }
            keep.push_back(whole);
            if (demos_.size() >= limits_.max_demos) {
                ++rep.over_capacity;
                return true;
            }
            ids_.insert(d.id);
            ++per_sender_[d.sender];
            demos_.push_back(std::move(d));
            return true;
        }
        if (type == kRecordModel) {
            // A model written by a build with another learned_model_t (its
            // fields changed since): the CRC says the bytes are intact, so
            // this is an upgrade, not damage.
            if (len >= 8) {
                uint64_t fp = 0;
                for (int b = 0; b < 8; ++b) fp = fp << 8 | p[b];
                if (fp != uint64_t(memtirl::learned_model_t::getHash())) {
                    ++rep.superseded_models;
                    return true;
                }
            }
            // The CRC only proves the record is what was written; the
            // generated decoder must still never see a bad length.
            if (!memtirl::learner::check_model_encoding(p, len)) return false;
            memtirl::learned_model_t m;
            int used = -1;
            try {
                used = m.decode(p, 0, int(len));
            } catch (const std::exception &) {
                used = -1;
            }
            if (used < 0 || uint32_t(used) != len) return false;
            // Failed and cancelled runs are stored too (their ids must not be
            // reused) but only a successful model is served after a restart.
            if (m.status == memtirl::learned_model_t::STATUS_OK) {
                last_model_.assign(p, p + len);
                served_model = whole;
            }
            if (m.model_id >= log_max_id) {
                log_max_id = m.model_id;
                max_id_model = whole;
            }
            ++rep.models;
            return true;
        }
        return false; // an unknown type means a newer or broken writer: stop here
    };
    s = log_.open(path, visit, &rep.log);
    if (!s) return s;
    rep.demos = demos_.size();
    rep.id_from_log = log_max_id;

    // Damage in the middle: save the damaged bytes first, then rewrite the
    // log without them. If either fails (a full disk), the log stays as it
    // is, the same damage is found again next time, and nothing is lost
    // that is not already lost.
    bool rewrite_needed = rep.models > kCompactModels;
    std::string damage_tmp;
    if (!rep.log.damaged.empty()) {
        std::string dpath;
        Status w = write_damage_file(log_.fd_for_damage(), dir, rep.log.damaged, rep.log.lost_records, &dpath);
        if (w) {
            damage_tmp = dpath;
            rewrite_needed = true;
        } else {
            rep.rewrite_error = "saving the damaged regions: " + w.message();
            rewrite_needed = false; // never drop bytes that were not saved
        }
    }
    if (rewrite_needed) {
        // The served model is the last successful one in log order, so it
        // goes last: written after the highest-id model (which only carries
        // the id high-water mark when ids are out of order), it stays served.
        if (max_id_model.length && max_id_model.offset != served_model.offset) keep.push_back(max_id_model);
        if (served_model.length) keep.push_back(served_model);
        Status w = rewrite(path, keep, &rep);
        if (!log_.is_open()) return w; // the rename happened but the new log cannot be opened
        if (w) {
            rep.compacted = rep.models > kCompactModels;
            rep.repaired = !rep.log.damaged.empty();
            rep.damage_file = damage_tmp;
        } else {
            // The damage stays in the log (found again next time): do not count it twice.
            if (!damage_tmp.empty()) ::unlink(damage_tmp.c_str());
            rep.rewrite_error = "rewriting the store: " + w.message();
        }
    }
    scan_damage_files(dir);
    if (rep.log.tail_lost_records > 0 && !rep.log.tail_damage_saved) {
        ++damage_files_;
        lost_records_ += rep.log.tail_lost_records;
        damaged_bytes_ += rep.log.cut_bytes;
    }
    if (!rep.log.damaged.empty() && !rep.repaired) {
        // Unrepaired damage: degraded all the same, and counted once.
        ++damage_files_;
        lost_records_ += rep.log.lost_records;
        for (const Span &sp : rep.log.damaged) damaged_bytes_ += sp.length;
    }

    // Ids: the highest of every source, recorded in the mark before any use.
    last_model_id_ = std::max(rep.id_from_mark, log_max_id);
    if (last_model_id_ > mark_.value()) {
        Status w = mark_.advance(last_model_id_);
        if (!w && rep.rewrite_error.empty()) rep.rewrite_error = "recording the model id mark: " + w.message();
    }
    if (report) *report = rep;
    return Status::ok();
}

size_t DemoStore::held_from(int64_t sender) const
{
    auto it = per_sender_.find(sender);
    return it == per_sender_.end() ? 0 : it->second;
}

StageResult DemoStore::stage(Demo demo, const uint8_t *encoded, size_t len)
{
    if (ids_.count(demo.id) || pending_ids_.count(demo.id)) return StageResult::kDuplicate;
    if (demos_.size() + pending_.size() >= limits_.max_demos) return StageResult::kFull;
    if (log_.is_open() && limits_.max_store_bytes > 0 &&
        log_.size() + log_.staged_bytes() + kRecordHeaderBytes + len > limits_.max_store_bytes)
        return StageResult::kQuota;
    // per_sender_ counts held and pending demonstrations.
    if (limits_.max_per_sender > 0 && held_from(demo.sender) >= limits_.max_per_sender)
        return StageResult::kSenderFull;
    if (log_.is_open() && !log_.stage(kRecordDemonstration, encoded, len)) return StageResult::kError;
    ++per_sender_[demo.sender];
    pending_ids_.insert(demo.id);
    pending_.push_back(std::move(demo));
    return StageResult::kStaged;
}

Expected<size_t> DemoStore::commit()
{
    const size_t n = pending_.size();
    if (n == 0) return size_t(0);
    Status s = log_.is_open() ? log_.commit() : Status::ok();
    if (!s) {
        for (const Demo &d : pending_) {
            auto it = per_sender_.find(d.sender);
            if (it != per_sender_.end() && --it->second == 0) per_sender_.erase(it);
        }
        pending_.clear();
        pending_ids_.clear();
        return s;
    }
    for (auto &d : pending_) {
        ids_.insert(d.id);
        demos_.push_back(std::move(d));
    }
    pending_.clear();
    pending_ids_.clear();
    return n;
}

Expected<int64_t> DemoStore::reserve_model_id()
{
    const int64_t next = last_model_id_ + 1;
    if (mark_.is_open()) {
        Status s = mark_.advance(next);
        if (!s) return s;
    }
    last_model_id_ = next;
    return next;
}

Status DemoStore::append_model(const uint8_t *encoded, size_t len, int64_t model_id, bool ok)
{
    // A model must not be committed together with unsynced demonstrations
    // whose acceptance is still pending: flush those first.
    if (!pending_.empty()) {
        auto c = commit();
        if (!c) return c.status();
    }
    if (log_.is_open()) {
        Status s = log_.stage(kRecordModel, encoded, len);
        if (!s) return s;
        s = log_.commit();
        if (!s) return s;
    }
    if (ok) last_model_.assign(encoded, encoded + len);
    if (model_id > last_model_id_) last_model_id_ = model_id;
    return Status::ok();
}

} // namespace memtirl::daemon
