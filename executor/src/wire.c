/* Allocation-free shape checks of LCM encodings received from the network.
 *
 * lcm-gen's C decoders malloc whatever array size a message claims and leak
 * what they allocated when a later field runs past the buffer, so a single
 * corrupt or hostile message could exhaust memory or trip LeakSanitizer.
 * These walkers follow the same field order as the .lcm files, check every
 * size against the documented maxima and the buffer length, and only then
 * is the generated decoder called (it can no longer fail half-way). */
#include <stdio.h>
#include <string.h>

#include "memtirl/executor.h"
#include "memtirl_arm_result_t.h"

#define EX_MAX_STRING 4096

typedef struct wire {
    const unsigned char *p;
    size_t len;
    size_t pos;
    char *err;
    size_t errlen;
    int failed;
} wire_t;

static int wire_fail(wire_t *w, const char *what)
{
    if (!w->failed)
        snprintf(w->err, w->errlen, "%s at byte %zu of %zu", what, w->pos, w->len);
    w->failed = 1;
    return -1;
}

static int wire_skip(wire_t *w, size_t n, const char *what)
{
    if (w->failed)
        return -1;
    if (n > w->len - w->pos)
        return wire_fail(w, what);
    w->pos += n;
    return 0;
}

static uint64_t wire_u64(wire_t *w, const char *what)
{
    size_t at = w->pos;
    if (wire_skip(w, 8, what) != 0)
        return 0;
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i)
        v = (v << 8) | w->p[at + i];
    return v;
}

static int32_t wire_i32(wire_t *w, const char *what)
{
    size_t at = w->pos;
    if (wire_skip(w, 4, what) != 0)
        return 0;
    uint32_t v = ((uint32_t)w->p[at] << 24) | ((uint32_t)w->p[at + 1] << 16) |
                 ((uint32_t)w->p[at + 2] << 8) | (uint32_t)w->p[at + 3];
    return (int32_t)v;
}

/* A count field followed by its arrays: 0 <= n <= max. */
static int32_t wire_count(wire_t *w, int32_t max, const char *what)
{
    int32_t n = wire_i32(w, what);
    if (w->failed)
        return 0;
    if (n < 0 || n > max) {
        w->pos -= 4;
        char buf[96];
        snprintf(buf, sizeof buf, "%s = %d outside 0..%d", what, (int)n, (int)max);
        wire_fail(w, buf);
        return 0;
    }
    return n;
}

/* LCM strings: int32 length including the terminating NUL, then the bytes.
 * A zero length would decode to a NULL pointer, so it is refused. */
static void wire_string(wire_t *w, const char *what)
{
    int32_t n = wire_i32(w, what);
    if (w->failed)
        return;
    if (n < 1 || n > EX_MAX_STRING) {
        wire_fail(w, what);
        return;
    }
    size_t at = w->pos;
    if (wire_skip(w, (size_t)n, what) == 0 && w->p[at + (size_t)n - 1] != 0)
        wire_fail(w, what);
}

static void wire_hash(wire_t *w, int64_t expected, const char *type)
{
    uint64_t h = wire_u64(w, "fingerprint");
    if (!w->failed && h != (uint64_t)expected) {
        char buf[96];
        snprintf(buf, sizeof buf, "fingerprint is not %s", type);
        w->pos = 0;
        wire_fail(w, buf);
    }
}

static int wire_end(wire_t *w)
{
    if (!w->failed && w->pos != w->len)
        wire_fail(w, "trailing bytes");
    return w->failed ? -1 : 0;
}

static void wire_init(wire_t *w, const void *buf, size_t len, char *err, size_t errlen)
{
    w->p = buf;
    w->len = buf ? len : 0;
    w->pos = 0;
    w->err = err;
    w->errlen = errlen;
    w->failed = 0;
    if (errlen)
        err[0] = 0;
}

int ex_world_check_encoding(const void *buf, size_t len, char *err, size_t errlen)
{
    wire_t w;
    wire_init(&w, buf, len, err, errlen);
    wire_hash(&w, __memtirl_world_state_t_get_hash(), "world_state_t");
    wire_skip(&w, 8 * 4 + 4 + 8 + 1 + 1 + 8 + 3 * 8 + 1 + 4 + 1, "header");
    int32_t n = wire_count(&w, EX_MAX_ONIONS, "list_length");
    wire_skip(&w, (size_t)n * 4, "blemished_list");
    n = wire_count(&w, EX_MAX_ONIONS, "num_onions");
    wire_skip(&w, (size_t)n * (4 + 3 * 8 + 1 + 1), "onions");
    return wire_end(&w);
}

int ex_batch_check_encoding(const void *buf, size_t len, char *err, size_t errlen)
{
    wire_t w;
    wire_init(&w, buf, len, err, errlen);
    wire_hash(&w, __memtirl_batch_result_t_get_hash(), "batch_result_t");
    wire_skip(&w, 8 * 3 + 4, "header");
    int32_t n = wire_count(&w, EX_MAX_ONIONS, "num_onions");
    wire_skip(&w, (size_t)n * (4 + 1 + 1 + 1 + 1), "onion arrays");
    return wire_end(&w);
}

int ex_arm_result_check_encoding(const void *buf, size_t len, char *err, size_t errlen)
{
    wire_t w;
    wire_init(&w, buf, len, err, errlen);
    wire_hash(&w, __memtirl_arm_result_t_get_hash(), "arm_result_t");
    wire_skip(&w, 8 * 4 + 1 + 4 + 1, "header");
    wire_string(&w, "detail");
    wire_skip(&w, 8, "duration");
    return wire_end(&w);
}

int ex_model_check_encoding(const void *buf, size_t len, char *err, size_t errlen)
{
    wire_t w;
    wire_init(&w, buf, len, err, errlen);
    wire_hash(&w, __memtirl_learned_model_t_get_hash(), "learned_model_t");
    wire_skip(&w, 8 * 4, "header");
    wire_string(&w, "method");
    wire_skip(&w, 1, "status");
    wire_string(&w, "error");
    wire_skip(&w, 4 + 8 + 8 + 1 + 8 + 8, "statistics");
    int32_t nb = wire_count(&w, EX_MAX_BEHAVIOURS, "num_behaviours");
    for (int32_t b = 0; b < nb && !w.failed; ++b) {
        wire_string(&w, "behaviour name");
        int32_t nf = wire_count(&w, 64, "num_features");
        wire_skip(&w, (size_t)nf * 8 + 8 + 4, "weights");
        int32_t ns = wire_count(&w, 4096, "num_states");
        wire_skip(&w, (size_t)ns, "policy");
    }
    int32_t nd = wire_count(&w, 20000, "num_demos");
    wire_skip(&w, (size_t)nd * (8 + 4), "demo arrays");
    return wire_end(&w);
}
