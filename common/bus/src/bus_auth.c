/* XChaCha20-Poly1305 trailers for LCM messages (see memtirl/bus_auth.h).
 *
 * Each message gets its own Poly1305 key: the first 32 bytes of the XChaCha20
 * keystream under the bus key, with the 24-byte nonce sender || sequence ||
 * 8 zero bytes (libsodium's crypto_stream_xchacha20). This is the one-time
 * key generation of RFC 8439 (2.6) with XChaCha20's 192-bit nonce, so that
 * the trailer's own 128-bit (sender, sequence) can be the nonce. Poly1305
 * (libsodium's crypto_onetimeauth) then authenticates domain || version ||
 * len(channel) || channel || sender || sequence || payload, streamed without
 * a copy. Version 1 was HMAC-SHA256; with the SHA extensions of this CPU it
 * cost 2.2 us for the largest demonstration (3 kB) against 2 us allowed,
 * while Poly1305 is about four times faster per byte. The price is a nonce
 * rule, met by construction: a (sender, sequence) pair is never signed twice
 * (sequences strictly increase per sender; sender ids are random per run).
 * docs/security.md, "Message format", says what a repeated pair would cost. */
#define _POSIX_C_SOURCE 200809L
#include "memtirl/bus_auth.h"
#include "memtirl/bus_lcm.h"

#include <ctype.h>
#include <stddef.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <sodium.h>

_Static_assert(MEMTIRL_BUS_MAC_BYTES == crypto_onetimeauth_BYTES, "trailer MAC is a Poly1305 tag");
_Static_assert(MEMTIRL_BUS_KEY_BYTES == crypto_stream_xchacha20_KEYBYTES, "bus key is an XChaCha20 key");

/* LCM 1.3.1 limits channel names to 63 characters. */
#define CHANNEL_MAX 63
static const uint8_t k_magic[4] = {'M', 'T', 'A', '1'};
/* Separates these MACs from any other use of the same key. */
static const char k_domain[] = "memtirl-bus-auth";

typedef struct replay_slot {
    uint64_t sender;
    uint64_t highest;
    uint64_t bits[MEMTIRL_BUS_REPLAY_WINDOW / 64]; /* bit i: highest - i seen */
    uint64_t last_used;                            /* verify tick, for eviction */
    uint8_t used;
    char channel[CHANNEL_MAX + 1];
} replay_slot_t;

typedef struct replay_table {
    uint64_t tick;
    uint64_t floor; /* highest sequence of any evicted slot */
    replay_slot_t slots[MEMTIRL_BUS_REPLAY_SLOTS];
} replay_table_t;

struct kept {
    struct kept *next;
    max_align_t data[]; /* the caller's bytes */
};

typedef struct bus_sub {
    struct bus_sub *next;
    memtirl_bus_auth_t *auth;
    lcm_msg_handler_t handler;
    void *user;
    replay_table_t table;
} bus_sub_t;

struct memtirl_bus_auth {
    int enabled;
    char name[32];
    bus_sub_t *subs;
    struct kept *kept;

    uint64_t last_log_us;
    int64_t refused_since_log;
    uint64_t sender;
    int64_t max_age_us;

    uint8_t key[MEMTIRL_BUS_KEY_BYTES]; /* read-only after creation */

    pthread_mutex_t sign_lock;
    uint64_t last_seq;

    pthread_mutex_t verify_lock;
    memtirl_auth_counters_t counters;
    replay_table_t table; /* for direct memtirl_bus_auth_verify calls */
};

const char *memtirl_auth_result_name(memtirl_auth_result_t r)
{
    switch (r) {
    case MEMTIRL_AUTH_OK: return "ok";
    case MEMTIRL_AUTH_UNSIGNED: return "unsigned";
    case MEMTIRL_AUTH_BAD_MAC: return "bad_mac";
    case MEMTIRL_AUTH_REPLAYED: return "replayed";
    case MEMTIRL_AUTH_UNKNOWN_VERSION: return "unknown_version";
    default: return "invalid";
    }
}

static void put_u64(uint8_t *p, uint64_t v)
{
    for (int i = 7; i >= 0; --i) {
        p[i] = (uint8_t)(v & 0xff);
        v >>= 8;
    }
}

static uint64_t get_u64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i)
        v = (v << 8) | p[i];
    return v;
}

static uint64_t realtime_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

