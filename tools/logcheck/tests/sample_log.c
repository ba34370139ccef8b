/* Writes an LCM log of random valid encodings (the generated samplers) of every
 * memtirl type, N per type, on channel "T_<type>", plus one event of no memtirl
 * type on "JUNK" and one wire-refused event on "BAD", for the dump tests. */
#include <lcm/eventlog.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "memtirl/wire_check.h"

static int write_event(lcm_eventlog_t *log, const char *channel, uint8_t *data, size_t len, int64_t t)
{
    lcm_eventlog_event_t ev;
    memset(&ev, 0, sizeof ev);
    ev.timestamp = t;
    ev.channellen = (int32_t)strlen(channel);
    ev.channel = (char *)channel;
    ev.datalen = (int32_t)len;
    ev.data = data;
    return lcm_eventlog_write_event(log, &ev);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: sample_log OUT.lcmlog N\n");
        return 64;
    }
    int n = atoi(argv[2]);
    lcm_eventlog_t *log = lcm_eventlog_create(argv[1], "w");
    if (!log)
        return 73;
    size_t cap = 1 << 20;
    uint8_t *buf = malloc(cap);
    int64_t t = 1000;
    for (size_t k = 0; k < memtirl_wire_num_types; ++k) {
        const memtirl_wire_type_t *ty = &memtirl_wire_types[k];
        char channel[80];
        snprintf(channel, sizeof channel, "T_%s", strrchr(ty->name, '.') + 1);
        for (int i = 0; i < n; ++i) {
            size_t len = ty->sample(buf, cap, (uint64_t)(k * 1000 + (size_t)i));
            if (len == 0 || write_event(log, channel, buf, len, t += 17) != 0)
                return 70;
        }
    }
    memset(buf, 0x5a, 64);
    write_event(log, "JUNK", buf, 64, t += 1);
    size_t len = memtirl_wire_types[0].sample(buf, cap, 7);
    buf[len] = 0;
    write_event(log, "BAD", buf, len + 1, t += 1);
    free(buf);
    lcm_eventlog_destroy(log);
    return 0;
}
