/* Test helper for the Python bus signer (learner/python/tests/test_bus.py):
 * signs or verifies one message with the C library (common/bus), reading
 * the message on stdin and writing the result on stdout.
 *   bus_auth_tool sign KEY_FILE CHANNEL    payload in, payload + trailer out
 *   bus_auth_tool verify KEY_FILE CHANNEL  signed message in, payload out;
 *                                          the result name goes to stderr
 * Exit 0 on success, 1 when verification refuses the message, 64 on usage,
 * 66 when the key cannot be read. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "memtirl/bus_auth.h"

#define MAX_MESSAGE (1 << 20)

int main(int argc, char **argv)
{
    if (argc != 4 || (strcmp(argv[1], "sign") != 0 && strcmp(argv[1], "verify") != 0)) {
        fprintf(stderr, "usage: %s sign|verify KEY_FILE CHANNEL < in > out\n", argv[0]);
        return 64;
    }
    uint8_t key[MEMTIRL_BUS_KEY_BYTES];
    char err[256];
    if (memtirl_bus_key_load(argv[2], key, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        return 66;
    }
    static uint8_t buf[MAX_MESSAGE + MEMTIRL_BUS_TRAILER_BYTES];
    size_t len = fread(buf, 1, MAX_MESSAGE, stdin);
    memtirl_bus_auth_t *a = memtirl_bus_auth_create(key, 0, err, sizeof err);
    if (!a) {
        fprintf(stderr, "%s\n", err);
        return 70;
    }
    int rc = 0;
    if (argv[1][0] == 's') {
        if (memtirl_bus_auth_sign(a, argv[3], buf, len, buf + len) != 0) {
            fprintf(stderr, "signing failed\n");
            rc = 70;
        } else {
            fwrite(buf, 1, len + MEMTIRL_BUS_TRAILER_BYTES, stdout);
        }
    } else {
        size_t plen = 0;
        memtirl_auth_result_t r = memtirl_bus_auth_verify(a, argv[3], buf, len, &plen);
        fprintf(stderr, "%s\n", memtirl_auth_result_name(r));
        if (r == MEMTIRL_AUTH_OK)
            fwrite(buf, 1, plen, stdout);
        else
            rc = 1;
    }
    memtirl_bus_auth_destroy(a);
    return rc;
}