int memtirl_bus_key_load(const char *path, uint8_t key[MEMTIRL_BUS_KEY_BYTES], char *err,
                         size_t errlen)
{
    if (!path || !*path) {
        snprintf(err, errlen, "no key file given");
        return -1;
    }
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        snprintf(err, errlen, "key file %s: %s", path, strerror(errno));
        return -1;
    }
    struct stat st;
    if (fstat(fd, &st) != 0) {
        snprintf(err, errlen, "key file %s: %s", path, strerror(errno));
        close(fd);
        return -1;
    }
    if (!S_ISREG(st.st_mode)) {
        snprintf(err, errlen, "key file %s is not a regular file", path);
        close(fd);
        return -1;
    }
    if (st.st_uid != geteuid()) {
        snprintf(err, errlen, "key file %s is owned by uid %u, not by this user (uid %u)", path,
                 (unsigned)st.st_uid, (unsigned)geteuid());
        close(fd);
        return -1;
    }
    if (st.st_mode & (S_IRWXG | S_IRWXO)) {
        snprintf(err, errlen,
                 "key file %s has mode %04o: group or others may use it; chmod 600 %s", path,
                 (unsigned)(st.st_mode & 07777), path);
        close(fd);
        return -1;
    }
    char buf[256];
    ssize_t n = read(fd, buf, sizeof buf - 1);
    int rerr = errno;
    close(fd);
    if (n < 0) {
        snprintf(err, errlen, "key file %s: %s", path, strerror(rerr));
        return -1;
    }
    buf[n] = '\0';
    size_t i = 0, nd = 0;
    while (buf[i] && isspace((unsigned char)buf[i]))
        ++i;
    int hi = -1;
    for (; buf[i] && !isspace((unsigned char)buf[i]); ++i) {
        int v = hexval((unsigned char)buf[i]);
        if (v < 0 || nd >= 2 * MEMTIRL_BUS_KEY_BYTES) {
            nd = SIZE_MAX;
            break;
        }
        if (hi < 0) {
            hi = v;
        } else {
            key[nd / 2] = (uint8_t)(hi << 4 | v);
            hi = -1;
        }
        ++nd;
    }
    while (nd != SIZE_MAX && buf[i] && isspace((unsigned char)buf[i]))
        ++i;
    if (nd != 2 * MEMTIRL_BUS_KEY_BYTES || buf[i] != '\0') {
        sodium_memzero(buf, sizeof buf);
        sodium_memzero(key, MEMTIRL_BUS_KEY_BYTES);
        snprintf(err, errlen, "key file %s must hold exactly %d hexadecimal digits", path,
                 2 * MEMTIRL_BUS_KEY_BYTES);
        return -1;
    }
    sodium_memzero(buf, sizeof buf);
    return 0;
}

int memtirl_bus_key_generate(const char *path, char *err, size_t errlen)
{
    uint8_t key[MEMTIRL_BUS_KEY_BYTES];
    if (getrandom(key, sizeof key, 0) != (ssize_t)sizeof key) {
        snprintf(err, errlen, "getrandom: %s", strerror(errno));
        return -1;
    }
    char hex[2 * MEMTIRL_BUS_KEY_BYTES + 2];
    for (size_t i = 0; i < sizeof key; ++i)
        snprintf(hex + 2 * i, 3, "%02x", key[i]);
    hex[2 * MEMTIRL_BUS_KEY_BYTES] = '\n';
    hex[2 * MEMTIRL_BUS_KEY_BYTES + 1] = '\0';
    sodium_memzero(key, sizeof key);
    int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0) {
        snprintf(err, errlen, "key file %s: %s", path, strerror(errno));
        sodium_memzero(hex, sizeof hex);
        return -1;
    }
    /* The umask can only remove bits; make sure nothing else was added. */
    size_t want = 2 * MEMTIRL_BUS_KEY_BYTES + 1;
    int ok = fchmod(fd, 0600) == 0 && write(fd, hex, want) == (ssize_t)want;
    int werr = errno;
    sodium_memzero(hex, sizeof hex);
    if (close(fd) != 0 && ok) {
        ok = 0;
        werr = errno;
    }
    if (!ok) {
        snprintf(err, errlen, "key file %s: %s", path, strerror(werr));
        unlink(path);
        return -1;
    }
    return 0;
}

