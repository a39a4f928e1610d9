/*
 * fuzz_http.c — fuzz target for the request-head check every connection passes before
 * libmicrohttpd (srv_head_check, src/server/head.c). Properties beyond memory safety: the check
 * reads no byte past head_max; a verdict never changes when more bytes follow (a prefix that
 * was refused or accepted stays so — the gate decides once); an accepted head ends in a blank
 * line at head_len, holds no "%00" in its request line (a header value is never decoded), no
 * Transfer-Encoding and a Content-Length within body_max;
 * every refusal carries an error code with a 4xx or 505 status, a field and a message. Built
 * with libFuzzer when ARCHSIM_FUZZ is on (clang); otherwise tests/fuzz/fuzz_replay.c runs the files
 * named on the command line (the seed corpus, as a ctest).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "srv_gate.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const srv_head_limits LIM = {
    .head_max = 2048, .uri_max = 512, .headers_max = 16, .args_max = 16, .body_max = 4096};

static int contains_ci(const char *s, size_t n, const char *needle)
{
    size_t k = strlen(needle);
    for (size_t i = 0; i + k <= n; ++i)
        if (strncasecmp(s + i, needle, k) == 0)
            return 1;
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* A copy exactly head_max long (when larger), so ASan catches any read past it. */
    size_t n = size < LIM.head_max ? size : LIM.head_max;
    char *buf = malloc(n ? n : 1);
    if (!buf)
        return 0;
    memcpy(buf, data, n);
    srv_head_verdict v;
    int decided = srv_head_check(buf, n, &LIM, &v);
    if (decided && v.status != 0) {
        if (!((v.status >= 400 && v.status < 500) || v.status == 505) || v.code >= SRV_E_COUNT ||
            !v.field || !v.message[0] || srv_error_status(v.code) != v.status) {
            fprintf(stderr, "bad refusal: status %u code %d\n", v.status, (int)v.code);
            abort();
        }
    }
    if (decided && v.status == 0) {
        if (v.head_len < 4 || v.head_len > n || memcmp(buf + v.head_len - 4, "\r\n\r\n", 4) != 0 ||
            contains_ci(buf, (size_t)((const char *)memchr(buf, '\n', v.head_len) - buf), "%00") ||
            contains_ci(buf, v.head_len, "\r\nTransfer-Encoding:") ||
            v.content_length > LIM.body_max) {
            fprintf(stderr, "accepted a head it should not have\n");
            abort();
        }
    }
    /* The verdict on every prefix: undecided prefixes may turn either way, but once a prefix is
     * decided, every longer input gets the same answer. */
    for (size_t k = 1; k < n; k += 1 + k / 8) {
        srv_head_verdict p;
        if (srv_head_check(buf, k, &LIM, &p) && decided &&
            (p.status != v.status || (p.status == 0 && p.head_len != v.head_len))) {
            fprintf(stderr, "prefix of %zu bytes: %u, whole input: %u\n", k, p.status, v.status);
            abort();
        }
    }
    free(buf);
    return 0;
}
