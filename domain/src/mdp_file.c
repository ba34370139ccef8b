/* The language-neutral MDP and trajectory files (JSON; docs/mdp.md). */
#include "memtirl/mdp_file.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"
#include "memtirl/onion_mdp.h"

#define MDP_FILE_MAX_BYTES (512u << 20)

static char *dup_str(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

static void free_names(char **names, int n)
{
    if (!names)
        return;
    for (int i = 0; i < n; ++i)
        free(names[i]);
    free(names);
}

void mdp_file_free(mdp_file_t *m)
{
    if (!m)
        return;
    free(m->start);
    free(m->rows);
    free(m->outcome_next);
    free(m->outcome_prob);
    free(m->outcome_phi);
    free_names(m->state_names, m->num_states);
    free_names(m->action_names, m->num_actions);
    free_names(m->feature_names, m->num_features);
    memset(m, 0, sizeof(*m));
}

int mdp_file_from_onion(mdp_file_t *m, const double *start, double discount, int32_t horizon)
{
    return mdp_file_from_onion_with(m, start, discount, horizon, NULL);
}

int mdp_file_from_onion_with(mdp_file_t *m, const double *start, double discount, int32_t horizon,
                             const om_params_t *params)
{
    memset(m, 0, sizeof(*m));
    m->num_states = OM_NUM_STATES;
    m->num_actions = OM_NUM_ACTIONS;
    m->num_features = OM_NUM_FEATURES;
    m->discount = discount;
    m->horizon = horizon;
    int max_rows = OM_NUM_STATES * OM_NUM_ACTIONS, max_out = max_rows * OM_MAX_OUTCOMES;
    m->start = malloc(sizeof(double) * OM_NUM_STATES);
    m->rows = malloc(sizeof(mdp_file_row_t) * (size_t)max_rows);
    m->outcome_next = malloc(sizeof(int32_t) * (size_t)max_out);
    m->outcome_prob = malloc(sizeof(double) * (size_t)max_out);
    m->outcome_phi = malloc(sizeof(double) * (size_t)max_out * OM_NUM_FEATURES);
    m->state_names = calloc(OM_NUM_STATES, sizeof(char *));
    m->action_names = calloc(OM_NUM_ACTIONS, sizeof(char *));
    m->feature_names = calloc(OM_NUM_FEATURES, sizeof(char *));
    if (!m->start || !m->rows || !m->outcome_next || !m->outcome_prob || !m->outcome_phi ||
        !m->state_names || !m->action_names || !m->feature_names) {
        mdp_file_free(m);
        return -1;
    }
    memcpy(m->start, start, sizeof(double) * OM_NUM_STATES);
    for (int s = 0; s < OM_NUM_STATES; ++s) {
        char buf[128];
        m->state_names[s] = dup_str(om_state_name(s, buf, sizeof(buf)));
        for (int a = 0; a < OM_NUM_ACTIONS; ++a) {
            om_outcome_t out[OM_MAX_OUTCOMES];
            int n = om_transition_with(params, s, a, out);
            if (n < 0)
                continue;
            mdp_file_row_t *r = &m->rows[m->num_rows++];
            r->state = s;
            r->action = a;
            r->first_outcome = m->num_outcomes;
            r->num_outcomes = n;
            for (int i = 0; i < n; ++i) {
                int k = m->num_outcomes++;
                m->outcome_next[k] = out[i].next_state;
                m->outcome_prob[k] = out[i].prob;
                om_features(s, a, out[i].next_state, &m->outcome_phi[(size_t)k * OM_NUM_FEATURES]);
            }
        }
    }
    for (int a = 0; a < OM_NUM_ACTIONS; ++a)
        m->action_names[a] = dup_str(om_action_name(a));
    for (int k = 0; k < OM_NUM_FEATURES; ++k)
        m->feature_names[k] = dup_str(om_feature_name(k));
    return 0;
}

static void write_json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; ++s) {
        if (*s == '"' || *s == '\\')
            fputc('\\', f);
        if ((unsigned char)*s < 0x20)
            fprintf(f, "\\u%04x", (unsigned char)*s);
        else
            fputc(*s, f);
    }
    fputc('"', f);
}