static memtirl_bus_auth_t *auth_alloc(char *err, size_t errlen)
{
    /* Thread-safe and idempotent; picks libsodium's fastest code for this CPU. */
    if (sodium_init() < 0) {
        snprintf(err, errlen, "libsodium could not be initialised");
        return NULL;
    }
    memtirl_bus_auth_t *a = calloc(1, sizeof *a);
    if (!a) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    pthread_mutex_init(&a->sign_lock, NULL);
    pthread_mutex_init(&a->verify_lock, NULL);
    a->max_age_us = MEMTIRL_BUS_DEFAULT_MAX_AGE_US;
    snprintf(a->name, sizeof a->name, "memtirl");
    return a;
}

memtirl_bus_auth_t *memtirl_bus_auth_create(const uint8_t key[MEMTIRL_BUS_KEY_BYTES],
                                            uint64_t sender_id, char *err, size_t errlen)
{
    memtirl_bus_auth_t *a = auth_alloc(err, errlen);
    if (!a)
        return NULL;
    a->enabled = 1;
    while (sender_id == 0) {
        if (getrandom(&sender_id, sizeof sender_id, 0) != (ssize_t)sizeof sender_id) {
            snprintf(err, errlen, "getrandom: %s", strerror(errno));
            memtirl_bus_auth_destroy(a);
            return NULL;
        }
    }
    a->sender = sender_id;
    memcpy(a->key, key, MEMTIRL_BUS_KEY_BYTES);
    return a;
}

memtirl_bus_auth_t *memtirl_bus_auth_create_disabled(char *err, size_t errlen)
{
    return auth_alloc(err, errlen);
}

memtirl_bus_auth_t *memtirl_bus_auth_from_options(const char *key_file, int no_auth, char *err,
                                                  size_t errlen)
{
    if (no_auth)
        return memtirl_bus_auth_create_disabled(err, errlen);
    const char *path = key_file;
    if (!path || !*path)
        path = getenv("MEMTIRL_KEY_FILE");
    if (!path || !*path) {
        snprintf(err, errlen,
                 "no bus key: give --key-file FILE or set MEMTIRL_KEY_FILE (create one with "
                 "memtirl-bus-key FILE), or pass --no-auth for lcm-spy-only debugging");
        return NULL;
    }
    uint8_t key[MEMTIRL_BUS_KEY_BYTES];
    if (memtirl_bus_key_load(path, key, err, errlen) != 0)
        return NULL;
    memtirl_bus_auth_t *a = memtirl_bus_auth_create(key, 0, err, errlen);
    sodium_memzero(key, sizeof key);
    return a;
}

void memtirl_bus_auth_destroy(memtirl_bus_auth_t *a)
{
    if (!a)
        return;
    while (a->kept) {
        struct kept *n = a->kept->next;
        free(a->kept);
        a->kept = n;
    }
    while (a->subs) {
        bus_sub_t *n = a->subs->next;
        free(a->subs);
        a->subs = n;
    }
    pthread_mutex_destroy(&a->sign_lock);
    pthread_mutex_destroy(&a->verify_lock);
    sodium_memzero(a, sizeof *a);
    free(a);
}

int memtirl_bus_auth_enabled(const memtirl_bus_auth_t *a) { return a && a->enabled; }

uint64_t memtirl_bus_auth_sender(const memtirl_bus_auth_t *a) { return a ? a->sender : 0; }

void memtirl_bus_auth_set_max_age(memtirl_bus_auth_t *a, int64_t max_age_us)
{
    pthread_mutex_lock(&a->verify_lock);
    a->max_age_us = max_age_us < 0 ? 0 : max_age_us;
    pthread_mutex_unlock(&a->verify_lock);
}

/* mac = Poly1305(otk, domain || version || len(channel) || channel || sender || seq || payload)
 * with otk = XChaCha20(key, nonce = sender || seq || 0^8)[0..32). Reads only
 * the read-only key, so signing and verifying need no common lock. */
