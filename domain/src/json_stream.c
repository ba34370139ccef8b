#define _POSIX_C_SOURCE 200809L /* fseeko, off_t */

#include "json_stream.h"

#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define JS_CHUNK (1u << 20)
#define JS_LOOKAHEAD JSON_STREAM_LOOKAHEAD

static int js_fail(json_stream_t *js, const char *what)
{
    if (!js->failed)
        snprintf(js->error, sizeof(js->error), "%s:%d: %s", js->path, js->line, what);
    js->failed = 1;
    return -1;
}

static int js_fail_file(json_stream_t *js, const char *what, const char *detail)
{
    if (!js->failed)
        snprintf(js->error, sizeof(js->error), "%s: %s%s", js->path, what, detail ? detail : "");
    js->failed = 1;
    js->eof = 1;
    return -1;
}

/* Keeps at least JS_LOOKAHEAD unread bytes in the buffer (or the rest of the
 * file). A NUL byte is refused as json.h's reader does: it is not JSON and
 * would end the in-place scans early. */
static int js_fill(json_stream_t *js)
{
    if (js->failed)
        return -1;
    while (!js->eof && js->end - js->pos < JS_LOOKAHEAD) {
        if (js->pos > 0) {
            memmove(js->buf, js->buf + js->pos, js->end - js->pos);
            js->base += (long long)js->pos;
            js->end -= js->pos;
            js->pos = 0;
        }
        size_t n = fread(js->buf + js->end, 1, js->cap - js->end, js->f);
        if (n == 0) {
            if (ferror(js->f))
                return js_fail_file(js, "read error: ", strerror(errno));
            js->eof = 1;
        }
        if (memchr(js->buf + js->end, '\0', n))
            return js_fail_file(js, "contains a NUL byte (not JSON)", NULL);
        js->end += n;
        js->buf[js->end] = '\0';
    }
    return 0;
}

int json_stream_open(json_stream_t *js, const char *path)
{
    memset(js, 0, sizeof(*js));
    js->path = path;
    js->line = 1;
    js->need_value = 1;
    js->f = fopen(path, "rb");
    if (!js->f) {
        snprintf(js->error, sizeof(js->error), "%s: cannot open: %s", path, strerror(errno));
        js->failed = 1;
        return -1;
    }
    js->cap = JS_CHUNK;
    js->buf = malloc(js->cap + 1);
    if (!js->buf)
        return js_fail_file(js, "out of memory", NULL);
    js->buf[0] = '\0';
    return js_fill(js);
}

void json_stream_close(json_stream_t *js)
{
    if (js->f)
        fclose(js->f);
    free(js->buf);
    free(js->sbuf);
    free(js->dbuf);
    js->f = NULL;
    js->buf = js->sbuf = js->dbuf = NULL;
}

int json_stream_peek_slow(json_stream_t *js)
{
    for (;;) {
        const char *p = js->buf + js->pos;
        for (;; ++p) {
            if (*p == '\n')
                js->line++;
            else if (*p != ' ' && *p != '\t' && *p != '\r')
                break;
        }
        js->pos = (size_t)(p - js->buf);
        if (js->end - js->pos >= JS_LOOKAHEAD || js->eof)
            return js->pos < js->end ? (unsigned char)*p : 0;
        if (js_fill(js) != 0)
            return 0;
    }
}

int json_stream_begin(json_stream_t *js)
{
    int c = json_stream_peek(js);
    if (js->failed)
        return -1;
    if (c != '{' && c != '[')
        return js_fail(js, "expected an object or an array");
    if (js->depth + 1 > JSON_STREAM_MAX_DEPTH)
        return js_fail(js, "nesting deeper than 64");
    js->stack[++js->depth] = (char)c;
    js->pos++;
    js->first = 1;
    js->need_value = 0;
    return 0;
}

