/* mdp_file_read: the memtirl-mdp JSON (docs/mdp.md) read in one streaming
 * pass straight into mdp_file_t's arrays (json_stream.h), with no document
 * tree: a 10^5-state file used to cost 15 times its size in memory.
 *
 * Errors are those of the earlier tree-based reader, with the same texts and
 * lines: the first semantic error is kept while the rest of the file is still
 * read, so that a syntax error anywhere (or a NUL byte) is reported instead,
 * as a reader that parses the whole document first would. Keys may come in
 * any order; when "transitions" comes before num_states, num_actions and
 * num_features, it is skipped and read again once they are known (a file
 * that cannot seek, such as a pipe, is then refused). */
#define _POSIX_C_SOURCE 200809L /* strdup */
#include "memtirl/mdp_file.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "json_stream.h"

#define MDP_FILE_MAX_STATES 50000000

enum { KEY_FORMAT, KEY_VERSION, KEY_STATES, KEY_ACTIONS, KEY_FEATURES, KEY_HORIZON, KEY_DISCOUNT,
       NUM_SCALARS };
static const char *const kScalarKeys[NUM_SCALARS] = {
    "format", "version", "num_states", "num_actions", "num_features", "horizon", "discount"};

typedef struct scalar {
    int seen, line, is_number, is_format; /* is_format: a string equal to "memtirl-mdp" */
    double value;
} scalar_t;

typedef struct names {
    int seen, line, count, bad_line; /* bad_line: first entry that is not a string */
    char **items;
    int cap;
} names_t;

typedef struct reader {
    json_stream_t js;
    mdp_file_t *m;
    char *err;
    size_t errlen;
    int sem_failed;
    int root_line;
    scalar_t sc[NUM_SCALARS];
    int header_done;  /* sizes validated and copied into m */
    int start_seen, start_line, start_bad_line, start_checked;
    size_t start_count, start_cap;
    names_t names[3]; /* state, action, feature names */
    int tr_seen, tr_line, tr_done;
    json_stream_pos_t tr_pos;
    size_t rows_cap, out_cap;
} reader_t;

static const char *const kNameKeys[3] = {"state_names", "action_names", "feature_names"};

/* Keeps the first semantic error, "FILE:LINE: what [detail]". */
static int sfail(reader_t *r, int line, const char *what, const char *detail)
{
    if (!r->sem_failed)
        snprintf(r->err, r->errlen, "%s:%d: %s%s%s", r->js.path, line, what, detail ? " " : "",
                 detail ? detail : "");
    r->sem_failed = 1;
    return -1;
}

static int grow(void **p, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return 0;
    size_t nc = *cap ? *cap : 256;
    while (nc < need)
        nc *= 2;
    void *n = realloc(*p, nc * elem);
    if (!n)
        return -1;
    *p = n;
    *cap = nc;
    return 0;
}

/* A number value into *x: 0, 1 when the value is of another type (left
 * unread), -1 on a syntax error. */
static int read_number(reader_t *r, double *x, int *line)
{
    int c = json_stream_peek(&r->js);
    *line = r->js.line;
    if (c != '-' && (c < '0' || c > '9'))
        return r->js.failed ? -1 : 1;
    return json_stream_number(&r->js, x);
}

static int is_int_in(double x, long lo, long hi) { return x == floor(x) && x >= lo && x <= hi; }

static int read_scalar(reader_t *r, int which)
{
    scalar_t *s = &r->sc[which];
    if (s->seen) /* a repeated key: the first one counts */
        return json_stream_skip(&r->js);
    s->seen = 1;
    if (which == KEY_FORMAT) {
        int c = json_stream_peek(&r->js);
        s->line = r->js.line;
        if (c != '"')
            return json_stream_skip(&r->js);
        const char *str;
        if (json_stream_string(&r->js, &str) != 0)
            return -1;
        s->is_format = strcmp(str, "memtirl-mdp") == 0;
        return 0;
    }
    int rc = read_number(r, &s->value, &s->line);
    if (rc == 1)
        return json_stream_skip(&r->js);
    s->is_number = rc == 0;
    return rc;
}