static int compute_mac(const memtirl_bus_auth_t *a, const char *channel, size_t clen,
                       const uint8_t *hdr16, const void *payload, size_t len,
                       uint8_t out[MEMTIRL_BUS_MAC_BYTES])
{
    uint8_t nonce[crypto_stream_xchacha20_NONCEBYTES] = {0};
    uint8_t otk[crypto_onetimeauth_KEYBYTES];
    uint8_t prefix[sizeof k_domain - 1 + 2];
    memcpy(nonce, hdr16, 16);
    memcpy(prefix, k_domain, sizeof k_domain - 1);
    prefix[sizeof k_domain - 1] = MEMTIRL_BUS_AUTH_VERSION;
    prefix[sizeof k_domain] = (uint8_t)clen;
    crypto_onetimeauth_state st;
    int ok = crypto_stream_xchacha20(otk, sizeof otk, nonce, a->key) == 0 &&
             crypto_onetimeauth_init(&st, otk) == 0 &&
             crypto_onetimeauth_update(&st, prefix, sizeof prefix) == 0 &&
             crypto_onetimeauth_update(&st, (const uint8_t *)channel, clen) == 0 &&
             crypto_onetimeauth_update(&st, hdr16, 16) == 0 &&
             (len == 0 || crypto_onetimeauth_update(&st, payload, len) == 0) &&
             crypto_onetimeauth_final(&st, out) == 0;
    /* The one-time key forges any message under this nonce: leave no copy. */
    sodium_memzero(otk, sizeof otk);
    sodium_memzero(&st, sizeof st);
    return ok ? 0 : -1;
}

int memtirl_bus_auth_sign(memtirl_bus_auth_t *a, const char *channel, const void *payload,
                          size_t len, uint8_t trailer[MEMTIRL_BUS_TRAILER_BYTES])
{
    if (!a || !a->enabled || !channel)
        return -1;
    size_t clen = strlen(channel);
    if (clen > CHANNEL_MAX)
        return -1;
    pthread_mutex_lock(&a->sign_lock);
    uint64_t seq = realtime_us();
    if (seq <= a->last_seq)
        seq = a->last_seq + 1;
    a->last_seq = seq;
    put_u64(trailer, a->sender);
    put_u64(trailer + 8, seq);
    int rc = compute_mac(a, channel, clen, trailer, payload, len, trailer + 16);
    pthread_mutex_unlock(&a->sign_lock);
    memcpy(trailer + 16 + MEMTIRL_BUS_MAC_BYTES, k_magic, sizeof k_magic);
    trailer[MEMTIRL_BUS_TRAILER_BYTES - 1] = MEMTIRL_BUS_AUTH_VERSION;
    return rc;
}

int memtirl_bus_auth_publish_buf(memtirl_bus_auth_t *a, void *lcm, const char *channel,
                                 uint8_t *buf, size_t len, size_t cap)
{
    if (!buf && len)
        return -1;
    if (!a || !a->enabled) {
        if (len > UINT32_MAX)
            return -1;
        return lcm_publish((lcm_t *)lcm, channel, buf, (unsigned)len);
    }
    if (len > UINT32_MAX - MEMTIRL_BUS_TRAILER_BYTES || cap < len + MEMTIRL_BUS_TRAILER_BYTES)
        return -1;
    if (memtirl_bus_auth_sign(a, channel, buf, len, buf + len) != 0)
        return -1;
    return lcm_publish((lcm_t *)lcm, channel, buf, (unsigned)(len + MEMTIRL_BUS_TRAILER_BYTES));
}

int memtirl_bus_auth_publish(memtirl_bus_auth_t *a, void *lcm, const char *channel,
                             const void *payload, size_t len)
{
    if (!a || !a->enabled) {
        if (len > UINT32_MAX)
            return -1;
        return lcm_publish((lcm_t *)lcm, channel, payload, (unsigned)len);
    }
    if (len > UINT32_MAX - MEMTIRL_BUS_TRAILER_BYTES)
        return -1;
    /* Most messages are small: avoid the heap for them. */
    uint8_t small[4096];
    uint8_t *buf = small;
    size_t total = len + MEMTIRL_BUS_TRAILER_BYTES;
    if (total > sizeof small) {
        buf = malloc(total);
        if (!buf)
            return -1;
    }
    if (len)
        memcpy(buf, payload, len);
    int rc = memtirl_bus_auth_publish_buf(a, lcm, channel, buf, len, total);
    if (buf != small)
        free(buf);
    return rc;
}

static int has_magic(const uint8_t *p, size_t len)
{
    return len >= MEMTIRL_BUS_TRAILER_BYTES &&
           memcmp(p + len - 1 - sizeof k_magic, k_magic, sizeof k_magic) == 0;
}