static void write_names(FILE *f, const char *key, char **names, int n)
{
    if (!names)
        return;
    fprintf(f, "  \"%s\": [", key);
    for (int i = 0; i < n; ++i) {
        if (i)
            fputs(", ", f);
        write_json_string(f, names[i] ? names[i] : "");
    }
    fputs("],\n", f);
}

int mdp_file_write(const char *path, const mdp_file_t *m, char *err, size_t errlen)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        snprintf(err, errlen, "%s: cannot create: %s", path, strerror(errno));
        return -1;
    }
    fprintf(f, "{\n  \"format\": \"memtirl-mdp\",\n  \"version\": 1,\n");
    fprintf(f, "  \"num_states\": %d,\n  \"num_actions\": %d,\n  \"num_features\": %d,\n",
            m->num_states, m->num_actions, m->num_features);
    fprintf(f, "  \"discount\": %.17g,\n  \"horizon\": %d,\n", m->discount, m->horizon);
    write_names(f, "state_names", m->state_names, m->num_states);
    write_names(f, "action_names", m->action_names, m->num_actions);
    write_names(f, "feature_names", m->feature_names, m->num_features);
    fputs("  \"start\": [", f);
    for (int s = 0; s < m->num_states; ++s)
        fprintf(f, "%s%.17g", s ? ", " : "", m->start[s]);
    fputs("],\n  \"transitions\": [\n", f);
    for (int r = 0; r < m->num_rows; ++r) {
        const mdp_file_row_t *row = &m->rows[r];
        fprintf(f, "    {\"s\": %d, \"a\": %d, \"outcomes\": [", row->state, row->action);
        for (int i = 0; i < row->num_outcomes; ++i) {
            int k = row->first_outcome + i;
            fprintf(f, "%s{\"next\": %d, \"p\": %.17g, \"phi\": [", i ? ", " : "",
                    m->outcome_next[k], m->outcome_prob[k]);
            for (int j = 0; j < m->num_features; ++j)
                fprintf(f, "%s%.17g", j ? ", " : "", m->outcome_phi[(size_t)k * m->num_features + j]);
            fputs("]}", f);
        }
        fprintf(f, "]}%s\n", r + 1 < m->num_rows ? "," : "");
    }
    fputs("  ]\n}\n", f);
    if (fclose(f) != 0) {
        snprintf(err, errlen, "%s: write failed: %s", path, strerror(errno));
        return -1;
    }
    return 0;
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

void mdp_trajectories_free(mdp_trajectory_set_t *set)
{
    if (!set)
        return;
    for (int i = 0; i < set->count; ++i) {
        free(set->items[i].states);
        free(set->items[i].actions);
    }
    free(set->items);
    memset(set, 0, sizeof(*set));
}

