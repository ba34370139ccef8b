/* memtirl-sort-table: records SORT_OUTCOME messages as CSV rows, so that the
 * launch script can build the paper's Table 1 from what the executor
 * actually published. One thread; lcm_handle_timeout() on LCM's descriptor,
 * never busy-waiting. */
#include <errno.h>
#include <getopt.h>
#include <lcm/lcm.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "memtirl/proc.h"

#include "memtirl/bus_lcm.h"
#include "memtirl/msg_file.h"
#include "memtirl_learned_model_t.h"
#include "memtirl_sort_outcome_t.h"
#include "memtirl/wire_check.h"

#define MAX_MATCH 64
#define PROG "memtirl-sort-table"

typedef struct table_state {
    FILE *csv;
    /* --match-experts: for each behaviour of the evaluated model, the name of
     * the expert whose policy table agrees with it on the most states. */
    int num_matched;
    char matched[MAX_MATCH][64];
    const char *label;
    int64_t seed;
    int wanted;
    int received;
    int rejected;
} table_state_t;

static int outcome_valid(const memtirl_sort_outcome_t *m)
{
    if (m->tp < 0 || m->fp < 0 || m->fn < 0 || m->tn < 0 || m->batches < 0)
        return 0;
    if (!m->behaviour_name || strchr(m->behaviour_name, ',') || strchr(m->behaviour_name, '\n'))
        return 0;
    return 1;
}

static void record_outcome(table_state_t *st, const memtirl_sort_outcome_t *m)
{
    if (!outcome_valid(m)) {
        st->rejected++;
        fprintf(stderr, "memtirl-sort-table: dropped a malformed SORT_OUTCOME\n");
        return;
    }
    const char *matched = m->behaviour >= 0 && m->behaviour < st->num_matched
                              ? st->matched[m->behaviour]
                              : m->behaviour_name;
    fprintf(st->csv, "%s,%s,%lld,%d,%d,%d,%d,%d,%d,%d,%d,%d,%s,%lld\n", st->label, m->behaviour_name,
            (long long)st->seed, m->behaviour, m->batches, m->tp, m->fp, m->fn, m->tn, m->onions_seen,
            m->failed_actions, m->pick_place_cycles, matched, (long long)m->model_id);
    fflush(st->csv);
    st->received++;
}

/* The tool's one receive gate: the generated wire check runs before LCM's
 * decoder (which trusts the string length it reads). */
static void on_outcome(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    table_state_t *st = user;
    memtirl_wire_error_t err;
    if (memtirl_wire_check_sort_outcome_t(rbuf->data, rbuf->data_size, &err) != MEMTIRL_WIRE_OK) {
        st->rejected++;
        fprintf(stderr, "memtirl-sort-table: dropped a malformed %s: %s\n", channel, err.message);
        return;
    }
    memtirl_sort_outcome_t m;
    if (memtirl_sort_outcome_t_decode(rbuf->data, 0, (int)rbuf->data_size, &m) < 0) {
        st->rejected++;
        fprintf(stderr, "memtirl-sort-table: dropped an undecodable %s\n", channel);
        return;
    }
    record_outcome(st, &m);
    memtirl_sort_outcome_t_decode_cleanup(&m);
}

/* Reads an LCM-encoded learned_model_t file (the shared reader: one size
 * limit, wire-checked). Returns 0, MT_EXIT_NOINPUT (cannot be opened) or
 * MT_EXIT_DATAERR (not a model). */
static int read_model(const char *path, memtirl_learned_model_t *m)
{
    uint8_t *buf = NULL;
    size_t n = 0;
    memtirl_wire_error_t err;
    char why[600];
    memtirl_msg_file_result_t r = memtirl_model_file_read(path, &buf, &n, &err, why, sizeof why);
    if (r != MEMTIRL_MSG_FILE_OK) {
        fprintf(stderr, PROG ": %s\n", why);
        return memtirl_msg_file_exit_code(r);
    }
    int rc = 0;
    if (err.empty_byte_array) { /* LCM's C decoder would memcpy(NULL, p, 0) */
        fprintf(stderr, PROG ": %s: %s is empty\n", path, err.empty_byte_array);
        rc = MT_EXIT_DATAERR;
    } else if (memtirl_learned_model_t_decode(buf, 0, (int)n, m) < 0) {
        fprintf(stderr, PROG ": %s is not an LCM-encoded learned_model_t\n", path);
        rc = MT_EXIT_DATAERR;
    }
    free(buf);
    return rc;
}