static int check_int(reader_t *r, int which, long lo, long hi, int partial, int32_t *out)
{
    const scalar_t *s = &r->sc[which];
    if (!s->seen)
        return partial ? 0 : sfail(r, r->root_line, "missing key", kScalarKeys[which]);
    if (!s->is_number || !is_int_in(s->value, lo, hi))
        return sfail(r, s->line, "not an integer in range:", kScalarKeys[which]);
    *out = (int32_t)s->value;
    return 0;
}

static int check_start(reader_t *r)
{
    mdp_file_t *m = r->m;
    if ((size_t)m->num_states != r->start_count || r->start_bad_line < 0) {
        char msg[96];
        snprintf(msg, sizeof(msg), "'start' must be an array of %d numbers", m->num_states);
        return sfail(r, r->start_line, msg, NULL);
    }
    if (r->start_bad_line > 0)
        return sfail(r, r->start_bad_line, "not a number in", "start");
    double total = 0.0;
    for (int s = 0; s < m->num_states; ++s) {
        if (m->start[s] < 0.0 || m->start[s] > 1.0)
            return sfail(r, r->start_line, "start probability outside [0, 1]", NULL);
        total += m->start[s];
    }
    if (fabs(total - 1.0) > 1e-9)
        return sfail(r, r->start_line, "start probabilities do not sum to 1", NULL);
    return 0;
}

/* The checks of the header in the tree reader's order. partial: called when
 * "transitions" begins, so keys not yet seen may still come. */
static int check_header(reader_t *r, int partial)
{
    mdp_file_t *m = r->m;
    const scalar_t *f = &r->sc[KEY_FORMAT];
    if (f->seen ? !f->is_format : !partial)
        return sfail(r, f->seen ? f->line : r->root_line, "\"format\" must be \"memtirl-mdp\"", NULL);
    int32_t version;
    if (check_int(r, KEY_VERSION, 1, 1, partial, &version) ||
        check_int(r, KEY_STATES, 1, MDP_FILE_MAX_STATES, partial, &m->num_states) ||
        check_int(r, KEY_ACTIONS, 1, 1024, partial, &m->num_actions) ||
        check_int(r, KEY_FEATURES, 1, 4096, partial, &m->num_features) ||
        check_int(r, KEY_HORIZON, 0, 1000000, partial, &m->horizon))
        return -1;
    const scalar_t *d = &r->sc[KEY_DISCOUNT];
    if (d->seen || !partial) {
        if (!d->seen || !d->is_number || !(d->value > 0.0 && d->value <= 1.0))
            return sfail(r, d->seen ? d->line : r->root_line,
                         "\"discount\" must be a number in (0, 1]", NULL);
        m->discount = d->value;
        if (r->sc[KEY_HORIZON].seen && m->discount == 1.0 && m->horizon < 1)
            return sfail(r, r->sc[KEY_HORIZON].line,
                         "discount 1 needs a finite \"horizon\" of at least 1 step", NULL);
    }
    if (!r->sc[KEY_STATES].seen)
        return 0;
    if (!r->start_seen && !partial)
        return sfail(r, r->root_line, "missing key", "start");
    if (r->start_seen && !r->start_checked) {
        if (check_start(r) != 0)
            return -1;
        r->start_checked = 1;
    }
    int counts[3] = {m->num_states, m->num_actions, m->num_features};
    for (int i = 0; i < 3; ++i) {
        const names_t *n = &r->names[i];
        if (!n->seen || !r->sc[KEY_STATES + i].seen)
            continue;
        if (n->count != counts[i] || n->bad_line < 0)
            return sfail(r, n->line, "wrong number of entries in", kNameKeys[i]);
        if (n->bad_line > 0)
            return sfail(r, n->bad_line, "not a string in", kNameKeys[i]);
    }
    r->header_done = r->sc[KEY_STATES].seen && r->sc[KEY_ACTIONS].seen && r->sc[KEY_FEATURES].seen;
    return 0;
}