static int grow(char **b, size_t *cap, size_t need)
{
    if (need <= *cap)
        return 0;
    size_t nc = *cap ? *cap : 64;
    while (nc < need)
        nc *= 2;
    char *n = realloc(*b, nc);
    if (!n)
        return -1;
    *b = n;
    *cap = nc;
    return 0;
}

/* The raw text between the quotes first (escapes kept), then the same
 * decoding as json.h's parser, so that names come out identical. */
static int scan_string(json_stream_t *js, const char **out)
{
    size_t n = 0;
    js->pos++; /* the opening quote */
    /* Most strings (keys) are plain and already in the buffer. */
    const char *b = js->buf + js->pos, *q = b;
    while (*q != '"' && *q != '\\' && *q != '\n' && *q)
        ++q;
    if (*q == '"') {
        n = (size_t)(q - b);
        if (n + 1 > js->dcap && grow(&js->dbuf, &js->dcap, n + 1) != 0)
            return js_fail(js, "out of memory");
        memcpy(js->dbuf, b, n);
        js->dbuf[n] = '\0';
        js->pos += n + 1;
        *out = js->dbuf;
        return 0;
    }
    for (;;) {
        if (js->pos >= js->end) {
            if (js_fill(js) != 0)
                return -1;
            if (js->pos >= js->end)
                return js_fail(js, "unterminated string");
        }
        char c = js->buf[js->pos];
        if (c == '"')
            break;
        if (c == '\n')
            return js_fail(js, "newline inside a string");
        if (n + 2 > js->scap && grow(&js->sbuf, &js->scap, n + 2) != 0)
            return js_fail(js, "out of memory");
        js->sbuf[n++] = c;
        js->pos++;
        if (c == '\\') {
            if (js->pos >= js->end && js_fill(js) != 0)
                return -1;
            if (js->pos >= js->end)
                return js_fail(js, "unterminated string");
            c = js->buf[js->pos];
            if (c == '\n')
                return js_fail(js, "newline inside a string");
            js->sbuf[n++] = c;
            js->pos++;
        }
    }
    js->pos++; /* the closing quote */
    if (grow(&js->dbuf, &js->dcap, n + 1) != 0)
        return js_fail(js, "out of memory");
    size_t k = 0;
    const char *e = js->sbuf + n;
    q = js->sbuf;
    for (; q < e; ++q) {
        if (*q != '\\') {
            js->dbuf[k++] = *q;
            continue;
        }
        ++q;
        switch (*q) {
        case 'n': js->dbuf[k++] = '\n'; break;
        case 't': js->dbuf[k++] = '\t'; break;
        case 'r': js->dbuf[k++] = '\r'; break;
        case 'b': js->dbuf[k++] = '\b'; break;
        case 'f': js->dbuf[k++] = '\f'; break;
        case 'u':
            /* Names here are ASCII; other code points become '?'. */
            js->dbuf[k++] = '?';
            for (int i = 0; i < 4 && q + 1 < e; ++i)
                ++q;
            break;
        default: js->dbuf[k++] = *q; break;
        }
    }
    js->dbuf[k] = '\0';
    *out = js->dbuf;
    return 0;
}

int json_stream_next(json_stream_t *js, const char **key)
{
    if (js->failed || js->depth == 0)
        return -1;
    char open = js->stack[js->depth], close = open == '[' ? ']' : '}';
    int c = json_stream_peek(js);
    if (js->first) {
        js->first = 0;
        if (c == close) {
            js->pos++;
            js->depth--;
            js->need_value = 0;
            return 0;
        }
    } else if (c == ',') {
        js->pos++;
    } else if (c == close) {
        js->pos++;
        js->depth--;
        js->need_value = 0;
        return 0;
    } else {
        return js_fail(js, open == '[' ? "expected ',' or ']'" : "expected ',' or '}'");
    }
    if (open == '{') {
        if (json_stream_peek(js) != '"')
            return js_fail(js, "expected a string key");
        const char *k;
        if (scan_string(js, &k) != 0)
            return -1;
        if (json_stream_peek(js) != ':')
            return js_fail(js, "expected ':' after a key");
        js->pos++;
        if (key)
            *key = k;
    }
    js->need_value = 1;
    return 1;
}