static int window_bit(const replay_slot_t *s, uint64_t back)
{
    return (int)((s->bits[back / 64] >> (back % 64)) & 1u);
}

static void window_set(replay_slot_t *s, uint64_t back)
{
    s->bits[back / 64] |= (uint64_t)1 << (back % 64);
}

/* Shift the window so that seq becomes the highest. */
static void window_slide(replay_slot_t *s, uint64_t seq)
{
    uint64_t shift = seq - s->highest;
    const size_t nw = MEMTIRL_BUS_REPLAY_WINDOW / 64;
    if (shift >= MEMTIRL_BUS_REPLAY_WINDOW) {
        memset(s->bits, 0, sizeof s->bits);
    } else {
        size_t words = (size_t)(shift / 64);
        unsigned bitsh = (unsigned)(shift % 64);
        for (size_t i = nw; i-- > 0;) {
            uint64_t v = 0;
            if (i >= words) {
                v = s->bits[i - words] << bitsh;
                if (bitsh && i >= words + 1)
                    v |= s->bits[i - words - 1] >> (64 - bitsh);
            }
            s->bits[i] = v;
        }
    }
    s->highest = seq;
    window_set(s, 0);
}

/* Caller holds verify_lock; the message is authentic. */
static memtirl_auth_result_t replay_check(memtirl_bus_auth_t *a, replay_table_t *t,
                                          const char *channel, uint64_t sender, uint64_t seq)
{
    if (a->max_age_us > 0) {
        uint64_t now = realtime_us();
        if (seq + (uint64_t)a->max_age_us < now)
            return MEMTIRL_AUTH_REPLAYED;
    }
    ++t->tick;
    replay_slot_t *free_slot = NULL, *oldest = NULL;
    for (size_t i = 0; i < MEMTIRL_BUS_REPLAY_SLOTS; ++i) {
        replay_slot_t *s = &t->slots[i];
        if (!s->used) {
            if (!free_slot)
                free_slot = s;
            continue;
        }
        if (s->sender == sender && strcmp(s->channel, channel) == 0) {
            if (seq > s->highest) {
                window_slide(s, seq);
            } else {
                uint64_t back = s->highest - seq;
                if (back >= MEMTIRL_BUS_REPLAY_WINDOW || window_bit(s, back))
                    return MEMTIRL_AUTH_REPLAYED;
                window_set(s, back);
            }
            s->last_used = t->tick;
            return MEMTIRL_AUTH_OK;
        }
        if (!oldest || s->last_used < oldest->last_used)
            oldest = s;
    }
    /* A (sender, channel) not in the table: new, or evicted earlier. */
    if (seq <= t->floor)
        return MEMTIRL_AUTH_REPLAYED;
    replay_slot_t *s = free_slot;
    if (!s) {
        s = oldest;
        if (s->highest > t->floor)
            t->floor = s->highest;
        ++a->counters.evictions;
    }
    memset(s, 0, sizeof *s);
    s->used = 1;
    s->sender = sender;
    snprintf(s->channel, sizeof s->channel, "%s", channel);
    s->highest = seq;
    window_set(s, 0);
    s->last_used = t->tick;
    return MEMTIRL_AUTH_OK;
}

static memtirl_auth_result_t count(memtirl_bus_auth_t *a, memtirl_auth_result_t r)
{
    switch (r) {
    case MEMTIRL_AUTH_OK: ++a->counters.accepted; break;
    case MEMTIRL_AUTH_UNSIGNED: ++a->counters.unsigned_msgs; break;
    case MEMTIRL_AUTH_BAD_MAC: ++a->counters.bad_mac; break;
    case MEMTIRL_AUTH_REPLAYED: ++a->counters.replayed; break;
    case MEMTIRL_AUTH_UNKNOWN_VERSION: ++a->counters.unknown_version; break;
    default: break;
    }
    return r;
}

static memtirl_auth_result_t verify_impl(memtirl_bus_auth_t *a, replay_table_t *table,
                                         const char *channel, const void *data, size_t len,
                                         size_t *payload_len, int replay);

memtirl_auth_result_t memtirl_bus_auth_verify(memtirl_bus_auth_t *a, const char *channel,
                                              const void *data, size_t len, size_t *payload_len)
{
    return verify_impl(a, &a->table, channel, data, len, payload_len, 1);
}