/* Sets *count to the number of behaviours in a model file (the executor
 * publishes one SORT_OUTCOME per behaviour). Returns 0 or an exit code. */
static int behaviours_in_model(const char *path, int *count)
{
    memtirl_learned_model_t m;
    const int rc = read_model(path, &m);
    if (rc != 0)
        return rc;
    *count = m.num_behaviours;
    memtirl_learned_model_t_decode_cleanup(&m);
    if (*count < 1) {
        fprintf(stderr, PROG ": %s has no behaviours\n", path);
        return MT_EXIT_DATAERR;
    }
    return 0;
}

/* Names each behaviour of @p model_path after the expert of @p experts_path
 * whose policy agrees with it on the most states. Returns 0 or an exit code. */
static int match_experts(table_state_t *st, const char *model_path, const char *experts_path)
{
    memtirl_learned_model_t m, e;
    int rc = read_model(model_path, &m);
    if (rc != 0)
        return rc;
    if ((rc = read_model(experts_path, &e)) != 0) {
        memtirl_learned_model_t_decode_cleanup(&m);
        return rc;
    }
    st->num_matched = m.num_behaviours < MAX_MATCH ? m.num_behaviours : MAX_MATCH;
    for (int b = 0; b < st->num_matched; ++b) {
        const memtirl_learned_behaviour_t *lb = &m.behaviours[b];
        int best = -1, best_agree = -1;
        for (int x = 0; x < e.num_behaviours; ++x) {
            const memtirl_learned_behaviour_t *eb = &e.behaviours[x];
            int n = lb->num_states < eb->num_states ? lb->num_states : eb->num_states, agree = 0;
            for (int s = 0; s < n; ++s)
                agree += lb->policy[s] >= 0 && lb->policy[s] == eb->policy[s];
            if (agree > best_agree) {
                best_agree = agree;
                best = x;
            }
        }
        snprintf(st->matched[b], sizeof st->matched[b], "%s",
                 best >= 0 && !strchr(e.behaviours[best].name, ',') ? e.behaviours[best].name : "");
    }
    memtirl_learned_model_t_decode_cleanup(&m);
    memtirl_learned_model_t_decode_cleanup(&e);
    return 0;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: memtirl-sort-table --csv FILE --label TEXT [options]\n"
            "Appends one CSV row per SORT_OUTCOME message heard:\n"
            "  label,behaviour_name,seed,behaviour,batches,tp,fp,fn,tn,onions_seen,"
            "failed_actions,pick_place_cycles,matched_expert,model_id\n"
            "(a header is written when FILE is new or empty).\n\n"
            "options:\n"
            "  --csv FILE      output file (appended)\n"
            "  --label TEXT    first column, e.g. \"Expert\" or \"memtirl\" (no commas)\n"
            "  --seed N        third column, an int64 (default 0)\n"
            "  --count N       exit after N outcomes, 0..10^9 (default 0 = until SIGINT/SIGTERM)\n"
            "  --count-from-model FILE\n"
            "                  exit after one outcome per behaviour of the learned_model_t\n"
            "                  in FILE (LCM-encoded bytes)\n"
            "  --match-experts EXPERTS MODEL\n"
            "                  fill matched_expert with the expert of the EXPERTS model file\n"
            "                  whose policy agrees with each behaviour of MODEL on the most\n"
            "                  states (default: the behaviour's own name)\n"
            "  --timeout SEC   give up after SEC seconds, [0, 10^7] (default 0 = never)\n"
            "  --lcm-url URL   LCM provider (default $LCM_DEFAULT_URL; keep ttl=0)\n"
            MEMTIRL_BUS_OPTIONS_HELP
            "  -h, --help      this text\n\n"
            "channels: subscribes SORT_OUTCOME (signed messages only)\n"
            "exit codes:\n"
            "  0    --count outcomes recorded, or (--count 0) stopped by SIGINT/SIGTERM\n"
            "  64   bad command line (unknown option, malformed or out-of-range value;\n"
            "       also a ttl above 0 without --multi-host)\n"
            "  65   a model file is not a learned_model_t with behaviours\n"
            "  66   a model file cannot be read\n"
            "  69   LCM could not be created or its UDP port bound\n"
            "  73   the CSV file cannot be opened for appending\n"
            "  74   writing the CSV or receiving from LCM failed\n"
            "  75   timeout before --count outcomes\n"
            "  78   no bus key given, or the key file was refused (docs/security.md)\n"
            "  130, 143  SIGINT, SIGTERM before --count outcomes\n"
            MT_EXIT_SEE_README "\n");
}

