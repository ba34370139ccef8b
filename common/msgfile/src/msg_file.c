#define _POSIX_C_SOURCE 200809L
#include "memtirl/msg_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "memtirl/proc/exit.h"

static memtirl_msg_file_result_t fail(memtirl_msg_file_result_t r, char *err, size_t errlen,
                                      const char *fmt, const char *path, const char *what)
{
    if (err && errlen)
        snprintf(err, errlen, fmt, path, what);
    return r;
}

/* Reads up to cap bytes; *n is what was read. -1 on a read error (errno). */
static int read_upto(int fd, uint8_t *buf, size_t cap, size_t *n)
{
    *n = 0;
    while (*n < cap) {
        ssize_t r = read(fd, buf + *n, cap - *n);
        if (r < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        if (r == 0)
            break;
        *n += (size_t)r;
    }
    return 0;
}

memtirl_msg_file_result_t memtirl_msg_file_read(const char *path, const memtirl_wire_type_t *type,
                                                uint8_t **data, size_t *len,
                                                memtirl_wire_error_t *werr, char *err,
                                                size_t errlen)
{
    *data = NULL;
    *len = 0;
    if (!path || !type)
        return fail(MEMTIRL_MSG_FILE_UNREADABLE, err, errlen, "%s%s", "", "no file given");
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return fail(MEMTIRL_MSG_FILE_UNREADABLE, err, errlen, "%s: %s", path, strerror(errno));
    const size_t max = type->max_size;
    struct stat st;
    if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && (uint64_t)st.st_size > (uint64_t)max) {
        close(fd);
        char why[160];
        snprintf(why, sizeof why, "%lld bytes, more than the largest %s (%zu bytes)",
                 (long long)st.st_size, type->name, max);
        return fail(MEMTIRL_MSG_FILE_TOO_LARGE, err, errlen, "%s: %s", path, why);
    }
    /* One byte more than the limit tells a pipe or a growing file that is too large. */
    uint8_t *buf = malloc(max + 1);
    if (!buf) {
        close(fd);
        return fail(MEMTIRL_MSG_FILE_UNREADABLE, err, errlen, "%s: %s", path, "out of memory");
    }
    size_t n = 0;
    int rc = read_upto(fd, buf, max + 1, &n);
    int read_errno = errno;
    close(fd);
    memtirl_msg_file_result_t r = MEMTIRL_MSG_FILE_OK;
    char why[400];
    if (rc != 0) {
        r = fail(MEMTIRL_MSG_FILE_UNREADABLE, err, errlen, "%s: %s", path, strerror(read_errno));
    } else if (n == 0) {
        r = fail(MEMTIRL_MSG_FILE_EMPTY, err, errlen, "%s: %s", path, "empty file");
    } else if (n > max) {
        snprintf(why, sizeof why, "more than the largest %s (%zu bytes)", type->name, max);
        r = fail(MEMTIRL_MSG_FILE_TOO_LARGE, err, errlen, "%s: %s", path, why);
    } else {
        memtirl_wire_error_t e;
        if (type->check(buf, n, &e) != MEMTIRL_WIRE_OK) {
            snprintf(why, sizeof why, "not a %s: %s", type->name, e.message);
            r = fail(MEMTIRL_MSG_FILE_MALFORMED, err, errlen, "%s: %s", path, why);
        }
        if (werr)
            *werr = e;
    }
    if (r != MEMTIRL_MSG_FILE_OK) {
        free(buf);
        return r;
    }
    *data = buf;
    *len = n;
    return MEMTIRL_MSG_FILE_OK;
}

memtirl_msg_file_result_t memtirl_model_file_read(const char *path, uint8_t **data, size_t *len,
                                                  memtirl_wire_error_t *werr, char *err,
                                                  size_t errlen)
{
    return memtirl_msg_file_read(path, memtirl_wire_type_by_name("learned_model_t"), data, len,
                                 werr, err, errlen);
}

int memtirl_msg_file_exit_code(memtirl_msg_file_result_t r)
{
    switch (r) {
    case MEMTIRL_MSG_FILE_OK: return MT_EXIT_OK;
    case MEMTIRL_MSG_FILE_UNREADABLE: return MT_EXIT_NOINPUT;
    default: return MT_EXIT_DATAERR;
    }
}
