/*
 * query.c — what the endpoint handlers read from a request before acting on it: query
 * parameters (collected once, checked against the endpoint's names), ids, paging, methods and
 * the checks every POST of a body makes. A leaf: it calls nothing in http.c, api.c or studies.c
 * (contracts in srv_reply.h).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <microhttpd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "codec.h"
#include "srv.h"

const char *const srv_no_args[] = {NULL};

/* A positive decimal integer of at most 18 digits. */
int srv_parse_id(const char *s, size_t len, int64_t *out)
{
    if (len == 0 || len > 18)
        return 0;
    int64_t v = 0;
    for (size_t i = 0; i < len; ++i) {
        if (s[i] < '0' || s[i] > '9')
            return 0;
        v = v * 10 + (s[i] - '0');
    }
    if (v <= 0)
        return 0;
    *out = v;
    return 1;
}

static enum MHD_Result collect_arg(void *cls, enum MHD_ValueKind kind, const char *key,
                                   const char *value)
{
    srv_query *q = cls;
    if (q->n == SRV_MAX_QUERY_ARGS) {
        q->overflow = 1;
        return MHD_NO;
    }
    q->name[q->n] = key;
    q->value[q->n] = value;
    q->n++;
    return MHD_YES;
}

/* Collect and check: every name must be in allowed (NULL-terminated), none twice, each with a
 * value. Returns 0, or -1 after filling reply. */
int srv_query_parse(const srv_request *req, const char *const *allowed, srv_query *q,
                    srv_reply *reply)
{
    memset(q, 0, sizeof *q);
    MHD_get_connection_values(req->conn, MHD_GET_ARGUMENT_KIND, collect_arg, q);
    if (q->overflow) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "query", "more than %d query parameters",
                        SRV_MAX_QUERY_ARGS);
        return -1;
    }
    for (size_t i = 0; i < q->n; ++i) {
        const char *const *a = allowed;
        while (*a && strcmp(*a, q->name[i]) != 0)
            ++a;
        if (!*a) {
            char name[64];
            srv_sanitize(name, sizeof name, q->name[i], strlen(q->name[i]));
            srv_reply_error(reply, SRV_E_BAD_REQUEST, name, "unknown query parameter '%s'", name);
            return -1;
        }
        if (!q->value[i] || !q->value[i][0]) {
            srv_reply_error(reply, SRV_E_BAD_REQUEST, q->name[i], "query parameter '%s' is empty",
                            q->name[i]);
            return -1;
        }
        for (size_t j = 0; j < i; ++j) {
            if (strcmp(q->name[j], q->name[i]) == 0) {
                srv_reply_error(reply, SRV_E_BAD_REQUEST, q->name[i],
                                "query parameter '%s' given twice", q->name[i]);
                return -1;
            }
        }
    }
    return 0;
}

const char *srv_query_get(const srv_query *q, const char *name)
{
    for (size_t i = 0; i < q->n; ++i)
        if (strcmp(q->name[i], name) == 0)
            return q->value[i];
    return NULL;
}

/* limit: 1..SRV_LIST_LIMIT_MAX, default SRV_LIST_LIMIT_DEFAULT. Returns 0 or -1 (reply filled). */
int srv_query_limit(const srv_query *q, size_t *limit, srv_reply *reply)
{
    const char *v = srv_query_get(q, "limit");
    int64_t n = SRV_LIST_LIMIT_DEFAULT;
    if (v && (!srv_parse_id(v, strlen(v), &n) || n > SRV_LIST_LIMIT_MAX)) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "limit", "limit must be an integer in 1..%d",
                        SRV_LIST_LIMIT_MAX);
        return -1;
    }
    *limit = (size_t)n;
    return 0;
}

/* A decimal number, the whole string: [+-] digits [. digits] [e [+-] digits] (no hex, no
 * inf/nan, no blanks — strtod alone would take "0x12" as 18). */
static int is_decimal(const char *v)
{
    const char *p = v;
    if (*p == '+' || *p == '-')
        ++p;
    size_t digits = 0;
    while (*p >= '0' && *p <= '9')
        ++p, ++digits;
    if (*p == '.') {
        ++p;
        while (*p >= '0' && *p <= '9')
            ++p, ++digits;
    }
    if (digits == 0)
        return 0;
    if (*p == 'e' || *p == 'E') {
        ++p;
        if (*p == '+' || *p == '-')
            ++p;
        if (!(*p >= '0' && *p <= '9'))
            return 0;
        while (*p >= '0' && *p <= '9')
            ++p;
    }
    return *p == '\0';
}

int srv_query_real(const srv_query *q, const char *name, int *has, double *out, srv_reply *reply)
{
    const char *v = srv_query_get(q, name);
    *has = 0;
    if (!v)
        return 0;
    char *end = NULL;
    double d = is_decimal(v) ? strtod(v, &end) : NAN;
    if (!end || *end != '\0' || !isfinite(d)) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, name, "%s must be a finite decimal number", name);
        return -1;
    }
    *has = 1;
    *out = d;
    return 0;
}

int srv_query_id_page(const srv_query *q, size_t *limit, int64_t *cursor, srv_reply *reply)
{
    if (srv_query_limit(q, limit, reply) != 0)
        return -1;
    *cursor = 0;
    const char *cv = srv_query_get(q, "cursor");
    if (cv && !srv_parse_id(cv, strlen(cv), cursor)) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "cursor",
                        "cursor must be a next_cursor value from a previous page");
        return -1;
    }
    return 0;
}

/* Content type application/json, parameters allowed (charset). */
int srv_is_json_type(const char *ct)
{
    if (!ct)
        return 0;
    while (*ct == ' ')
        ++ct;
    size_t n = strlen("application/json");
    return strncasecmp(ct, "application/json", n) == 0 &&
           (ct[n] == '\0' || ct[n] == ';' || ct[n] == ' ');
}

int srv_method_ok(const srv_request *req, unsigned allowed, srv_reply *reply)
{
    unsigned m = 0;
    if (strcmp(req->method, "GET") == 0 || strcmp(req->method, "HEAD") == 0)
        m = SRV_M_GET;
    else if (strcmp(req->method, "POST") == 0)
        m = SRV_M_POST;
    if (m & allowed)
        return 1;
    char meth[16];
    srv_sanitize(meth, sizeof meth, req->method, strlen(req->method));
    srv_reply_error(reply, SRV_E_METHOD, "method", "method %s is not allowed here", meth);
    reply->allow = allowed == (SRV_M_GET | SRV_M_POST) ? "GET, HEAD, POST"
                   : allowed == SRV_M_GET              ? "GET, HEAD"
                                                       : "POST";
    return 0;
}

int srv_submit_check(const srv_request *req, const char *what, srv_reply *reply)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return -1;
    const char *ct =
        MHD_lookup_connection_value(req->conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_TYPE);
    if (!srv_is_json_type(ct)) {
        srv_reply_error(reply, SRV_E_MEDIA_TYPE, "Content-Type",
                        "the %s must be sent as application/json", what);
        return -1;
    }
    if (atomic_load(&req->ctx->stopping)) {
        srv_reply_error(reply, SRV_E_UNAVAILABLE, NULL, "the daemon is shutting down");
        reply->retry_after = 5;
        return -1;
    }
    return 0;
}
