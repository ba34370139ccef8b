/* Message authentication for the memtirl LCM bus.
 *
 * LCM promises no authentication: any process that can reach a daemon's UDP
 * port can publish on any channel. Every memtirl message therefore carries a
 * trailer appended after its LCM encoding:
 *
 *   [LCM payload][sender u64][sequence u64][Poly1305 tag 16 bytes]["MTA1" magic 4][version u8 = 2]
 *
 * (integers big-endian, like LCM's own). The tag is Poly1305 under a key
 * used for this message only, the first 32 bytes of XChaCha20's keystream
 * under the bus key with the nonce sender || sequence || 8 zero bytes. It
 * covers a domain tag, the version, the channel name, the sender, the
 * sequence and the payload, so a message signed for one channel is refused on
 * another. (Version 1 was HMAC-SHA256 with a 32-byte MAC; its messages are
 * refused as MEMTIRL_AUTH_UNKNOWN_VERSION.) Because the trailer
 * comes after the payload, lcm-spy and the Java decoders (which ignore
 * trailing bytes) still decode every message.
 *
 * The sequence is max(previous + 1, CLOCK_REALTIME in microseconds): it is
 * strictly increasing per sender and doubles as a signing time, which lets a
 * receiver that has just started refuse a recording replayed from the past
 * (see memtirl_bus_auth_set_max_age).
 *
 * Receivers verify and strip the trailer before any decoder sees a byte, and
 * keep a 128-message sliding window per (sender, channel) in a fixed table;
 * see memtirl_bus_auth_verify for the rules and the eviction policy.
 *
 * All functions are thread-safe for one object: signing and verifying each
 * take their own mutex. Nothing here throws or calls exit(). */
#ifndef MEMTIRL_BUS_AUTH_H
#define MEMTIRL_BUS_AUTH_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MEMTIRL_BUS_KEY_BYTES 32
#define MEMTIRL_BUS_MAC_BYTES 16
#define MEMTIRL_BUS_TRAILER_BYTES (8 + 8 + MEMTIRL_BUS_MAC_BYTES + 4 + 1)
#define MEMTIRL_BUS_AUTH_VERSION 2
/* Senders remembered for replay protection, and the window of each. */
#define MEMTIRL_BUS_REPLAY_SLOTS 64
#define MEMTIRL_BUS_REPLAY_WINDOW 128
/* Default bound on a message's age (see memtirl_bus_auth_set_max_age). */
#define MEMTIRL_BUS_DEFAULT_MAX_AGE_US (30LL * 1000000LL)

/** Why a received message was accepted or refused. */
typedef enum memtirl_auth_result {
    MEMTIRL_AUTH_OK = 0,
    MEMTIRL_AUTH_UNSIGNED,        /**< no trailer (too short or no magic) */
    MEMTIRL_AUTH_BAD_MAC,         /**< wrong key, or any bit changed */
    MEMTIRL_AUTH_REPLAYED,        /**< sequence seen, below the window, or too old */
    MEMTIRL_AUTH_UNKNOWN_VERSION, /**< magic present, version not understood */
    MEMTIRL_AUTH_NRESULTS
} memtirl_auth_result_t;

/** Counters of every verify call, by result; for status messages. */
typedef struct memtirl_auth_counters {
    int64_t accepted;
    int64_t unsigned_msgs;
    int64_t bad_mac;
    int64_t replayed;
    int64_t unknown_version;
    int64_t evictions; /**< replay-table slots reused for a new (sender, channel) */
} memtirl_auth_counters_t;

typedef struct memtirl_bus_auth memtirl_bus_auth_t;

/** Short stable name of a result ("ok", "unsigned", "bad_mac", ...). */
const char *memtirl_auth_result_name(memtirl_auth_result_t r);

/**
 * Reads a key file: 64 hexadecimal digits (256 bits), surrounding white space
 * allowed. Refuses a file that is not a regular file, is not owned by the
 * effective user, or is readable or writable by group or others.
 * @return 0, or -1 with a message naming the file and the problem in err.
 */
int memtirl_bus_key_load(const char *path, uint8_t key[MEMTIRL_BUS_KEY_BYTES], char *err,
                         size_t errlen);

/**
 * Creates a new key file with mode 0600 (fails if the file exists) holding a
 * key from the kernel's random generator.
 * @return 0, or -1 with a message in err.
 */
int memtirl_bus_key_generate(const char *path, char *err, size_t errlen);

/**
 * Creates an authenticating object for a key. sender_id 0 picks a random one
 * (each process run should have its own). A fixed sender_id is for tests
 * only: two live objects with one key and one sender id could sign two
 * messages with the same (sender, sequence), i.e. the same Poly1305 key,
 * which lets an observer forge messages under that one pair.
 * @return the object, or NULL with a message in err.
 */
