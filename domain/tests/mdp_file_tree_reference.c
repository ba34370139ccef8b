/* The tree-based reader of memtirl-mdp files that mdp_file_read replaced
 * (json.h's document, then checks), kept for tests only: the streaming
 * reader must give the same result and the same error text and line. */
#include "mdp_file_tree_reference.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"

#define MDP_FILE_MAX_BYTES (512u << 20)
#define MDP_FILE_MAX_STATES 50000000

static char *dup_str(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

/* Reader helpers: each reports "FILE:LINE: what" and returns -1. */
typedef struct reader {
    const char *path;
    char *err;
    size_t errlen;
} reader_t;

static int rfail(reader_t *r, const json_node_t *at, const char *what, const char *detail)
{
    snprintf(r->err, r->errlen, "%s:%d: %s%s%s", r->path, at ? at->line : 0, what,
             detail ? " " : "", detail ? detail : "");
    return -1;
}

static int get_int(reader_t *r, const json_node_t *obj, const char *key, long lo, long hi,
                   int32_t *out)
{
    const json_node_t *n = json_get(obj, key);
    if (!n)
        return rfail(r, obj, "missing key", key);
    if (n->type != JSON_NUMBER || n->number != floor(n->number) || n->number < lo ||
        n->number > hi)
        return rfail(r, n, "not an integer in range:", key);
    *out = (int32_t)n->number;
    return 0;
}

static int get_number_array(reader_t *r, const json_node_t *obj, const char *key, int count,
                            double *out)
{
    const json_node_t *n = json_get(obj, key);
    if (!n)
        return rfail(r, obj, "missing key", key);
    if (n->type != JSON_ARRAY || n->count != count) {
        char msg[96];
        snprintf(msg, sizeof(msg), "'%s' must be an array of %d numbers", key, count);
        return rfail(r, n, msg, NULL);
    }
    for (int i = 0; i < count; ++i) {
        if (n->items[i]->type != JSON_NUMBER)
            return rfail(r, n->items[i], "not a number in", key);
        out[i] = n->items[i]->number;
    }
    return 0;
}

static int get_names(reader_t *r, const json_node_t *obj, const char *key, int count,
                     char ***out)
{
    const json_node_t *n = json_get(obj, key);
    *out = NULL;
    if (!n)
        return 0; /* names are optional */
    if (n->type != JSON_ARRAY || n->count != count)
        return rfail(r, n, "wrong number of entries in", key);
    *out = calloc((size_t)count, sizeof(char *));
    if (!*out)
        return rfail(r, n, "out of memory", NULL);
    for (int i = 0; i < count; ++i) {
        if (n->items[i]->type != JSON_STRING)
            return rfail(r, n->items[i], "not a string in", key);
        (*out)[i] = dup_str(n->items[i]->string);
        if (!(*out)[i])
            return rfail(r, n, "out of memory", NULL);
    }
    return 0;
}

static int check_format(reader_t *r, const json_node_t *root, const char *format)
{
    if (root->type != JSON_OBJECT)
        return rfail(r, root, "top level must be an object", NULL);
    const json_node_t *f = json_get(root, "format");
    if (!f || f->type != JSON_STRING || strcmp(f->string, format) != 0) {
        char msg[96];
        snprintf(msg, sizeof(msg), "\"format\" must be \"%s\"", format);
        return rfail(r, f ? f : root, msg, NULL);
    }
    int32_t version;
    if (get_int(r, root, "version", 1, 1, &version) != 0)
        return -1;
    return 0;
}

static int parse_mdp(reader_t *r, const json_node_t *root, mdp_file_t *m)
{
    if (check_format(r, root, "memtirl-mdp") != 0)
        return -1;
    if (get_int(r, root, "num_states", 1, MDP_FILE_MAX_STATES, &m->num_states) ||
        get_int(r, root, "num_actions", 1, 1024, &m->num_actions) ||
        get_int(r, root, "num_features", 1, 4096, &m->num_features) ||
        get_int(r, root, "horizon", 0, 1000000, &m->horizon))
        return -1;
    const json_node_t *d = json_get(root, "discount");
    if (!d || d->type != JSON_NUMBER || !(d->number > 0.0 && d->number <= 1.0))
        return rfail(r, d ? d : root, "\"discount\" must be a number in (0, 1]", NULL);
    m->discount = d->number;
    if (m->discount == 1.0 && m->horizon < 1)
        return rfail(r, json_get(root, "horizon"),
                     "discount 1 needs a finite \"horizon\" of at least 1 step", NULL);
    /* Sizes are checked against what the file really holds before anything
     * is allocated, so that a few bytes claiming 50 million states or 4096
     * features cannot make the reader allocate gigabytes. */
    const json_node_t *start_node = json_get(root, "start");
    if (!start_node)
        return rfail(r, root, "missing key", "start");
    if (start_node->type != JSON_ARRAY || start_node->count != m->num_states) {
        char msg[96];
        snprintf(msg, sizeof(msg), "'start' must be an array of %d numbers", m->num_states);
        return rfail(r, start_node, msg, NULL);
    }
    m->start = malloc(sizeof(double) * (size_t)m->num_states);
    if (!m->start)
        return rfail(r, root, "out of memory", NULL);
    if (get_number_array(r, root, "start", m->num_states, m->start) != 0)
        return -1;
    double total = 0.0;
    for (int s = 0; s < m->num_states; ++s) {
        if (m->start[s] < 0.0 || m->start[s] > 1.0)
            return rfail(r, json_get(root, "start"), "start probability outside [0, 1]", NULL);
        total += m->start[s];
    }
    if (fabs(total - 1.0) > 1e-9)
        return rfail(r, json_get(root, "start"), "start probabilities do not sum to 1", NULL);
    if (get_names(r, root, "state_names", m->num_states, &m->state_names) ||
        get_names(r, root, "action_names", m->num_actions, &m->action_names) ||
        get_names(r, root, "feature_names", m->num_features, &m->feature_names))
        return -1;
    const json_node_t *tr = json_get(root, "transitions");
    if (!tr || tr->type != JSON_ARRAY)
        return rfail(r, tr ? tr : root, "\"transitions\" must be an array", NULL);
    size_t total_out = 0;
    for (int i = 0; i < tr->count; ++i) {
        const json_node_t *o = json_get(tr->items[i], "outcomes");
        if (!o || o->type != JSON_ARRAY || o->count == 0)
            return rfail(r, tr->items[i], "transition needs a non-empty \"outcomes\" array", NULL);
        for (int j = 0; j < o->count; ++j) {
            const json_node_t *phi = json_get(o->items[j], "phi");
            if (!phi || phi->type != JSON_ARRAY || phi->count != m->num_features) {
                char msg[96];
                snprintf(msg, sizeof(msg), "'phi' must be an array of %d numbers", m->num_features);
                return rfail(r, phi ? phi : o->items[j], msg, NULL);
            }
        }
        total_out += (size_t)o->count;
    }
    if (total_out > (size_t)INT32_MAX)
        return rfail(r, tr, "too many outcomes", NULL);
    m->num_rows = tr->count;
    size_t nrows = tr->count > 0 ? (size_t)tr->count : 1;
    m->rows = malloc(sizeof(mdp_file_row_t) * nrows);
    m->outcome_next = malloc(sizeof(int32_t) * (total_out ? total_out : 1));
    m->outcome_prob = malloc(sizeof(double) * (total_out ? total_out : 1));
    m->outcome_phi = malloc(sizeof(double) * (total_out ? total_out : 1) * (size_t)m->num_features);
    if (!m->rows || !m->outcome_next || !m->outcome_prob || !m->outcome_phi)
        return rfail(r, tr, "out of memory", NULL);
    int32_t k = 0;
    for (int i = 0; i < tr->count; ++i) {
        const json_node_t *t = tr->items[i];
        mdp_file_row_t *row = &m->rows[i];
        if (get_int(r, t, "s", 0, m->num_states - 1, &row->state) ||
            get_int(r, t, "a", 0, m->num_actions - 1, &row->action))
            return -1;
        if (i > 0) {
            const mdp_file_row_t *prev = &m->rows[i - 1];
            if (row->state < prev->state ||
                (row->state == prev->state && row->action <= prev->action))
                return rfail(r, t, "transitions must be sorted by state then action, without repeats",
                             NULL);
        }
        const json_node_t *o = json_get(t, "outcomes");
        row->first_outcome = k;
        row->num_outcomes = o->count;
        double psum = 0.0;
        for (int j = 0; j < o->count; ++j, ++k) {
            const json_node_t *oc = o->items[j];
            if (get_int(r, oc, "next", 0, m->num_states - 1, &m->outcome_next[k]))
                return -1;
            const json_node_t *p = json_get(oc, "p");
            if (!p || p->type != JSON_NUMBER || p->number < 0.0 || p->number > 1.0)
                return rfail(r, p ? p : oc, "\"p\" must be a probability", NULL);
            m->outcome_prob[k] = p->number;
            psum += p->number;
            if (get_number_array(r, oc, "phi", m->num_features,
                                 &m->outcome_phi[(size_t)k * m->num_features]))
                return -1;
        }
        if (fabs(psum - 1.0) > 1e-9)
            return rfail(r, t, "outcome probabilities do not sum to 1", NULL);
    }
    m->num_outcomes = k;
    return 0;
}

/* Reads @p path as JSON and hands the document to @p parse; the document is
 * freed whatever happens. */
static int read_json_file(const char *path, char *err, size_t errlen,
                          int (*parse)(reader_t *, const json_node_t *, void *), void *out)
{
    char *text = json_read_file(path, MDP_FILE_MAX_BYTES, err, errlen);
    if (!text)
        return -1;
    json_doc_t doc;
    char jerr[160];
    int rc = json_parse(text, &doc, jerr, sizeof(jerr));
    free(text);
    if (rc != 0) {
        snprintf(err, errlen, "%s:%s", path, jerr);
        return -1;
    }
    reader_t r = {path, err, errlen};
    rc = parse(&r, doc.root, out);
    json_free(&doc);
    return rc;
}

static int parse_mdp_any(reader_t *r, const json_node_t *root, void *out)
{
    return parse_mdp(r, root, out);
}

int mdp_file_read_tree(const char *path, mdp_file_t *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    int rc = read_json_file(path, err, errlen, parse_mdp_any, out);
    if (rc != 0)
        mdp_file_free(out);
    return rc;
}