/* Numbers of at most 19 significant digits with a decimal exponent within
 * +-22 are converted without strtod. Up to 15 digits, (digits as an integer)
 * and 10^k are exact doubles and one IEEE multiplication or division rounds
 * correctly (Clinger's fast path). With 16-19 digits (the 17 the writer
 * prints), the same operation in x87 extended precision (64-bit mantissa,
 * both operands exact there) is correctly rounded to 64 bits; rounding that
 * to a double is then exact unless it lies exactly halfway between two
 * doubles (its low 11 mantissa bits 10000000000), where the true value may be
 * on either side: those, and every form strtod reads its own way ("1.", hex,
 * more digits, big exponents), return NULL for strtod to decide. */
/* Not isdigit/isalpha: those consult the locale table, a call per character. */
static inline int is_digit(char c) { return (unsigned)(c - '0') < 10u; }
static inline int is_alpha(char c) { return (unsigned)((c | 32) - 'a') < 26u; }

const char *json_stream_scan_number(const char *p, double *out)
{
    static const double pow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    const char *q = p;
    int neg = 0, digits = 0, frac = 0, exp10 = 0;
    uint64_t m = 0;
    if (*q == '-') {
        neg = 1;
        ++q;
    }
    if (!is_digit(*q))
        return NULL;
    while (*q == '0' && is_digit(q[1]))
        ++q;
    for (; is_digit(*q); ++q) {
        if (m || *q != '0')
            ++digits;
        m = m * 10 + (uint64_t)(*q - '0');
        if (digits > 19)
            return NULL;
    }
    if (*q == '.') {
        ++q;
        if (!is_digit(*q))
            return NULL;
        for (; is_digit(*q); ++q) {
            if (m || *q != '0')
                ++digits;
            m = m * 10 + (uint64_t)(*q - '0');
            ++frac;
            if (digits > 19 || frac > 40)
                return NULL;
        }
    }
    if (*q == 'e' || *q == 'E') {
        ++q;
        int eneg = 0, e = 0;
        if (*q == '+' || *q == '-')
            eneg = *q++ == '-';
        if (!is_digit(*q))
            return NULL;
        for (; is_digit(*q); ++q) {
            e = e * 10 + (*q - '0');
            if (e > 400)
                return NULL;
        }
        exp10 = eneg ? -e : e;
    }
    if (is_alpha(*q) || *q == '.')
        return NULL;
    exp10 -= frac;
    if (exp10 < -22 || exp10 > 22)
        return NULL;
    double x;
    if (digits <= 15) {
        x = (double)m;
        x = exp10 < 0 ? x / pow10[-exp10] : x * pow10[exp10];
    } else {
#if defined(__x86_64__) && LDBL_MANT_DIG == 64
        long double t = (long double)m, f = (long double)pow10[exp10 < 0 ? -exp10 : exp10];
        t = exp10 < 0 ? t / f : t * f;
        uint64_t mant;
        memcpy(&mant, &t, sizeof(mant)); /* x87: the explicit 64-bit mantissa first */
        if ((mant & 0x7ff) == 0x400)
            return NULL;
        x = (double)t;
#else
        return NULL;
#endif
    }
    *out = neg ? -x : x;
    return q;
}

int json_stream_number(json_stream_t *js, double *out)
{
    int c = json_stream_peek(js);
    if (js->failed)
        return -1;
    if (c != '-' && !isdigit(c))
        return js_fail(js, "invalid number");
    const char *p = js->buf + js->pos;
    double x;
    const char *end = json_stream_scan_number(p, &x);
    if (!end) {
        char *e2 = NULL;
        errno = 0;
        x = strtod(p, &e2);
        end = e2;
    }
    /* Reaching the buffer's end before the file's: longer than the lookahead. */
    if (end == p || !isfinite(x) || (end == js->buf + js->end && !js->eof))
        return js_fail(js, "invalid number");
    js->pos = (size_t)(end - js->buf);
    js->need_value = 0;
    *out = x;
    return 0;
}