/* "start": numbers into m->start as they come; its length is checked against
 * num_states later, so a claimed size never decides an allocation. */
static int read_start(reader_t *r)
{
    if (r->start_seen)
        return json_stream_skip(&r->js);
    r->start_seen = 1;
    int c = json_stream_peek(&r->js);
    r->start_line = r->js.line;
    if (c != '[') {
        r->start_bad_line = -1; /* not an array */
        return json_stream_skip(&r->js);
    }
    if (json_stream_begin(&r->js) != 0)
        return -1;
    int rc;
    while ((rc = json_stream_next(&r->js, NULL)) == 1) {
        double x;
        int line, n = read_number(r, &x, &line);
        if (n < 0)
            return -1;
        if (n == 1) {
            if (!r->start_bad_line)
                r->start_bad_line = line;
            if (json_stream_skip(&r->js) != 0)
                return -1;
            x = 0.0;
        }
        if (grow((void **)&r->m->start, &r->start_cap, r->start_count + 1, sizeof(double)) != 0)
            return sfail(r, r->start_line, "out of memory", NULL);
        r->m->start[r->start_count++] = x;
    }
    return rc;
}

static int read_names(reader_t *r, names_t *n)
{
    if (n->seen)
        return json_stream_skip(&r->js);
    n->seen = 1;
    int c = json_stream_peek(&r->js);
    n->line = r->js.line;
    if (c != '[') {
        n->bad_line = -1;
        return json_stream_skip(&r->js);
    }
    if (json_stream_begin(&r->js) != 0)
        return -1;
    int rc;
    while ((rc = json_stream_next(&r->js, NULL)) == 1) {
        c = json_stream_peek(&r->js);
        int line = r->js.line;
        char *copy = NULL;
        if (c == '"') {
            const char *s;
            if (json_stream_string(&r->js, &s) != 0)
                return -1;
            copy = strdup(s);
            if (!copy)
                return sfail(r, n->line, "out of memory", NULL);
        } else {
            if (!n->bad_line)
                n->bad_line = line;
            if (json_stream_skip(&r->js) != 0)
                return -1;
        }
        size_t cap = (size_t)n->cap;
        if (grow((void **)&n->items, &cap, (size_t)n->count + 1, sizeof(char *)) != 0 ||
            cap > INT32_MAX) {
            free(copy);
            return sfail(r, n->line, "out of memory", NULL);
        }
        n->cap = (int)cap;
        n->items[n->count++] = copy;
    }
    return rc;
}

/* Per outcome, what the tree reader checked after the row's s and a: the
 * first such error of a row is held until those have been checked. */
typedef struct pending {
    int line;
    const char *what, *detail;
} pending_t;

static void pend(pending_t *p, int line, const char *what, const char *detail)
{
    if (!p->what) {
        p->line = line;
        p->what = what;
        p->detail = detail;
    }
}

static int reserve_outcome(reader_t *r)
{
    mdp_file_t *m = r->m;
    size_t need = (size_t)m->num_outcomes + 1;
    if (need <= r->out_cap)
        return 0;
    size_t nc = r->out_cap ? r->out_cap * 2 : 1024, K = (size_t)m->num_features;
    int32_t *next = realloc(m->outcome_next, nc * sizeof(int32_t));
    if (next)
        m->outcome_next = next;
    double *prob = realloc(m->outcome_prob, nc * sizeof(double));
    if (prob)
        m->outcome_prob = prob;
    double *phi = realloc(m->outcome_phi, nc * K * sizeof(double));
    if (phi)
        m->outcome_phi = phi;
    if (!next || !prob || !phi)
        return -1;
    r->out_cap = nc;
    return 0;
}

