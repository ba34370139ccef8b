/* memtirl-log-decode --dump: prints the events of an LCM log as JSON lines,
 * one object per event with its log time, channel, type and message. Each
 * event goes through the bus auth layer (trailer checked and stripped) and
 * the generated wire check of the type its fingerprint names before the
 * generated JSON writer reads it, so a dump shows what a receiver accepts;
 * refused events are reported on stderr, never printed. */
#include <getopt.h>
#include <lcm/eventlog.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "memtirl/bus_auth.h"
#include "memtirl/proc/exit.h"
#include "memtirl/wire_check.h"

#define MAX_SELECT 32

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: memtirl-log-decode --dump CHANNEL [--dump CHANNEL ...] [--key-file FILE | --no-auth] LOGFILE\n"
            "       memtirl-log-decode --dump-all [--key-file FILE | --no-auth] LOGFILE\n"
            "Prints the events of the selected channels (exact names, up to %d) as JSON lines:\n"
            "  {\"event\":N,\"log_utime\":T,\"channel\":\"C\",\"type\":\"memtirl.x_t\",\"msg\":{...}}\n"
            "field names as in lcmtypes/*.lcm, arrays as JSON arrays, NaN/infinity as null.\n"
            "Every event is checked like a receiver checks it: bus signature (then stripped)\n"
            "and the generated wire check of its type; a refused event is named on stderr.\n"
            "  --key-file FILE  the run's bus key (default: $MEMTIRL_KEY_FILE)\n"
            "  --no-auth        strip signature trailers without checking them\n"
            "Exit codes: 0 every selected event printed; 1 some selected event was refused,\n"
            "of no memtirl type or badly signed, or none matched; 64 bad command line;\n"
            "66 the log cannot be opened; 78 no bus key (nor --no-auth) or a refused key file.\n"
            "%s\n",
            MAX_SELECT, MT_EXIT_SEE_README);
}

typedef struct dump_opts {
    const char *select[MAX_SELECT];
    int nselect, all, no_auth;
    const char *key_file;
} dump_opts_t;

static int selected(const dump_opts_t *o, const char *channel)
{
    if (o->all)
        return 1;
    for (int i = 0; i < o->nselect; ++i)
        if (strcmp(o->select[i], channel) == 0)
            return 1;
    return 0;
}

static void json_string(const char *s)
{
    putchar('"');
    for (; *s; ++s) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\')
            printf("\\%c", ch);
        else if (ch < 0x20)
            printf("\\u%04x", ch);
        else
            putchar(ch);
    }
    putchar('"');
}

/* Returns 1 when the event was printed, 0 when refused (reason on stderr). */
static int dump_event(memtirl_bus_auth_t *auth, const lcm_eventlog_event_t *ev)
{
    size_t len = (size_t)ev->datalen;
    memtirl_auth_result_t ar = memtirl_bus_auth_check_recorded(auth, ev->channel, ev->data, len, &len);
    if (ar != MEMTIRL_AUTH_OK) {
        fprintf(stderr, "memtirl-log-decode: event %lld (%s): signature refused: %s\n",
                (long long)ev->eventnum, ev->channel, memtirl_auth_result_name(ar));
        return 0;
    }
    const uint8_t *data = ev->data;
    const memtirl_wire_type_t *t = NULL;
    if (len >= 8) {
        uint64_t fp = 0;
        for (int k = 0; k < 8; ++k)
            fp = (fp << 8) | data[k];
        t = memtirl_wire_type_by_fingerprint((int64_t)fp);
    }
    if (!t) {
        fprintf(stderr, "memtirl-log-decode: event %lld (%s): no memtirl type has its fingerprint\n",
                (long long)ev->eventnum, ev->channel);
        return 0;
    }
    memtirl_wire_error_t err;
    if (t->check(data, len, &err) != MEMTIRL_WIRE_OK) {
        fprintf(stderr, "memtirl-log-decode: event %lld (%s): %s\n", (long long)ev->eventnum,
                ev->channel, err.message);
        return 0;
    }
    printf("{\"event\":%lld,\"log_utime\":%lld,\"channel\":", (long long)ev->eventnum,
           (long long)ev->timestamp);
    json_string(ev->channel);
    printf(",\"type\":\"%s\",\"msg\":", t->name);
    t->json(data, stdout);
    fputs("}\n", stdout);
    return 1;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"dump", required_argument, NULL, 'd'}, {"dump-all", no_argument, NULL, 'a'},
        {"key-file", required_argument, NULL, 'k'}, {"no-auth", no_argument, NULL, 'n'},
        {"help", no_argument, NULL, 'h'}, {NULL, 0, NULL, 0}};
    dump_opts_t o;
    memset(&o, 0, sizeof o);
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'd':
            if (o.nselect == MAX_SELECT) {
                fprintf(stderr, "memtirl-log-decode: more than %d --dump channels\n", MAX_SELECT);
                return MT_EXIT_USAGE;
            }
            o.select[o.nselect++] = optarg;
            break;
        case 'a': o.all = 1; break;
        case 'k': o.key_file = optarg; break;
        case 'n': o.no_auth = 1; break;
        case 'h': usage(stdout); return MT_EXIT_OK;
        default: usage(stderr); return MT_EXIT_USAGE;
        }
    }
    if (optind != argc - 1 || (!o.all && o.nselect == 0)) {
        usage(stderr);
        return MT_EXIT_USAGE;
    }
    char berr[512];
    memtirl_bus_auth_t *auth = memtirl_bus_auth_from_options(o.key_file, o.no_auth, berr, sizeof berr);
    if (!auth) {
        fprintf(stderr, "memtirl-log-decode: %s\n", berr);
        return MT_EXIT_CONFIG;
    }
    lcm_eventlog_t *log = lcm_eventlog_create(argv[optind], "r");
    if (!log) {
        fprintf(stderr, "memtirl-log-decode: cannot open %s\n", argv[optind]);
        memtirl_bus_auth_destroy(auth);
        return MT_EXIT_NOINPUT;
    }
    long long printed = 0, refused = 0;
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(log)) != NULL) {
        if (strcmp(ev->channel, "LCM_SELF_TEST") != 0 && selected(&o, ev->channel)) {
            if (dump_event(auth, ev))
                ++printed;
            else
                ++refused;
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    memtirl_bus_auth_destroy(auth);
    if (fflush(stdout) != 0)
        return MT_EXIT_IOERR;
    if (printed + refused == 0)
        fprintf(stderr, "memtirl-log-decode: no event of the selected channels\n");
    return (refused == 0 && printed > 0) ? MT_EXIT_OK : MT_EXIT_NEGATIVE;
}