int json_stream_number_array(json_stream_t *js, double *dst, size_t max, size_t *count)
{
    if (json_stream_begin(js) != 0)
        return -1;
    for (;;) {
        int r = json_stream_next(js, NULL);
        if (r <= 0)
            return r;
        int c = json_stream_peek(js);
        if (c != '-' && !is_digit((char)c))
            return js->failed ? -1 : 1;
        double x;
        if (json_stream_number(js, &x) != 0)
            return -1;
        if (*count < max)
            dst[*count] = x;
        ++*count;
    }
}

int json_stream_string(json_stream_t *js, const char **out)
{
    if (json_stream_peek(js) != '"')
        return js_fail(js, "expected a string");
    if (scan_string(js, out) != 0)
        return -1;
    js->need_value = 0;
    return 0;
}

int json_stream_skip(json_stream_t *js)
{
    int c = json_stream_peek(js);
    if (js->failed)
        return -1;
    if (c == '{' || c == '[') {
        int depth = js->depth, r;
        if (json_stream_begin(js) != 0)
            return -1;
        while (js->depth > depth) {
            r = json_stream_next(js, NULL);
            if (r < 0)
                return -1;
            if (r == 1) {
                int c2 = json_stream_peek(js);
                if (c2 == '{' || c2 == '[') {
                    if (json_stream_begin(js) != 0)
                        return -1;
                } else if (json_stream_skip(js) != 0) {
                    return -1;
                }
            }
        }
        js->need_value = 0;
        return 0;
    }
    if (c == '"') {
        const char *s;
        return json_stream_string(js, &s);
    }
    if (c == '-' || isdigit(c)) {
        double x;
        return json_stream_number(js, &x);
    }
    const char *p = js->buf + js->pos;
    if (strncmp(p, "true", 4) == 0 || strncmp(p, "false", 5) == 0 || strncmp(p, "null", 4) == 0) {
        js->pos += c == 'f' ? 5 : 4;
        js->need_value = 0;
        return 0;
    }
    return js_fail(js, c ? "unexpected character (NaN and Infinity are not JSON)"
                         : "unexpected end of input");
}

int json_stream_finish(json_stream_t *js)
{
    if (js->failed)
        return -1;
    if (js->need_value && json_stream_skip(js) != 0)
        return -1;
    while (js->depth > 0) {
        int r = json_stream_next(js, NULL);
        if (r < 0)
            return -1;
        if (r == 1 && json_stream_skip(js) != 0)
            return -1;
    }
    if (json_stream_peek(js) != 0)
        return js_fail(js, "trailing characters after the JSON value");
    return js->failed ? -1 : 0;
}

void json_stream_tell(const json_stream_t *js, json_stream_pos_t *pos)
{
    pos->offset = js->base + (long long)js->pos;
    pos->line = js->line;
    pos->depth = js->depth;
    memcpy(pos->stack, js->stack, sizeof(pos->stack));
}

int json_stream_seek(json_stream_t *js, const json_stream_pos_t *pos)
{
    if (js->failed)
        return -1;
    if (fseeko(js->f, (off_t)pos->offset, SEEK_SET) != 0)
        return js_fail_file(js, "cannot seek back (a pipe?): ", strerror(errno));
    js->base = pos->offset;
    js->pos = js->end = 0;
    js->buf[0] = '\0';
    js->eof = 0;
    js->line = pos->line;
    js->depth = pos->depth;
    memcpy(js->stack, pos->stack, sizeof(js->stack));
    js->need_value = 1;
    js->first = 0;
    return js_fill(js);
}