int mdp_trajectories_write(const char *path, const mdp_trajectory_set_t *set, char *err,
                           size_t errlen)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        snprintf(err, errlen, "%s: cannot create: %s", path, strerror(errno));
        return -1;
    }
    fprintf(f, "{\n  \"format\": \"memtirl-trajectories\",\n  \"version\": 1,\n"
               "  \"trajectories\": [\n");
    for (int i = 0; i < set->count; ++i) {
        const mdp_trajectory_t *t = &set->items[i];
        fprintf(f, "    {\"id\": %lld, \"label\": %d, \"states\": [", (long long)t->id, t->label);
        for (int j = 0; j < t->num_steps + (t->ends_on_action ? 0 : 1); ++j)
            fprintf(f, "%s%d", j ? ", " : "", t->states[j]);
        fputs("], \"actions\": [", f);
        for (int j = 0; j < t->num_steps; ++j)
            fprintf(f, "%s%d", j ? ", " : "", t->actions[j]);
        fprintf(f, "]}%s\n", i + 1 < set->count ? "," : "");
    }
    fputs("  ]\n}\n", f);
    if (fclose(f) != 0) {
        snprintf(err, errlen, "%s: write failed: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

static int read_int_array(reader_t *r, const json_node_t *n, const char *key, int32_t *out)
{
    for (int i = 0; i < n->count; ++i) {
        const json_node_t *x = n->items[i];
        if (x->type != JSON_NUMBER || x->number != floor(x->number) || fabs(x->number) > 2e9)
            return rfail(r, x, "not an integer in", key);
        out[i] = (int32_t)x->number;
    }
    return 0;
}

static int parse_trajectories(reader_t *r, const json_node_t *root, mdp_trajectory_set_t *set)
{
    if (check_format(r, root, "memtirl-trajectories") != 0)
        return -1;
    const json_node_t *ts = json_get(root, "trajectories");
    if (!ts || ts->type != JSON_ARRAY)
        return rfail(r, ts ? ts : root, "\"trajectories\" must be an array", NULL);
    set->items = calloc((size_t)(ts->count ? ts->count : 1), sizeof(mdp_trajectory_t));
    if (!set->items)
        return rfail(r, ts, "out of memory", NULL);
    for (int i = 0; i < ts->count; ++i) {
        const json_node_t *t = ts->items[i];
        mdp_trajectory_t *tr = &set->items[i];
        set->count = i + 1;
        const json_node_t *id = json_get(t, "id");
        /* Beyond 2^53 a JSON number no longer names one integer, and a cast
         * of a double outside int64_t is undefined behaviour. */
        if (!id || id->type != JSON_NUMBER || id->number != floor(id->number) ||
            fabs(id->number) > 9007199254740992.0)
            return rfail(r, id ? id : t, "\"id\" must be an integer of magnitude at most 2^53",
                         NULL);
        tr->id = (int64_t)id->number;
        const json_node_t *label = json_get(t, "label");
        tr->label = -1;
        if (label) {
            if (label->type != JSON_NUMBER || label->number != floor(label->number) ||
                label->number < -1.0 || label->number > 2147483647.0)
                return rfail(r, label, "\"label\" must be -1 or a behaviour index", NULL);
            tr->label = (int32_t)label->number;
        }
        const json_node_t *st = json_get(t, "states"), *ac = json_get(t, "actions");
        if (!st || st->type != JSON_ARRAY || !ac || ac->type != JSON_ARRAY)
            return rfail(r, t, "trajectory needs \"states\" and \"actions\" arrays", NULL);
        /* A trajectory may end on an action whose outcome was not recorded. */
        if (st->count != ac->count + 1 && !(st->count == ac->count && ac->count > 0))
            return rfail(r, t, "\"states\" must have one entry more than \"actions\" (or as many, when the last action has no recorded next state)", NULL);
        tr->num_steps = ac->count;
        tr->ends_on_action = st->count == ac->count;
        tr->line = t->line;
        tr->states = malloc(sizeof(int32_t) * (size_t)st->count);
        tr->actions = malloc(sizeof(int32_t) * (size_t)(ac->count ? ac->count : 1));
        if (!tr->states || !tr->actions)
            return rfail(r, t, "out of memory", NULL);
        if (read_int_array(r, st, "states", tr->states) || read_int_array(r, ac, "actions", tr->actions))
            return -1;
    }
    return 0;
}

static int parse_trajectories_any(reader_t *r, const json_node_t *root, void *out)
{
    return parse_trajectories(r, root, out);
}

int mdp_trajectories_read(const char *path, mdp_trajectory_set_t *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    int rc = read_json_file(path, err, errlen, parse_trajectories_any, out);
    if (rc != 0)
        mdp_trajectories_free(out);
    return rc;
}