memtirl_bus_auth_t *memtirl_bus_auth_create(const uint8_t key[MEMTIRL_BUS_KEY_BYTES],
                                            uint64_t sender_id, char *err, size_t errlen);

/**
 * Creates an object that neither signs nor verifies (--no-auth): publish
 * sends bare LCM encodings, verify accepts everything and strips a trailer
 * that carries the magic, so that lcm-spy-only debugging and signed peers
 * still work. Only for explicit debugging.
 */
memtirl_bus_auth_t *memtirl_bus_auth_create_disabled(char *err, size_t errlen);

/**
 * The usual start-up rule of every memtirl process: key_file (from
 * --key-file) if not NULL, else the MEMTIRL_KEY_FILE environment variable;
 * with no_auth set, a disabled object; with neither, NULL and a message
 * that says how to give a key.
 */
memtirl_bus_auth_t *memtirl_bus_auth_from_options(const char *key_file, int no_auth, char *err,
                                                  size_t errlen);

void memtirl_bus_auth_destroy(memtirl_bus_auth_t *a);

/** 1 when the object signs and verifies, 0 for --no-auth. */
int memtirl_bus_auth_enabled(const memtirl_bus_auth_t *a);
uint64_t memtirl_bus_auth_sender(const memtirl_bus_auth_t *a);

/**
 * Bounds the age of an accepted message: its sequence (a signing time in
 * microseconds) must not be older than now - max_age_us. This is what stops
 * a recorded message from being replayed into a receiver that has not seen
 * its sender yet (after a restart or an eviction). 0 disables the bound
 * (only for hosts whose clocks cannot be compared).
 */
void memtirl_bus_auth_set_max_age(memtirl_bus_auth_t *a, int64_t max_age_us);

/**
 * Signs payload[0..len) for channel: writes MEMTIRL_BUS_TRAILER_BYTES bytes
 * into trailer and advances the sequence.
 * @return 0, or -1 (disabled object, channel too long, crypto failure).
 */
int memtirl_bus_auth_sign(memtirl_bus_auth_t *a, const char *channel, const void *payload,
                          size_t len, uint8_t trailer[MEMTIRL_BUS_TRAILER_BYTES]);

/**
 * Publishes payload on channel through lcm (an lcm_t *, given as void * so
 * that this header needs no LCM include) with a trailer appended; a disabled
 * object publishes the bare payload.
 * @return lcm_publish's result, or -1 when signing failed.
 */
int memtirl_bus_auth_publish(memtirl_bus_auth_t *a, void *lcm, const char *channel,
                             const void *payload, size_t len);

/**
 * As memtirl_bus_auth_publish for a payload already in a buffer with room
 * for the trailer: buf[0..len) is the payload, cap its capacity (at least
 * len + MEMTIRL_BUS_TRAILER_BYTES when signing); the trailer is written at
 * buf + len, so the payload is not copied. The encoders of
 * MEMTIRL_BUS_DEFINE_PUBLISH and memtirl::bus_publish use it.
 * @return lcm_publish's result, or -1 (signing failed, buffer too small).
 */
int memtirl_bus_auth_publish_buf(memtirl_bus_auth_t *a, void *lcm, const char *channel,
                                 uint8_t *buf, size_t len, size_t cap);

/**
 * Verifies a received message and, on success, sets *payload_len to the
 * length of the LCM payload (the trailer stripped). Counts every call.
 * Order: trailer present (else UNSIGNED), version (else UNKNOWN_VERSION),
 * MAC in constant time (else BAD_MAC), then age and window (else REPLAYED).
 * Only an authentic message touches the replay table, so forged messages
 * cannot evict anyone.
 * Window: per (sender, channel), the highest sequence seen and a bitmap of
 * the 128 sequences below it; a higher sequence slides the window, one
 * inside it is accepted once, one below it is refused.
 * Eviction: when all MEMTIRL_BUS_REPLAY_SLOTS slots are taken, the slot
 * accepted longest ago is reused and its highest sequence raises a floor
 * below which no new (sender, channel) is accepted, so an evicted sender's
 * old messages cannot be replayed either.
 */
memtirl_auth_result_t memtirl_bus_auth_verify(memtirl_bus_auth_t *a, const char *channel,
                                              const void *data, size_t len, size_t *payload_len);

/**
 * The checks of memtirl_bus_auth_verify without the window and the age
 * bound, for recorded data (an LCM log, a saved message), where the same
 * message legitimately appears again later. Counted like verify. A disabled
 * object strips a trailer that carries the magic and accepts everything.
 */
memtirl_auth_result_t memtirl_bus_auth_check_recorded(memtirl_bus_auth_t *a, const char *channel,
                                                      const void *data, size_t len,
                                                      size_t *payload_len);

/** A copy of the counters (taken under the verify lock). */
memtirl_auth_counters_t memtirl_bus_auth_counters(memtirl_bus_auth_t *a);

#ifdef __cplusplus
}
#endif

#endif