memtirl_auth_result_t memtirl_bus_auth_check_recorded(memtirl_bus_auth_t *a, const char *channel,
                                                      const void *data, size_t len,
                                                      size_t *payload_len)
{
    return verify_impl(a, &a->table, channel, data, len, payload_len, 0);
}

static memtirl_auth_result_t verify_impl(memtirl_bus_auth_t *a, replay_table_t *table,
                                         const char *channel, const void *data, size_t len,
                                         size_t *payload_len, int replay)
{
    const uint8_t *p = data;
    pthread_mutex_lock(&a->verify_lock);
    memtirl_auth_result_t r;
    if (!a->enabled) {
        *payload_len = (p && has_magic(p, len)) ? len - MEMTIRL_BUS_TRAILER_BYTES : len;
        r = count(a, MEMTIRL_AUTH_OK);
        goto out;
    }
    if (!p || !channel || !has_magic(p, len)) {
        r = count(a, MEMTIRL_AUTH_UNSIGNED);
        goto out;
    }
    if (p[len - 1] != MEMTIRL_BUS_AUTH_VERSION) {
        r = count(a, MEMTIRL_AUTH_UNKNOWN_VERSION);
        goto out;
    }
    size_t clen = strlen(channel);
    size_t plen = len - MEMTIRL_BUS_TRAILER_BYTES;
    const uint8_t *t = p + plen;
    uint8_t mac[MEMTIRL_BUS_MAC_BYTES];
    if (clen > CHANNEL_MAX || compute_mac(a, channel, clen, t, p, plen, mac) != 0 ||
        crypto_verify_16(mac, t + 16) != 0) {
        r = count(a, MEMTIRL_AUTH_BAD_MAC);
        goto out;
    }
    r = count(a, replay ? replay_check(a, table, channel, get_u64(t), get_u64(t + 8)) : MEMTIRL_AUTH_OK);
    if (r == MEMTIRL_AUTH_OK)
        *payload_len = plen;
out:
    pthread_mutex_unlock(&a->verify_lock);
    return r;
}

memtirl_auth_counters_t memtirl_bus_auth_counters(memtirl_bus_auth_t *a)
{
    pthread_mutex_lock(&a->verify_lock);
    memtirl_auth_counters_t c = a->counters;
    pthread_mutex_unlock(&a->verify_lock);
    return c;
}

void memtirl_bus_auth_set_name(memtirl_bus_auth_t *a, const char *name)
{
    snprintf(a->name, sizeof a->name, "%s", name ? name : "memtirl");
}

static void bus_trampoline(const lcm_recv_buf_t *rb, const char *channel, void *u)
{
    bus_sub_t *s = u;
    memtirl_bus_auth_t *a = s->auth;
    size_t plen = 0;
    /* Each subscription has its own window: LCM hands one received buffer to
     * every subscription of its channel in turn, and each must accept it once. */
    memtirl_auth_result_t r =
        verify_impl(a, &s->table, channel, rb->data, rb->data_size, &plen, 1);
    if (r != MEMTIRL_AUTH_OK) {
        /* Runs on the LCM handling thread only; a flood must not flood stderr. */
        uint64_t now = realtime_us();
        ++a->refused_since_log;
        if (now - a->last_log_us >= 1000000u) {
            fprintf(stderr, "%s: refused a %s message on %s (%lld refused since the last report)\n",
                    a->name, memtirl_auth_result_name(r), channel,
                    (long long)a->refused_since_log);
            a->last_log_us = now;
            a->refused_since_log = 0;
        }
        return;
    }
    lcm_recv_buf_t b = *rb;
    b.data_size = (uint32_t)plen;
    s->handler(&b, channel, s->user);
}

lcm_subscription_t *memtirl_bus_subscribe(memtirl_bus_auth_t *a, lcm_t *lcm, const char *channel,
                                          lcm_msg_handler_t handler, void *user)
{
    bus_sub_t *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    s->auth = a;
    s->handler = handler;
    s->user = user;
    lcm_subscription_t *h = lcm_subscribe(lcm, channel, bus_trampoline, s);
    if (!h) {
        free(s);
        return NULL;
    }
    s->next = a->subs;
    a->subs = s;
    return h;
}

void *memtirl_bus_auth_keep(memtirl_bus_auth_t *a, size_t size)
{
    struct kept *k = calloc(1, sizeof *k + size);
    if (!k)
        return NULL;
    k->next = a->kept;
    a->kept = k;
    return k->data;
}
