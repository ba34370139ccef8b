/* The store's second copy, DIR/store.log.mirror (docs/learner-daemon.md,
 * "Mirror"): byte for byte the same file as store.log, written with every
 * commit, so that a record damaged in one file is read back from the other
 * at the same offset. Internal to store.cpp. */
#ifndef MEMTIRL_DAEMON_STORE_MIRROR_HPP
#define MEMTIRL_DAEMON_STORE_MIRROR_HPP

#include <cstddef>
#include <cstdint>
#include <string>

namespace memtirl::daemon::mirror {

inline std::string path_of(const std::string &log_path) { return log_path + ".mirror"; }

/** pread of exactly @p n bytes at @p off (false on error, errno set, or end of file). */
bool read_at(int fd, uint8_t *p, size_t n, uint64_t off);

/** pwrite of all @p n bytes at @p off (false with errno set on error). */
bool write_at(int fd, const uint8_t *p, size_t n, uint64_t off);

/** What reconcile() did. */
struct Pass {
    size_t log_repaired = 0;   ///< records of the log rewritten from the mirror
    size_t mirror_fixed = 0;   ///< records of the mirror rewritten from the log
    uint64_t verified_to = 0;  ///< both files hold the same valid records up to here
    uint64_t first_repair = 0; ///< offset of the first record restored in the log (if any)
    std::string problem;       ///< an I/O error on the mirror (the mirror is then not used)
};

/**
 * Walks both files record by record from the start. At each offset, a
 * record valid (framing and CRC) in the log is written into the mirror if
 * the mirror's bytes differ; one valid only in the mirror is written into
 * the log. The walk stops where neither file holds a valid record: from
 * there the log's own recovery rules apply. Both files are fdatasync'ed if
 * anything was written. Returns false on a read or write error of the log
 * (errno set); mirror errors end the walk and are reported in Pass::problem.
 */
bool reconcile(int log_fd, int mirror_fd, Pass *out);

/**
 * Leaves an open mirror equal to [0, size) of the log: if the walk verified
 * it up to @p size, it is truncated to @p size; otherwise it is rebuilt as a
 * copy (DIR/store.log.mirror.tmp, fsync, rename, directory fsync). Returns
 * the mirror's descriptor, or -1 with the reason in @p problem (the store
 * then runs with one copy).
 */
int attach(int log_fd, const std::string &log_path, uint64_t size, int mirror_fd, uint64_t verified_to,
           std::string *problem);

} // namespace memtirl::daemon::mirror

#endif