/* "phi": at most K numbers into dst; *count counts every entry. */
static int read_phi(reader_t *r, double *dst, int *count, int *bad_line)
{
    const int K = r->m->num_features;
    size_t n_read = 0;
    int rc = json_stream_number_array(&r->js, dst, (size_t)K, &n_read);
    *count = n_read > (size_t)INT32_MAX ? INT32_MAX : (int)n_read;
    if (rc != 1)
        return rc;
    for (;;) { /* an entry that is not a number came: the rest one by one */
        double x;
        int line, n = read_number(r, &x, &line);
        if (n < 0)
            return -1;
        if (n == 1) {
            if (!*bad_line)
                *bad_line = line;
            if (json_stream_skip(&r->js) != 0)
                return -1;
        } else if (*count < K) {
            dst[*count] = x;
        }
        if (*count < INT32_MAX)
            ++*count;
        rc = json_stream_next(&r->js, NULL);
        if (rc != 1)
            return rc;
    }
}

static int phi_shape_fail(reader_t *r, int line)
{
    char msg[96];
    snprintf(msg, sizeof(msg), "'phi' must be an array of %d numbers", r->m->num_features);
    return sfail(r, line, msg, NULL);
}

static int read_outcome(reader_t *r, pending_t *pe, double *psum)
{
    mdp_file_t *m = r->m;
    if (m->num_outcomes == INT32_MAX)
        return sfail(r, r->tr_line, "too many outcomes", NULL);
    if (reserve_outcome(r) != 0)
        return sfail(r, r->tr_line, "out of memory", NULL);
    const int K = m->num_features, k = m->num_outcomes;
    int c = json_stream_peek(&r->js), line = r->js.line;
    if (c != '{')
        return r->js.failed ? -1 : phi_shape_fail(r, line);
    if (json_stream_begin(&r->js) != 0)
        return -1;
    int next_seen = 0, next_line = 0, next_num = 0, p_seen = 0, p_line = 0, p_num = 0;
    int phi_seen = 0, phi_line = 0, phi_array = 0, phi_count = 0, phi_bad = 0;
    double next = 0.0, p = 0.0;
    const char *key;
    int rc;
    while ((rc = json_stream_next(&r->js, &key)) == 1) {
        int n = 0;
        if (!next_seen && strcmp(key, "next") == 0) {
            next_seen = 1;
            n = read_number(r, &next, &next_line);
            next_num = n == 0;
        } else if (!p_seen && strcmp(key, "p") == 0) {
            p_seen = 1;
            n = read_number(r, &p, &p_line);
            p_num = n == 0;
        } else if (!phi_seen && strcmp(key, "phi") == 0) {
            phi_seen = 1;
            c = json_stream_peek(&r->js);
            phi_line = r->js.line;
            if (c == '[') {
                phi_array = 1;
                n = read_phi(r, &m->outcome_phi[(size_t)k * K], &phi_count, &phi_bad);
            } else {
                n = 1;
            }
        } else {
            n = 1;
        }
        if (n < 0 || (n == 1 && json_stream_skip(&r->js) != 0))
            return -1;
    }
    if (rc != 0)
        return -1;
    if (!phi_seen || !phi_array || phi_count != K)
        return phi_shape_fail(r, phi_seen ? phi_line : line);
    if (!next_seen)
        pend(pe, line, "missing key", "next");
    else if (!next_num || !is_int_in(next, 0, m->num_states - 1))
        pend(pe, next_line, "not an integer in range:", "next");
    if (!p_seen || !p_num || p < 0.0 || p > 1.0)
        pend(pe, p_seen ? p_line : line, "\"p\" must be a probability", NULL);
    if (phi_bad)
        pend(pe, phi_bad, "not a number in", "phi");
    m->outcome_next[k] = (int32_t)(next_num ? next : 0);
    m->outcome_prob[k] = p;
    *psum += p;
    m->num_outcomes++;
    return 0;
}