/* What the command line says besides the table state. */
typedef struct table_options {
    const char *url, *csv_path, *key_file;
    int no_auth, multi_host;
    double timeout;
} table_options_t;

/* Reads the options into *o and *st: -1 to go on, otherwise the exit code
 * (the message is printed). */
static int parse_options(int argc, char **argv, table_options_t *o, table_state_t *st)
{
    static const struct option opts[] = {
        {"csv", required_argument, 0, 'o'},   {"label", required_argument, 0, 'l'},
        {"seed", required_argument, 0, 's'},  {"count", required_argument, 0, 'c'},
        {"timeout", required_argument, 0, 't'}, {"lcm-url", required_argument, 0, 'u'},
        {"count-from-model", required_argument, 0, 'm'},
        {"match-experts", required_argument, 0, 'x'},
        {"help", no_argument, 0, 'h'},        {"key-file", required_argument, 0, 'k'},
        {"no-auth", no_argument, 0, 'n'},     {"multi-host", no_argument, 0, 'M'},
        {0, 0, 0, 0}};
    int c, rc;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'o': o->csv_path = optarg; break;
        case 'l': st->label = optarg; break;
        case 's':
            if (mt_opt_int64(PROG, "--seed", optarg, INT64_MIN, INT64_MAX, &st->seed) != 0)
                return MT_EXIT_USAGE;
            break;
        case 'c':
            if (mt_opt_int(PROG, "--count", optarg, 0, 1000000000, &st->wanted) != 0)
                return MT_EXIT_USAGE;
            break;
        case 't':
            if (mt_opt_double(PROG, "--timeout", optarg, 0, 1e7, 0, &o->timeout) != 0)
                return MT_EXIT_USAGE;
            break;
        case 'u': o->url = optarg; break;
        case 'k': o->key_file = optarg; break;
        case 'n': o->no_auth = 1; break;
        case 'M': o->multi_host = 1; break;
        case 'm':
            if ((rc = behaviours_in_model(optarg, &st->wanted)) != 0)
                return rc;
            break;
        case 'x':
            if (optind >= argc) {
                fprintf(stderr, PROG ": --match-experts needs two model files\n");
                return MT_EXIT_USAGE;
            }
            if ((rc = match_experts(st, argv[optind], optarg)) != 0)
                return rc;
            ++optind;
            break;
        case 'h': usage(stdout); return MT_EXIT_OK;
        default: usage(stderr); return MT_EXIT_USAGE;
        }
    }
    if (!o->csv_path || !st->label || strchr(st->label, ',') || optind != argc) {
        fprintf(stderr, "memtirl-sort-table: --csv and --label (without commas) are required\n");
        usage(stderr);
        return MT_EXIT_USAGE;
    }
    return -1;
}

/* Opens the CSV (appending; a header on a new file), the bus auth, LCM with
 * the SORT_OUTCOME subscription, and the signal handlers: -1 when all are
 * set up, otherwise the exit code, with nothing left open. */
