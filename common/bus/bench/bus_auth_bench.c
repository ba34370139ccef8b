/* Cost per message of signing and verifying bus trailers.
 * Prints the median over 15 runs of the mean time per message in a run of
 * 2000 messages, for 100-byte to 10-kB payloads (docs/security.md). Time is
 * this thread's CPU time, so that other load on a shared machine does not
 * count as cost; the wall-clock median is printed beside it. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "memtirl/bus_auth.h"

#define RUNS 15
#define BATCH 2000

static double clock_ns(clockid_t c)
{
    struct timespec t;
    clock_gettime(c, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(void)
{
    uint8_t key[MEMTIRL_BUS_KEY_BYTES];
    for (size_t i = 0; i < sizeof key; ++i)
        key[i] = (uint8_t)(i * 7 + 1);
    char err[256];
    memtirl_bus_auth_t *tx = memtirl_bus_auth_create(key, 0, err, sizeof err);
    memtirl_bus_auth_t *rx = memtirl_bus_auth_create(key, 0, err, sizeof err);
    if (!tx || !rx) {
        fprintf(stderr, "bus_auth_bench: %s\n", err);
        return 1;
    }
    /* 100 B and 10 kB, plus the sizes of the messages sent at rate in a run
     * (docs/security.md): a 50-step demonstration_t (204 B), a 1 kB message,
     * world_state_t 2,276 B, the largest demonstration_t (1,000 steps,
     * 3,054 B), learner_status_t 8,417 B. */
    const size_t sizes[] = {100, 204, 1024, 2276, 3054, 8417, 10240};
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; ++si) {
        size_t n = sizes[si], stride = n + MEMTIRL_BUS_TRAILER_BYTES;
        uint8_t *msgs = malloc(stride * BATCH);
        if (!msgs)
            return 1;
        for (size_t i = 0; i < stride * BATCH; ++i)
            msgs[i] = (uint8_t)(i * 13);
        double sign_t[RUNS], verify_t[RUNS], wall_t[RUNS];
        long refused = 0;
        for (int r = 0; r < RUNS; ++r) {
            double w0 = clock_ns(CLOCK_MONOTONIC);
            double t0 = clock_ns(CLOCK_THREAD_CPUTIME_ID);
            for (int i = 0; i < BATCH; ++i) {
                uint8_t *m = msgs + (size_t)i * stride;
                memtirl_bus_auth_sign(tx, "WORLD_STATE", m, n, m + n);
            }
            double t1 = clock_ns(CLOCK_THREAD_CPUTIME_ID);
            for (int i = 0; i < BATCH; ++i) {
                size_t plen;
                if (memtirl_bus_auth_verify(rx, "WORLD_STATE", msgs + (size_t)i * stride, stride,
                                            &plen) != MEMTIRL_AUTH_OK)
                    ++refused;
            }
            double t2 = clock_ns(CLOCK_THREAD_CPUTIME_ID);
            wall_t[r] = (clock_ns(CLOCK_MONOTONIC) - w0) / BATCH;
            sign_t[r] = (t1 - t0) / BATCH;
            verify_t[r] = (t2 - t1) / BATCH;
        }
        qsort(sign_t, RUNS, sizeof sign_t[0], cmp);
        qsort(verify_t, RUNS, sizeof verify_t[0], cmp);
        qsort(wall_t, RUNS, sizeof wall_t[0], cmp);
        printf("payload %6zu B: sign %7.0f ns, verify %7.0f ns, both %7.0f ns CPU per message "
               "(wall %7.0f ns; median of %d runs of %d)%s\n",
               n, sign_t[RUNS / 2], verify_t[RUNS / 2], sign_t[RUNS / 2] + verify_t[RUNS / 2],
               wall_t[RUNS / 2], RUNS, BATCH, refused ? " REFUSED SOME" : "");
        free(msgs);
        if (refused)
            return 1;
    }
    memtirl_bus_auth_destroy(tx);
    memtirl_bus_auth_destroy(rx);
    return 0;
}