/* One value of the row's member read as an integer: seen, line, is_number. */
typedef struct row_int {
    int seen, line, num;
    double value;
} row_int_t;

static int check_row_int(reader_t *r, const row_int_t *v, int row_line, const char *key, long hi,
                         int32_t *out)
{
    if (!v->seen)
        return sfail(r, row_line, "missing key", key);
    if (!v->num || !is_int_in(v->value, 0, hi))
        return sfail(r, v->line, "not an integer in range:", key);
    *out = (int32_t)v->value;
    return 0;
}

static int read_row(reader_t *r)
{
    mdp_file_t *m = r->m;
    int c = json_stream_peek(&r->js), line = r->js.line;
    const char *no_outcomes = "transition needs a non-empty \"outcomes\" array";
    if (c != '{')
        return r->js.failed ? -1 : sfail(r, line, no_outcomes, NULL);
    if (json_stream_begin(&r->js) != 0)
        return -1;
    row_int_t s = {0, 0, 0, 0.0}, a = {0, 0, 0, 0.0};
    int out_seen = 0, out_count = 0, rc;
    int32_t first = m->num_outcomes;
    pending_t pe = {0, NULL, NULL};
    double psum = 0.0;
    const char *key;
    while ((rc = json_stream_next(&r->js, &key)) == 1) {
        row_int_t *v = NULL;
        if (!s.seen && strcmp(key, "s") == 0)
            v = &s;
        else if (!a.seen && strcmp(key, "a") == 0)
            v = &a;
        if (v) {
            v->seen = 1;
            int n = read_number(r, &v->value, &v->line);
            v->num = n == 0;
            if (n < 0 || (n == 1 && json_stream_skip(&r->js) != 0))
                return -1;
        } else if (!out_seen && strcmp(key, "outcomes") == 0) {
            out_seen = 1;
            if (json_stream_peek(&r->js) != '[') {
                out_count = -1;
                if (json_stream_skip(&r->js) != 0)
                    return -1;
                continue;
            }
            if (json_stream_begin(&r->js) != 0)
                return -1;
            int orc;
            while ((orc = json_stream_next(&r->js, NULL)) == 1) {
                if (read_outcome(r, &pe, &psum) != 0)
                    return -1;
                out_count++;
            }
            if (orc != 0)
                return -1;
        } else if (json_stream_skip(&r->js) != 0) {
            return -1;
        }
    }
    if (rc != 0)
        return -1;
    if (out_count <= 0)
        return sfail(r, line, no_outcomes, NULL);
    mdp_file_row_t row = {0, 0, first, out_count};
    if (check_row_int(r, &s, line, "s", m->num_states - 1, &row.state) ||
        check_row_int(r, &a, line, "a", m->num_actions - 1, &row.action))
        return -1;
    if (m->num_rows > 0) {
        const mdp_file_row_t *prev = &m->rows[m->num_rows - 1];
        if (row.state < prev->state || (row.state == prev->state && row.action <= prev->action))
            return sfail(r, line, "transitions must be sorted by state then action, without repeats",
                         NULL);
    }
    if (pe.what)
        return sfail(r, pe.line, pe.what, pe.detail);
    if (fabs(psum - 1.0) > 1e-9)
        return sfail(r, line, "outcome probabilities do not sum to 1", NULL);
    if (grow((void **)&m->rows, &r->rows_cap, (size_t)m->num_rows + 1, sizeof(mdp_file_row_t)) != 0)
        return sfail(r, line, "out of memory", NULL);
    m->rows[m->num_rows++] = row;
    return 0;
}

