/* memtirl-bus-relay: a work cell's link to the fleet bus. A cell's simulator
 * and executor talk on the cell's own bus (ttl=0, local-only); the learner
 * serving many cells listens on one fleet bus that crosses hosts. The relay
 * copies the channels named with --up from the cell bus to the fleet bus and
 * those named with --down the other way, byte for byte: the copy keeps the
 * original signature trailer (sender, sequence, MAC), so the receiver on the
 * far side verifies the original publisher, and a relay cannot forge what it
 * forwards. Every message is verified (docs/security.md) and wire-checked by
 * its type fingerprint before it is copied; the two channel sets must be
 * disjoint, so a copy never comes back.
 *
 * One thread: poll() on both LCM file descriptors with a timeout that ends at
 * the next 1 Hz RELAY_STATUS, so it never busy-waits. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <lcm/lcm.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "memtirl/bus_lcm.h"
#include "memtirl/proc.h"
#include "memtirl/wire_check.h"
#include "memtirl_relay_status_t.h"

#define PROG "memtirl-bus-relay"
#define MAX_CHANNELS 16
#define MAX_NAME 63

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_relay_status_t)

typedef struct side {
    lcm_t *lcm;
    memtirl_bus_auth_t *auth; /* verifies what this side receives */
    struct relay *relay;
    struct side *other;
    int64_t *forwarded;
} side_t;

typedef struct relay {
    const char *name;
    const char *up[MAX_CHANNELS], *down[MAX_CHANNELS];
    int num_up, num_down;
    side_t cell, fleet;
    memtirl_bus_auth_t *sign; /* signs this relay's own status */
    memtirl_bus_local_t local; /* cell bus filter */
    int64_t forwarded_up, forwarded_down, publish_failed, status_seq;
    int64_t wire_rejected[MEMTIRL_WIRE_NUM_COUNTERS];
    mt_log_t log;
} relay_t;

static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    side_t *s = user;
    relay_t *r = s->relay;
    size_t payload = 0;
    if (memtirl_bus_auth_verify(s->auth, channel, rbuf->data, (size_t)rbuf->data_size, &payload) !=
        MEMTIRL_AUTH_OK)
        return; /* counted in the auth object */
    const uint8_t *b = rbuf->data;
    memtirl_wire_reason_t why = MEMTIRL_WIRE_SHORT;
    if (payload >= 8) {
        int64_t fp = 0;
        for (int i = 0; i < 8; ++i)
            fp = (int64_t)(((uint64_t)fp << 8) | b[i]);
        const memtirl_wire_type_t *t = memtirl_wire_type_by_fingerprint(fp);
        memtirl_wire_error_t err;
        why = t ? t->check(b, payload, &err) : MEMTIRL_WIRE_FINGERPRINT;
    }
    if (why != MEMTIRL_WIRE_OK) {
        memtirl_wire_count(r->wire_rejected, why);
        mt_log_error(&r->log, "%s: refused on %s: %s", r->name, channel, memtirl_wire_reason_name(why));
        return;
    }
    /* The whole datagram, trailer included: the far side checks the original signature. */
    if (lcm_publish(s->other->lcm, channel, rbuf->data, (unsigned)rbuf->data_size) != 0) {
        r->publish_failed++;
        mt_log_error(&r->log, "%s: copying %s failed", r->name, channel);
        return;
    }
    (*s->forwarded)++;
}

static void add_counters(memtirl_relay_status_t *m, memtirl_bus_auth_t *a)
{
    memtirl_auth_counters_t c = memtirl_bus_auth_counters(a);
    m->auth_accepted += c.accepted;
    m->auth_unsigned += c.unsigned_msgs;
    m->auth_bad_mac += c.bad_mac;
    m->auth_replayed += c.replayed;
    m->auth_unknown_version += c.unknown_version;
}

