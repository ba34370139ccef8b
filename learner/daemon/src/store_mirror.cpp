#include "store_mirror.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "memtirl/daemon/store.hpp"

namespace memtirl::daemon::mirror {

bool read_at(int fd, uint8_t *p, size_t n, uint64_t off)
{
    while (n > 0) {
        ssize_t r = ::pread(fd, p, n, off_t(off));
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return false;
        p += r;
        n -= size_t(r);
        off += uint64_t(r);
    }
    return true;
}

bool write_at(int fd, const uint8_t *p, size_t n, uint64_t off)
{
    while (n > 0) {
        ssize_t r = ::pwrite(fd, p, n, off_t(off));
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return false;
        p += r;
        n -= size_t(r);
        off += uint64_t(r);
    }
    return true;
}

namespace {

uint32_t le32(const uint8_t *p)
{
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

enum class Rec { kValid, kInvalid, kIoError };

/** The whole record (header and payload) at @p pos into @p buf if its
 *  framing and CRC are valid. */
Rec read_record(int fd, uint64_t pos, uint64_t size, std::vector<uint8_t> &buf)
{
    if (pos >= size || size - pos < kRecordHeaderBytes) return Rec::kInvalid;
    uint8_t h[kRecordHeaderBytes];
    if (!read_at(fd, h, sizeof h, pos)) return Rec::kIoError;
    const uint32_t len = le32(h + 8);
    if (le32(h) != kRecordMagic || len > kMaxRecordPayload || size - pos - kRecordHeaderBytes < len)
        return Rec::kInvalid;
    buf.resize(kRecordHeaderBytes + len);
    std::memcpy(buf.data(), h, sizeof h);
    if (len > 0 && !read_at(fd, buf.data() + kRecordHeaderBytes, len, pos + kRecordHeaderBytes))
        return Rec::kIoError;
    const uint32_t crc = crc32(crc32(0, h + 4, 8), buf.data() + kRecordHeaderBytes, len);
    return crc == le32(h + 12) ? Rec::kValid : Rec::kInvalid;
}

uint64_t size_of(int fd)
{
    struct stat st;
    return fstat(fd, &st) == 0 ? uint64_t(st.st_size) : 0;
}

bool has_magic(int fd, uint64_t size)
{
    uint8_t m[sizeof kStoreMagic];
    return size >= sizeof m && read_at(fd, m, sizeof m, 0) && std::memcmp(m, kStoreMagic, sizeof m) == 0;
}

void sync_dir_of(const std::string &path)
{
    const size_t slash = path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
    int d = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (d >= 0) {
        fsync(d);
        ::close(d);
    }
}

} // namespace

bool reconcile(int log_fd, int mirror_fd, Pass *out)
{
    Pass pass;
    const uint64_t log_size = size_of(log_fd), mirror_size = size_of(mirror_fd);
    bool log_written = false, mirror_written = false;
    auto finish = [&](bool ok) {
        if (mirror_written && fdatasync(mirror_fd) != 0 && pass.problem.empty())
            pass.problem = std::string("fdatasync of the mirror: ") + std::strerror(errno);
        if (log_written && fdatasync(log_fd) != 0) ok = false;
        *out = pass;
        return ok;
    };
    // The mirror is only a copy if it starts with the magic; the log's magic
    // can be restored from it (damage at the very start).
    if (!has_magic(mirror_fd, mirror_size)) return finish(true);
    if (!has_magic(log_fd, log_size)) {
        if (!write_at(log_fd, reinterpret_cast<const uint8_t *>(kStoreMagic), sizeof kStoreMagic, 0))
            return finish(false);
        log_written = true;
    }
    std::vector<uint8_t> a, b;
    uint64_t pos = sizeof kStoreMagic;
    pass.verified_to = pos;
    const uint64_t end = std::max(log_size, mirror_size);
    while (pos < end) {
        const Rec in_log = read_record(log_fd, pos, log_size, a);
        if (in_log == Rec::kIoError) return finish(false);
        const Rec in_mirror = read_record(mirror_fd, pos, mirror_size, b);
        if (in_mirror == Rec::kIoError) {
            pass.problem = std::string("reading the mirror: ") + std::strerror(errno);
            break;
        }
        if (in_log == Rec::kValid) {
            if (in_mirror != Rec::kValid || a != b) {
                if (!write_at(mirror_fd, a.data(), a.size(), pos)) {
                    pass.problem = std::string("writing the mirror: ") + std::strerror(errno);
                    break;
                }
                mirror_written = true;
                ++pass.mirror_fixed;
            }
            pos += a.size();
        } else if (in_mirror == Rec::kValid) {
            if (!write_at(log_fd, b.data(), b.size(), pos)) return finish(false);
            log_written = true;
            if (pass.log_repaired++ == 0) pass.first_repair = pos;
            pos += b.size();
        } else {
            break; // neither copy: the log's recovery takes it from here
        }
        pass.verified_to = pos;
    }
    return finish(true);
}

int attach(int log_fd, const std::string &log_path, uint64_t size, int mirror_fd, uint64_t verified_to,
           std::string *problem)
{
    const std::string path = path_of(log_path);
    if (mirror_fd >= 0 && verified_to >= size) {
        if (size_of(mirror_fd) != size && (ftruncate(mirror_fd, off_t(size)) != 0 || fdatasync(mirror_fd) != 0)) {
            *problem = "truncating " + path + ": " + std::strerror(errno);
            ::close(mirror_fd);
            return -1;
        }
        return mirror_fd;
    }
    if (mirror_fd >= 0) ::close(mirror_fd);
    // A new copy, complete and durable before it takes the mirror's name.
    const std::string tmp = path + ".tmp";
    int out = ::open(tmp.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out < 0) {
        *problem = "creating " + tmp + ": " + std::strerror(errno);
        return -1;
    }
    std::vector<uint8_t> buf(64 * 1024);
    bool ok = true;
    for (uint64_t pos = 0; ok && pos < size;) {
        const size_t n = size_t(std::min<uint64_t>(buf.size(), size - pos));
        ok = read_at(log_fd, buf.data(), n, pos) && write_at(out, buf.data(), n, pos);
        pos += n;
    }
    ok = ok && fsync(out) == 0 && ::rename(tmp.c_str(), path.c_str()) == 0;
    if (!ok) {
        *problem = "copying the store to " + path + ": " + std::strerror(errno);
        ::close(out);
        ::unlink(tmp.c_str());
        // A stale mirror must not be mistaken for a copy next time.
        ::unlink(path.c_str());
        return -1;
    }
    sync_dir_of(path);
    return out;
}

} // namespace memtirl::daemon::mirror