static int read_transitions(reader_t *r)
{
    int c = json_stream_peek(&r->js);
    r->tr_line = r->js.line;
    if (c != '[')
        return r->js.failed ? -1 : sfail(r, r->tr_line, "\"transitions\" must be an array", NULL);
    if (json_stream_begin(&r->js) != 0)
        return -1;
    int rc;
    while ((rc = json_stream_next(&r->js, NULL)) == 1)
        if (read_row(r) != 0)
            return -1;
    return rc;
}

static int read_root_member(reader_t *r, const char *key)
{
    for (int i = 0; i < NUM_SCALARS; ++i)
        if (strcmp(key, kScalarKeys[i]) == 0)
            return read_scalar(r, i);
    if (strcmp(key, "start") == 0)
        return read_start(r);
    for (int i = 0; i < 3; ++i)
        if (strcmp(key, kNameKeys[i]) == 0)
            return read_names(r, &r->names[i]);
    if (strcmp(key, "transitions") == 0 && !r->tr_seen) {
        r->tr_seen = 1;
        if (check_header(r, 1) != 0)
            return -1;
        if (r->header_done) {
            r->tr_done = 1;
            return read_transitions(r);
        }
        /* Sizes not known yet: read it again at the end. */
        json_stream_peek(&r->js);
        json_stream_tell(&r->js, &r->tr_pos);
        r->tr_line = r->js.line;
    }
    return json_stream_skip(&r->js);
}

/* 0, or -1 with r->sem_failed set (semantic) or not (syntax, in js.error). */
static int read_document(reader_t *r)
{
    int c = json_stream_peek(&r->js);
    r->root_line = r->js.line;
    if (c != '{')
        return r->js.failed ? -1 : sfail(r, r->root_line, "top level must be an object", NULL);
    if (json_stream_begin(&r->js) != 0)
        return -1;
    const char *key;
    int rc;
    while ((rc = json_stream_next(&r->js, &key)) == 1) {
        /* Keys are compared after the value's string buffer may be reused. */
        char k[32];
        size_t n = strlen(key);
        if (n >= sizeof(k))
            n = 0; /* longer than any key of the format */
        memcpy(k, key, n);
        k[n] = '\0';
        if (read_root_member(r, k) != 0)
            return -1;
    }
    if (rc != 0 || json_stream_finish(&r->js) != 0)
        return -1;
    if (check_header(r, 0) != 0)
        return -1;
    if (!r->tr_seen)
        return sfail(r, r->root_line, "\"transitions\" must be an array", NULL);
    if (!r->tr_done) {
        if (json_stream_seek(&r->js, &r->tr_pos) != 0)
            return -1;
        return read_transitions(r);
    }
    return 0;
}

static void move_names(names_t *n, char ***out)
{
    if (n->seen && n->bad_line == 0) {
        *out = n->items;
        n->items = NULL;
        n->count = 0;
    }
}

static void free_names(names_t *n)
{
    for (int i = 0; i < n->count; ++i)
        free(n->items[i]);
    free(n->items);
}

int mdp_file_read(const char *path, mdp_file_t *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    reader_t *r = calloc(1, sizeof(reader_t));
    if (!r) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    r->m = out;
    r->err = err;
    r->errlen = errlen;
    int rc = json_stream_open(&r->js, path);
    if (rc == 0) {
        rc = read_document(r);
        /* After a semantic error the rest is still read: a syntax error wins. */
        if (rc != 0 && r->sem_failed && json_stream_finish(&r->js) != 0)
            r->sem_failed = 0;
    }
    if (rc != 0 && !r->sem_failed)
        snprintf(err, errlen, "%s", r->js.error);
    json_stream_close(&r->js);
    if (rc == 0) {
        move_names(&r->names[0], &out->state_names);
        move_names(&r->names[1], &out->action_names);
        move_names(&r->names[2], &out->feature_names);
    }
    for (int i = 0; i < 3; ++i)
        free_names(&r->names[i]);
    free(r);
    if (rc != 0)
        mdp_file_free(out);
    return rc;
}