static void publish_status(relay_t *r, double uptime)
{
    memtirl_relay_status_t m;
    memset(&m, 0, sizeof m);
    m.utime = mt_wall_us();
    m.seq = r->status_seq++;
    m.name = (char *)r->name;
    m.uptime = uptime;
    m.forwarded_up = r->forwarded_up;
    m.forwarded_down = r->forwarded_down;
    m.publish_failed = r->publish_failed;
    memcpy(m.wire_rejected, r->wire_rejected, sizeof m.wire_rejected);
    add_counters(&m, r->cell.auth);
    add_counters(&m, r->fleet.auth);
    m.local_only_dropped = memtirl_bus_local_dropped(&r->local);
    m.last_error = (char *)mt_log_last(&r->log);
    memtirl_relay_status_t_publish_signed(r->sign, r->cell.lcm, "RELAY_STATUS", &m);
    memtirl_relay_status_t_publish_signed(r->sign, r->fleet.lcm, "RELAY_STATUS", &m);
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: " PROG " --cell URL --fleet URL --name NAME --up CH [--up CH...] [--down CH...]\n"
            "Copies the channels --up from a work cell's bus to the fleet bus and --down back,\n"
            "byte for byte, signature included (docs/deployment.md). Every message must pass\n"
            "the signature check and its type's wire check first; the copy keeps its original\n"
            "signer, so the receiver verifies the cell's process, not the relay.\n\n"
            "options:\n"
            "  --cell URL       the cell's bus: udpm with ttl=0, always local-only\n"
            "  --fleet URL      the fleet bus, on another port than --cell (the cell side's filter\n"
            "                   finds its socket by port); ttl > 0 needs --multi-host\n"
            "  --name NAME      the cell's name in RELAY_STATUS, 1..%d bytes\n"
            "  --up CH          a channel to copy cell -> fleet (exact name, [A-Za-z0-9_]; up to %d)\n"
            "  --down CH        a channel to copy fleet -> cell (up to %d; none of --up)\n"
            MEMTIRL_BUS_OPTIONS_HELP
            "                   (here: for --fleet only; the cell bus stays local-only)\n"
            "  -h, --help       this text\n\n"
            "channels: RELAY_STATUS (relay_status_t, 1 Hz, on both buses); the --up and --down ones.\n"
            "exit codes:\n"
            "  0    --help\n"
            "  64   bad command line (unknown option, missing URL or name, a channel named\n"
            "       twice or in both directions, a ttl above 0 without --multi-host)\n"
            "  69   LCM could not be created or its UDP port bound, or the local-only filter\n"
            "       could not be attached\n"
            "  71   signal handlers could not be installed\n"
            "  74   receiving from LCM failed\n"
            "  78   no bus key given, or the key file was refused (docs/security.md)\n"
            "  130, 143  stopped by SIGINT, SIGTERM (the relay's normal end)\n"
            MT_EXIT_SEE_README "\n",
            MAX_NAME, MAX_CHANNELS, MAX_CHANNELS);
}

