/* Runs firmware/core/mac.c on lines from stdin, one answer line each, so
 * tests/test_mac.py can hold the C (host with ASan and UBSan, and ARM
 * under qemu-arm) to the published vectors and to the Python MAC.
 *   tag KEY MSG        -> tag TAG           one shot (mac_tag)
 *   inc KEY MSG CHUNK  -> tag TAG           begin, update CHUNK bytes at a time, final
 *   eq A B             -> eq 0|1            mac_equal over A's length
 *   rep KEY MSG N      -> tag TAG           mac_tag N times (instruction counts
 *                                           under qemu-arm: MAC.md)
 * KEY is 32 hex digits, MSG any even number ("-" for the empty message),
 * TAG the whole 16-byte tag. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mac.h"

#define MSG_MAX 1024

static char line[4 * MSG_MAX];
static qu8 msg[MSG_MAX], key[MAC_KEY_BYTES], other[MSG_MAX];

static int hex_in(const char *s, qu8 *out, int cap)
{
    int n = 0;
    unsigned v;
    if (strcmp(s, "-") == 0)
        return 0;
    while (s[0] && s[1] && n < cap && sscanf(s, "%2x", &v) == 1) {
        out[n++] = (qu8)v;
        s += 2;
    }
    return n;
}

static void tag_out(const qu8 *t)
{
    int i;
    printf("tag ");
    for (i = 0; i < MAC_TAG_BYTES; i++)
        printf("%02x", t[i]);
    printf("\n");
}

int main(void)
{
    mac_key k;
    mac_ctx c;
    qu8 tag[MAC_TAG_BYTES];
    char *cmd, *a, *b, *chunk;
    int len, n, at, step;

    while (fgets(line, sizeof line, stdin)) {
        cmd = strtok(line, " \t\r\n");
        a = strtok(NULL, " \t\r\n");
        b = strtok(NULL, " \t\r\n");
        chunk = strtok(NULL, " \t\r\n");
        if (!cmd || !a || !b)
            continue;
        if (strcmp(cmd, "eq") == 0) {
            n = hex_in(a, msg, MSG_MAX);
            hex_in(b, other, MSG_MAX);
            printf("eq %d\n", mac_equal(msg, other, (qu8)n));
            continue;
        }
        if (hex_in(a, key, MAC_KEY_BYTES) != MAC_KEY_BYTES) {
            printf("error key\n");
            continue;
        }
        len = hex_in(b, msg, MSG_MAX);
        mac_key_setup(&k, key);
        if (strcmp(cmd, "tag") == 0) {
            mac_tag(&k, msg, (qu16)len, tag);
        } else if (strcmp(cmd, "rep") == 0 && chunk && (step = atoi(chunk)) > 0) {
            while (step--)
                mac_tag(&k, msg, (qu16)len, tag);
        } else if (strcmp(cmd, "inc") == 0 && chunk && (step = atoi(chunk)) > 0) {
            mac_begin(&c, &k);
            for (at = 0; at < len; at += step)
                mac_update(&c, msg + at, (qu16)(len - at < step ? len - at : step));
            mac_final(&c, tag);
        } else {
            printf("error command\n");
            continue;
        }
        tag_out(tag);
    }
    return 0;
}