static int open_all(const table_options_t *o, table_state_t *st, memtirl_bus_auth_t **auth_out,
                    lcm_t **lcm_out)
{
    st->csv = fopen(o->csv_path, "a");
    if (!st->csv) {
        fprintf(stderr, "memtirl-sort-table: cannot open %s: %s\n", o->csv_path, strerror(errno));
        return MT_EXIT_CANTCREAT;
    }
    if (ftell(st->csv) == 0)
        fprintf(st->csv, "label,behaviour_name,seed,behaviour,batches,tp,fp,fn,tn,onions_seen,"
                         "failed_actions,pick_place_cycles,matched_expert,model_id\n");
    char berr[512];
    if (memtirl_bus_url_check(o->url, o->multi_host, berr, sizeof berr) != 0) {
        fprintf(stderr, "memtirl-sort-table: %s\n", berr);
        fclose(st->csv);
        return MT_EXIT_USAGE;
    }
    memtirl_bus_auth_t *auth = memtirl_bus_auth_from_options(o->key_file, o->no_auth, berr, sizeof berr);
    if (!auth) {
        fprintf(stderr, "memtirl-sort-table: %s\n", berr);
        fclose(st->csv);
        return MT_EXIT_CONFIG;
    }
    memtirl_bus_auth_set_name(auth, "memtirl-sort-table");
    lcm_t *lcm = lcm_create(o->url);
    int rc = -1;
    memtirl_bus_local_t local;
    if (!lcm || lcm_get_fileno(lcm) < 0) {
        fprintf(stderr, "memtirl-sort-table: cannot create LCM for '%s' (bad URL, or its UDP port "
                        "cannot be bound)\n", o->url ? o->url : "(default)");
        rc = MT_EXIT_UNAVAILABLE;
    } else {
        memtirl_bus_subscribe(auth, lcm, "SORT_OUTCOME", on_outcome, st);
        if (!o->multi_host && memtirl_bus_local_only(o->url, &local, berr, sizeof berr) != 0) {
            fprintf(stderr, "memtirl-sort-table: %s\n", berr);
            rc = MT_EXIT_UNAVAILABLE;
        } else if (mt_signals_install() != 0) {
            fprintf(stderr, "memtirl-sort-table: cannot install signal handlers: %s\n", strerror(errno));
            rc = MT_EXIT_OSERR;
        }
    }
    if (rc != -1) {
        if (lcm)
            lcm_destroy(lcm);
        fclose(st->csv);
        memtirl_bus_auth_destroy(auth);
        return rc;
    }
    *auth_out = auth;
    *lcm_out = lcm;
    return -1;
}

/* Records outcomes until --count arrived, --timeout passed or a signal came. */
static int receive(table_state_t *st, lcm_t *lcm, double timeout)
{
    double deadline = timeout > 0 ? mt_monotonic_s() + timeout : 0;
    int rc = MT_EXIT_OK;
    while (!mt_signals_received() && (st->wanted == 0 || st->received < st->wanted)) {
        if (deadline > 0 && mt_monotonic_s() >= deadline) {
            fprintf(stderr, "memtirl-sort-table: %d of %d outcomes within %.1f s\n", st->received,
                    st->wanted, timeout);
            rc = MT_EXIT_TEMPFAIL;
            break;
        }
        if (lcm_handle_timeout(lcm, 200) < 0) {
            if (mt_signals_received())
                break; /* the signal interrupted select() inside LCM */
            fprintf(stderr, "memtirl-sort-table: LCM receive failed\n");
            rc = MT_EXIT_IOERR;
            break;
        }
    }
    if (rc == MT_EXIT_OK && mt_signals_received() && st->wanted > 0 && st->received < st->wanted)
        rc = mt_signals_exit_code();
    return rc;
}

int main(int argc, char **argv)
{
    table_options_t o;
    memset(&o, 0, sizeof o);
    table_state_t st;
    memset(&st, 0, sizeof st);
    int rc = parse_options(argc, argv, &o, &st);
    if (rc != -1)
        return rc;
    memtirl_bus_auth_t *auth = NULL;
    lcm_t *lcm = NULL;
    if ((rc = open_all(&o, &st, &auth, &lcm)) != -1)
        return rc;
    rc = receive(&st, lcm, o.timeout);
    lcm_destroy(lcm);
    memtirl_bus_auth_destroy(auth);
    if (fclose(st.csv) != 0 && rc == MT_EXIT_OK)
        rc = MT_EXIT_IOERR;
    return rc;
}