static int valid_channel(const char *c)
{
    if (!*c || strlen(c) > 63)
        return 0;
    for (; *c; ++c)
        if (!((*c >= 'A' && *c <= 'Z') || (*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') || *c == '_'))
            return 0;
    return 1;
}

/* Adds a channel to a list; 0, or -1 with a message (bad, full, repeated). */
static int add_channel(relay_t *r, const char **list, int *n, const char *c)
{
    if (!valid_channel(c) || strcmp(c, "RELAY_STATUS") == 0) {
        fprintf(stderr, PROG ": channel '%s': need 1..63 of [A-Za-z0-9_], not RELAY_STATUS\n", c);
        return -1;
    }
    if (*n >= MAX_CHANNELS) {
        fprintf(stderr, PROG ": at most %d channels per direction\n", MAX_CHANNELS);
        return -1;
    }
    for (int i = 0; i < r->num_up; ++i)
        if (strcmp(r->up[i], c) == 0)
            goto twice;
    for (int i = 0; i < r->num_down; ++i)
        if (strcmp(r->down[i], c) == 0)
            goto twice;
    list[(*n)++] = c;
    return 0;
twice:
    fprintf(stderr, PROG ": channel %s is named twice (a channel copied both ways would loop)\n", c);
    return -1;
}

static int parse(int argc, char **argv, relay_t *r, const char **cell, const char **fleet,
                 const char **key_file, int *no_auth, int *multi_host)
{
    static const struct option opts[] = {
        {"cell", required_argument, 0, 'c'},   {"fleet", required_argument, 0, 'f'},
        {"name", required_argument, 0, 'N'},   {"up", required_argument, 0, 'u'},
        {"down", required_argument, 0, 'd'},   {"key-file", required_argument, 0, 'k'},
        {"no-auth", no_argument, 0, 'n'},      {"multi-host", no_argument, 0, 'm'},
        {"help", no_argument, 0, 'h'},         {0, 0, 0, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'c': *cell = optarg; break;
        case 'f': *fleet = optarg; break;
        case 'N': r->name = optarg; break;
        case 'u': if (add_channel(r, r->up, &r->num_up, optarg) != 0) return MT_EXIT_USAGE; break;
        case 'd': if (add_channel(r, r->down, &r->num_down, optarg) != 0) return MT_EXIT_USAGE; break;
        case 'k': *key_file = optarg; break;
        case 'n': *no_auth = 1; break;
        case 'm': *multi_host = 1; break;
        case 'h': usage(stdout); return -1;
        default: usage(stderr); return MT_EXIT_USAGE;
        }
    }
    if (optind < argc) {
        fprintf(stderr, PROG ": unexpected argument '%s'\n", argv[optind]);
        return MT_EXIT_USAGE;
    }
    if (!*cell || !*fleet || !r->name || !*r->name || strlen(r->name) > MAX_NAME || r->num_up + r->num_down == 0) {
        fprintf(stderr, PROG ": --cell, --fleet, --name (1..%d bytes) and at least one --up or --down "
                        "are needed (see --help)\n", MAX_NAME);
        return MT_EXIT_USAGE;
    }
    char berr[512];
    if (memtirl_bus_url_check(*cell, 0, berr, sizeof berr) != 0 ||
        memtirl_bus_url_check(*fleet, *multi_host, berr, sizeof berr) != 0) {
        fprintf(stderr, PROG ": %s\n", berr);
        return MT_EXIT_USAGE;
    }
    return MT_EXIT_OK;
}

static int run(relay_t *r)
{
    struct pollfd fds[2] = {{lcm_get_fileno(r->cell.lcm), POLLIN, 0}, {lcm_get_fileno(r->fleet.lcm), POLLIN, 0}};
    const double t0 = mt_monotonic_s();
    double next_status = t0;
    while (!mt_signals_received()) {
        double now = mt_monotonic_s();
        if (now >= next_status) {
            publish_status(r, now - t0);
            next_status += 1.0;
            if (next_status < now)
                next_status = now + 1.0;
        }
        int ms = (int)((next_status - now) * 1000) + 1;
        int n = poll(fds, 2, ms);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            fprintf(stderr, PROG ": poll failed: %s\n", strerror(errno));
            return MT_EXIT_IOERR;
        }
        for (int i = 0; i < 2; ++i)
            if (fds[i].revents & POLLIN) {
                if (lcm_handle((i == 0 ? r->cell : r->fleet).lcm) != 0 && !mt_signals_received()) {
                    fprintf(stderr, PROG ": LCM receive failed\n");
                    return MT_EXIT_IOERR;
                }
            }
    }
    return mt_signals_exit_code();
}

int main(int argc, char **argv)
{
    relay_t r;
    memset(&r, 0, sizeof r);
    const char *cell = NULL, *fleet = NULL, *key_file = NULL;
    int no_auth = 0, multi_host = 0;
    int rc = parse(argc, argv, &r, &cell, &fleet, &key_file, &no_auth, &multi_host);
    if (rc != MT_EXIT_OK)
        return rc < 0 ? MT_EXIT_OK : rc;
    mt_log_init(&r.log, PROG, 1.0);
    char berr[512];
    memtirl_bus_auth_t *auths[3] = {NULL, NULL, NULL};
    for (int i = 0; i < 3; ++i)
        if (!(auths[i] = memtirl_bus_auth_from_options(key_file, no_auth, berr, sizeof berr))) {
            fprintf(stderr, PROG ": %s\n", berr);
            for (int j = 0; j < i; ++j)
                memtirl_bus_auth_destroy(auths[j]);
            return MT_EXIT_CONFIG;
        }
    r.cell.auth = auths[0];
    r.fleet.auth = auths[1];
    r.sign = auths[2];
    r.cell.lcm = lcm_create(cell);
    r.fleet.lcm = lcm_create(fleet);
    rc = MT_EXIT_OK;
    if (!r.cell.lcm || !r.fleet.lcm || lcm_get_fileno(r.cell.lcm) < 0 || lcm_get_fileno(r.fleet.lcm) < 0) {
        fprintf(stderr, PROG ": cannot create LCM for '%s' or '%s' (bad URL, or a UDP port cannot be bound)\n",
                cell, fleet);
        rc = MT_EXIT_UNAVAILABLE;
    }
    if (rc == MT_EXIT_OK) {
        r.cell.relay = r.fleet.relay = &r;
        r.cell.other = &r.fleet;
        r.fleet.other = &r.cell;
        r.cell.forwarded = &r.forwarded_up;
        r.fleet.forwarded = &r.forwarded_down;
        for (int i = 0; i < r.num_up; ++i)
            lcm_subscribe(r.cell.lcm, r.up[i], on_message, &r.cell);
        for (int i = 0; i < r.num_down; ++i)
            lcm_subscribe(r.fleet.lcm, r.down[i], on_message, &r.fleet);
        if (memtirl_bus_local_only(cell, &r.local, berr, sizeof berr) != 0) {
            fprintf(stderr, PROG ": cell bus: %s\n", berr);
            rc = MT_EXIT_UNAVAILABLE;
        }
    }
    if (rc == MT_EXIT_OK && mt_signals_install() != 0) {
        fprintf(stderr, PROG ": cannot install signal handlers: %s\n", strerror(errno));
        rc = MT_EXIT_OSERR;
    }
    if (rc == MT_EXIT_OK) {
        fprintf(stderr, PROG ": %s: %d channel(s) up, %d down between %s and %s\n", r.name, r.num_up,
                r.num_down, cell, fleet);
        rc = run(&r);
        fprintf(stderr, PROG ": %s: forwarded %" PRId64 " up, %" PRId64 " down\n", r.name, r.forwarded_up,
                r.forwarded_down);
    }
    if (r.cell.lcm)
        lcm_destroy(r.cell.lcm);
    if (r.fleet.lcm)
        lcm_destroy(r.fleet.lcm);
    for (int i = 0; i < 3; ++i)
        memtirl_bus_auth_destroy(auths[i]);
    return rc;
}
