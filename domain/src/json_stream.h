/* A pull (streaming) JSON reader over a file: the caller walks the document
 * value by value while the file is read in 1 MiB pieces, so a reader can put
 * numbers straight into its own arrays without a document tree (the tree of
 * json.h costs about 15 times the file). Syntax errors read "FILE:LINE: what"
 * with the same texts and lines as json.h's parser. Private to the domain
 * library; independent of json.h so that either can be replaced alone. */
#ifndef MEMTIRL_JSON_STREAM_H
#define MEMTIRL_JSON_STREAM_H

#include <stddef.h>
#include <stdio.h>

#define JSON_STREAM_MAX_DEPTH 64
/* Numbers and literals are scanned in place: at least this much of the file
 * is in the buffer whenever one starts (a longer number is refused). */
#define JSON_STREAM_LOOKAHEAD 4096u

typedef struct json_stream {
    FILE *f;
    const char *path;
    char *buf;          /* buf[pos..end) unread, buf[end] == '\0' */
    size_t pos, end, cap;
    long long base;     /* file offset of buf[0] */
    int eof;
    int line;
    int failed;
    int depth;
    int need_value;     /* positioned before a value (after ':' or an array's ',') */
    int first;          /* the innermost container has had no member yet */
    char stack[JSON_STREAM_MAX_DEPTH + 1]; /* '{' or '[' per open container */
    char *sbuf, *dbuf;  /* raw and decoded text of the last string */
    size_t scap, dcap;
    char error[512];
} json_stream_t;

/** A place in the stream to come back to (json_stream_tell / _seek). */
typedef struct json_stream_pos {
    long long offset;
    int line;
    int depth;
    char stack[JSON_STREAM_MAX_DEPTH + 1];
} json_stream_pos_t;

/** Opens @p path. Returns 0, or -1 with "FILE: what" in js->error. */
int json_stream_open(json_stream_t *js, const char *path);
void json_stream_close(json_stream_t *js);

int json_stream_peek_slow(json_stream_t *js);
/** Skips white space; returns the next character ('\0' at the end of the file). */
static inline int json_stream_peek(json_stream_t *js)
{
    unsigned char c = (unsigned char)js->buf[js->pos];
    if (c > ' ' && js->end - js->pos >= JSON_STREAM_LOOKAHEAD)
        return c;
    return json_stream_peek_slow(js);
}
/** Enters the object or array at the current position ('{' or '[' must be next). */
int json_stream_begin(json_stream_t *js);
/**
 * Moves to the next member of the innermost container: 1 when there is one
 * (for an object its key, decoded, in *key, valid until the next string is
 * read; the stream is then before the member's value), 0 at its end (the
 * container is left), -1 on a syntax error.
 */
int json_stream_next(json_stream_t *js, const char **key);
/** Reads a number value (the next character must be '-' or a digit). */
int json_stream_number(json_stream_t *js, double *out);
/**
 * Reads an array of numbers (next character '['), the first @p max into
 * @p dst, counting all in *count. Returns 0 at its end, -1 on a syntax
 * error, or 1 before an entry that is not a number (still inside the array:
 * the caller goes on with json_stream_next).
 */
int json_stream_number_array(json_stream_t *js, double *dst, size_t max, size_t *count);
/** Reads a string value (next character '"'); *out valid until the next string. */
int json_stream_string(json_stream_t *js, const char **out);
/** Skips one value of any type, checking its syntax. */
int json_stream_skip(json_stream_t *js);
/**
 * Reads the rest of the document from wherever the caller stopped (inside
 * any number of containers, before or after a value), checking its syntax,
 * then that nothing but white space follows. Returns 0 or -1.
 */
int json_stream_finish(json_stream_t *js);

/**
 * Converts the number at @p p exactly as strtod would when that can be done
 * without it; returns the end, or NULL when strtod must (exposed for tests).
 */
const char *json_stream_scan_number(const char *p, double *out);

void json_stream_tell(const json_stream_t *js, json_stream_pos_t *pos);
/** Goes back to @p pos (before a value). Returns 0, or -1 when the file cannot seek. */
int json_stream_seek(json_stream_t *js, const json_stream_pos_t *pos);

#endif
