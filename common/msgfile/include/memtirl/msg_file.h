/* Files that hold exactly one LCM encoding (a model file: one
 * learned_model_t), read with one size limit and the generated wire check
 * (docs/security.md, "Model files"). The executor, the learner and
 * memtirl-sort-table read model files only through this. */
#ifndef MEMTIRL_MSG_FILE_H
#define MEMTIRL_MSG_FILE_H

#include <stddef.h>
#include <stdint.h>

#include "memtirl/wire_check.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum memtirl_msg_file_result {
    MEMTIRL_MSG_FILE_OK = 0,
    MEMTIRL_MSG_FILE_UNREADABLE = 1, /**< cannot be opened or read (missing, no permission, a directory) */
    MEMTIRL_MSG_FILE_EMPTY = 2,
    MEMTIRL_MSG_FILE_TOO_LARGE = 3,  /**< larger than the type's largest valid encoding */
    MEMTIRL_MSG_FILE_MALFORMED = 4,  /**< refused by the wire check (truncated, wrong type, ...) */
} memtirl_msg_file_result_t;

/** The one size limit of a model file: the largest valid encoding of
 *  learned_model_t, derived from the maxima of lcmtypes/learned_model_t.lcm
 *  (387,971 bytes today). A file cannot hold more than one encoding, so a
 *  bigger file is refused before it is read. */
#define MEMTIRL_MODEL_FILE_MAX_BYTES MEMTIRL_WIRE_MAX_SIZE_learned_model_t

/**
 * Reads @p path, which must hold exactly one encoding of @p type: at most
 * type->max_size bytes (a larger regular file is refused from its size,
 * anything else after reading one byte more than that), then
 * type->check. On success *data (free() it) and *len hold the bytes; on
 * failure *data is NULL and @p err says what was wrong, naming the file and,
 * for a refused encoding, the field and byte offset. @p werr (may be NULL)
 * gets the wire check's result, e.g. its empty_byte_array note.
 */
memtirl_msg_file_result_t memtirl_msg_file_read(const char *path, const memtirl_wire_type_t *type,
                                                uint8_t **data, size_t *len,
                                                memtirl_wire_error_t *werr, char *err,
                                                size_t errlen);

/** memtirl_msg_file_read for a model file (type learned_model_t). */
memtirl_msg_file_result_t memtirl_model_file_read(const char *path, uint8_t **data, size_t *len,
                                                  memtirl_wire_error_t *werr, char *err,
                                                  size_t errlen);

/** The exit code for a failed read (README "Exit codes"): 66 (no input) for
 *  UNREADABLE, 65 (data error) for the others, 0 for OK. */
int memtirl_msg_file_exit_code(memtirl_msg_file_result_t r);

#ifdef __cplusplus
}
#endif

#endif
