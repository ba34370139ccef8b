/* memtirl-run-digest: prints, in a stable text form, what two runs of the
 * main job with the same seeds must share: every demonstration and model in
 * a learner store (DIR/store.log) and every learned_model_t file given. It
 * leaves out what is wall-clock by nature (utime, seq, learning seconds, the
 * CLI's request id); doubles are printed in hexadecimal, so equal text means
 * equal bits. tests/launch/lockstep_determinism.sh diffs two of these.
 *
 * Single pass, one record in memory at a time; every payload goes through
 * the generated wire check before a decoder runs. */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "memtirl/proc.h"
#include "memtirl/wire_check.h"
#include "memtirl_demonstration_t.h"
#include "memtirl_learned_model_t.h"

#define PROG "memtirl-run-digest"
#define REC_MAGIC 0x4345524du /* "MREC", learner/daemon store.hpp */
#define REC_DEMO 1u
#define REC_MODEL 2u
#define REC_MAX (4u << 20)

static uint32_t get32(const uint8_t *p) { return p[0] | p[1] << 8 | p[2] << 16 | (uint32_t)p[3] << 24; }

static int print_model(const uint8_t *buf, size_t len, const char *where)
{
    memtirl_wire_error_t err;
    if (memtirl_wire_check_learned_model_t(buf, len, &err) != MEMTIRL_WIRE_OK) {
        fprintf(stderr, PROG ": %s: not a learned_model_t: %s\n", where, err.message);
        return -1;
    }
    memtirl_learned_model_t m;
    if (memtirl_learned_model_t_decode(buf, 0, (int)len, &m) < 0) {
        fprintf(stderr, PROG ": %s: does not decode\n", where);
        return -1;
    }
    printf("model %lld method %s status %d iterations %d objective %a ile %d %a %a behaviours %d demos %d\n",
           (long long)m.model_id, m.method, m.status, m.iterations, m.objective, m.has_ile, m.ile, m.ile_pct,
           m.num_behaviours, m.num_demos);
    for (int b = 0; b < m.num_behaviours; ++b) {
        const memtirl_learned_behaviour_t *x = &m.behaviours[b];
        printf("  behaviour %d %s mixture %a assigned %d weights", b, x->name, x->mixture_weight, x->num_assigned);
        for (int f = 0; f < x->num_features; ++f)
            printf(" %a", x->weights[f]);
        printf("\n  policy");
        for (int s = 0; s < x->num_states; ++s)
            printf(" %d", x->policy[s]);
        printf("\n");
    }
    printf("  assignment");
    for (int i = 0; i < m.num_demos; ++i)
        printf(" %lld:%d", (long long)m.demo_ids[i], m.assignment[i]);
    printf("\n");
    memtirl_learned_model_t_decode_cleanup(&m);
    return 0;
}

static int print_demo(const uint8_t *buf, size_t len, const char *where)
{
    memtirl_wire_error_t err;
    if (memtirl_wire_check_demonstration_t(buf, len, &err) != MEMTIRL_WIRE_OK) {
        fprintf(stderr, PROG ": %s: not a demonstration_t: %s\n", where, err.message);
        return -1;
    }
    memtirl_demonstration_t d;
    if (memtirl_demonstration_t_decode(buf, 0, (int)len, &d) < 0) {
        fprintf(stderr, PROG ": %s: does not decode\n", where);
        return -1;
    }
    printf("demo %lld sender %lld steps %d:", (long long)d.demo_id, (long long)d.sender_id, d.num_actions);
    for (int i = 0; i < d.num_actions; ++i)
        printf(" %d -%d->", d.states[i], d.actions[i]);
    printf(" %d\n", d.states[d.num_actions]);
    memtirl_demonstration_t_decode_cleanup(&d);
    return 0;
}

static int digest_store(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, PROG ": cannot open %s\n", path);
        return MT_EXIT_NOINPUT;
    }
    uint8_t *buf = malloc(REC_MAX);
    int rc = buf ? MT_EXIT_OK : MT_EXIT_OSERR;
    long long n = 0;
    uint8_t h[16];
    char magic[8];
    if (rc == MT_EXIT_OK && (fread(magic, 1, sizeof magic, f) != sizeof magic || memcmp(magic, "MTIRLST1", 8))) {
        fprintf(stderr, PROG ": %s is not a learner store (no MTIRLST1 magic)\n", path);
        rc = MT_EXIT_DATAERR;
    }
    while (rc == MT_EXIT_OK && fread(h, 1, sizeof h, f) == sizeof h) {
        const uint32_t type = get32(h + 4), len = get32(h + 8);
        char where[64];
        snprintf(where, sizeof where, "record %lld", n++);
        if (get32(h) != REC_MAGIC || len > REC_MAX || fread(buf, 1, len, f) != len) {
            fprintf(stderr, PROG ": %s: %s is damaged\n", path, where);
            rc = MT_EXIT_DATAERR;
        } else if (type == REC_DEMO) {
            rc = print_demo(buf, len, where) ? MT_EXIT_DATAERR : MT_EXIT_OK;
        } else if (type == REC_MODEL) {
            rc = print_model(buf, len, where) ? MT_EXIT_DATAERR : MT_EXIT_OK;
        } else {
            printf("record type %u, %u bytes\n", type, len);
        }
    }
    free(buf);
    fclose(f);
    return rc;
}

static int digest_model_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, PROG ": cannot open %s\n", path);
        return MT_EXIT_NOINPUT;
    }
    uint8_t *buf = malloc(REC_MAX);
    size_t len = buf ? fread(buf, 1, REC_MAX, f) : 0;
    fclose(f);
    int rc = !buf ? MT_EXIT_OSERR : print_model(buf, len, path) ? MT_EXIT_DATAERR : MT_EXIT_OK;
    free(buf);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc < 3 || (argc - 1) % 2 != 0) {
        fprintf(argc == 2 && !strcmp(argv[1], "--help") ? stdout : stderr,
                "usage: " PROG " (--store DIR/store.log | --model FILE)...\n"
                "Prints every demonstration and model of a learner store, or a learned_model_t\n"
                "file, without the wall-clock fields (utime, seq, seconds, request id); doubles\n"
                "in hexadecimal. Exit codes: 0 ok, 64 usage, 65 damaged or malformed input,\n"
                "66 cannot open (README.md, \"Exit codes\").\n");
        return argc == 2 && !strcmp(argv[1], "--help") ? MT_EXIT_OK : MT_EXIT_USAGE;
    }
    for (int i = 1; i < argc; i += 2) {
        int rc;
        if (!strcmp(argv[i], "--store"))
            rc = digest_store(argv[i + 1]);
        else if (!strcmp(argv[i], "--model"))
            rc = digest_model_file(argv[i + 1]);
        else {
            fprintf(stderr, PROG ": unknown option '%s'\n", argv[i]);
            return MT_EXIT_USAGE;
        }
        if (rc != MT_EXIT_OK)
            return rc;
    }
    return MT_EXIT_OK;
}
