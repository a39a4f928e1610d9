/*
 * http.c — libmicrohttpd glue for archsimd: daemon start/stop, per-request state, the body
 * cap, bearer-token auth, the error shape and turning an srv_reply into an MHD response.
 * Routing and the endpoints are in api.c.
 *
 * DESIGN
 *   libmicrohttpd runs its own thread pool (MHD_USE_AUTO_INTERNAL_THREAD + THREAD_POOL_SIZE).
 *   The access handler is called once with the headers, then once per body chunk, then once
 *   more with no data. Per-request state (the body buffer) is allocated on the first call and
 *   freed in the completed callback — whatever happened to the connection. The body is capped:
 *   a Content-Length above the cap is refused with 413 on the first call (the body is never
 *   read); a chunked body that grows past it is discarded as it arrives and answered with 413
 *   at the end. Nothing here allocates in proportion to anything but the capped body.
 */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>

#include "codec.h"
#include "srv.h"

/* One libmicrohttpd daemon per listening socket: the --listen address, and [::1] beside a
 * 127.0.0.1 default. */
#define SRV_HTTP_SOCKETS 2

struct srv_http {
    struct MHD_Daemon *daemon[SRV_HTTP_SOCKETS];
    size_t n;
    srv_ctx *ctx;
};

typedef struct {
    char *body;
    size_t len, cap;
    int too_large;
} req_state;

/* Send a reply; frees its body (MHD takes it). */
static enum MHD_Result send_reply(srv_ctx *ctx, struct MHD_Connection *conn, srv_reply *r)
{
    struct MHD_Response *resp;
    if (r->stream.read) {
        /* A body made while it is sent (stream.c); MHD calls done whatever happens. */
        resp = MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, SRV_STREAM_CHUNK,
                                                 r->stream.read, r->stream.cls, r->stream.done);
        if (!resp)
            r->stream.done(r->stream.cls);
        free(r->body);
        memset(&r->stream, 0, sizeof r->stream);
    } else if (r->body) {
        resp = MHD_create_response_from_buffer_with_free_callback(r->len, r->body, free);
        if (!resp)
            free(r->body);
    } else {
        resp = MHD_create_response_from_buffer(0, NULL, MHD_RESPMEM_PERSISTENT);
    }
    r->body = NULL;
    if (!resp)
        return MHD_NO;
    int ok = 1;
    if (r->content_type)
        ok &=
            MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, r->content_type) == MHD_YES;
    if (r->allow)
        ok &= MHD_add_response_header(resp, MHD_HTTP_HEADER_ALLOW, r->allow) == MHD_YES;
    if (r->etag_buf[0])
        ok &= MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, r->etag_buf) == MHD_YES;
    if (r->retry_after > 0) {
        char ra[16];
        snprintf(ra, sizeof ra, "%d", r->retry_after);
        ok &= MHD_add_response_header(resp, MHD_HTTP_HEADER_RETRY_AFTER, ra) == MHD_YES;
    }
    if (r->status == MHD_HTTP_UNAUTHORIZED)
        ok &= MHD_add_response_header(resp, MHD_HTTP_HEADER_WWW_AUTHENTICATE, "Bearer") == MHD_YES;
    enum MHD_Result rc = ok ? MHD_queue_response(conn, r->status, resp) : MHD_NO;
    MHD_destroy_response(resp);
    srv_metrics_http(ctx->metrics, r->status);
    return rc;
}

static enum MHD_Result send_error(srv_ctx *ctx, struct MHD_Connection *conn, srv_error_code code,
                                  const char *field, const char *message)
{
    srv_reply r;
    memset(&r, 0, sizeof r);
    srv_reply_error(&r, code, field, "%s", message);
    return send_reply(ctx, conn, &r);
}

/* Constant-time comparison of the presented bearer token. */
static int token_ok(const srv_config *cfg, struct MHD_Connection *conn, const char *path)
{
    if (!cfg->token[0] || strcmp(path, "/v1/health") == 0)
        return 1;
    const char *h =
        MHD_lookup_connection_value(conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_AUTHORIZATION);
    /* RFC 9110: the scheme is case-insensitive, then one or more spaces. */
    if (!h || strncasecmp(h, "Bearer", 6) != 0 || h[6] != ' ')
        return 0;
    h += 6;
    while (*h == ' ')
        ++h;
    size_t n = strlen(cfg->token), m = strlen(h);
    unsigned char diff = (unsigned char)(n != m);
    for (size_t i = 0; i < n; ++i)
        diff |= (unsigned char)(cfg->token[i] ^ (i < m ? h[i] : 0));
    return diff == 0;
}

static enum MHD_Result access_cb(void *cls, struct MHD_Connection *conn, const char *url,
                                 const char *method, const char *version, const char *upload_data,
                                 size_t *upload_data_size, void **con_cls)
{
    srv_ctx *ctx = cls;
    const srv_config *cfg = ctx->cfg;
    req_state *rs = *con_cls;
    if (!rs) {
        rs = calloc(1, sizeof *rs);
        if (!rs)
            return MHD_NO;
        *con_cls = rs;
        if (!token_ok(cfg, conn, url)) {
            rs->too_large = 1; /* discard any body */
            return send_error(ctx, conn, SRV_E_UNAUTHORIZED, "Authorization",
                              "a valid bearer token is required");
        }
        const char *cl =
            MHD_lookup_connection_value(conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
        if (cl) {
            char *end = NULL;
            unsigned long long n = strtoull(cl, &end, 10);
            if (end != cl && n > cfg->body_max) {
                rs->too_large = 1;
                char msg[96];
                snprintf(msg, sizeof msg, "request body larger than %zu bytes", cfg->body_max);
                return send_error(ctx, conn, SRV_E_TOO_LARGE, "body", msg);
            }
        }
        return MHD_YES;
    }
    if (*upload_data_size != 0) {
        size_t n = *upload_data_size;
        *upload_data_size = 0;
        if (rs->too_large)
            return MHD_YES;
        if (n > cfg->body_max - rs->len) {
            rs->too_large = 1;
            free(rs->body);
            rs->body = NULL;
            rs->len = rs->cap = 0;
            return MHD_YES;
        }
        if (rs->len + n + 1 > rs->cap) {
            size_t cap = rs->cap ? rs->cap : 4096;
            while (cap < rs->len + n + 1)
                cap *= 2;
            if (cap > cfg->body_max + 1)
                cap = cfg->body_max + 1;
            char *nb = realloc(rs->body, cap);
            if (!nb)
                return MHD_NO;
            rs->body = nb;
            rs->cap = cap;
        }
        memcpy(rs->body + rs->len, upload_data, n);
        rs->len += n;
        rs->body[rs->len] = '\0';
        return MHD_YES;
    }
    if (rs->too_large) {
        char msg[96];
        snprintf(msg, sizeof msg, "request body larger than %zu bytes", cfg->body_max);
        return send_error(ctx, conn, SRV_E_TOO_LARGE, "body", msg);
    }
    srv_request req = {.ctx = ctx,
                       .conn = conn,
                       .method = method,
                       .path = url,
                       .body = rs->body ? rs->body : "",
                       .body_len = rs->len};
    srv_reply reply;
    memset(&reply, 0, sizeof reply);
    srv_api_dispatch(&req, &reply);
    return send_reply(ctx, conn, &reply);
}

static void completed_cb(void *cls, struct MHD_Connection *conn, void **con_cls,
                         enum MHD_RequestTerminationCode toe)
{
    req_state *rs = *con_cls;
    if (rs) {
        free(rs->body);
        free(rs);
        *con_cls = NULL;
    }
}

/* Start one daemon on host:port. Returns NULL with errbuf filled. */
static struct MHD_Daemon *start_one(srv_ctx *ctx, const char *host, unsigned port, char *errbuf,
                                    size_t errcap)
{
    const srv_config *cfg = ctx->cfg;
    struct sockaddr_storage ss;
    memset(&ss, 0, sizeof ss);
    struct sockaddr_in *sa4 = (struct sockaddr_in *)&ss;
    struct sockaddr_in6 *sa6 = (struct sockaddr_in6 *)&ss;
    unsigned flags = MHD_USE_AUTO_INTERNAL_THREAD | MHD_USE_ERROR_LOG;
    if (inet_pton(AF_INET, host, &sa4->sin_addr) == 1) {
        sa4->sin_family = AF_INET;
        sa4->sin_port = htons((uint16_t)port);
    } else if (inet_pton(AF_INET6, host, &sa6->sin6_addr) == 1) {
        sa6->sin6_family = AF_INET6;
        sa6->sin6_port = htons((uint16_t)port);
        flags |= MHD_USE_IPv6;
    } else {
        snprintf(errbuf, errcap, "--listen: '%s' is not an IPv4 or IPv6 address", host);
        return NULL;
    }
    struct MHD_Daemon *d = MHD_start_daemon(
        flags, (uint16_t)port, NULL, NULL, access_cb, ctx, MHD_OPTION_SOCK_ADDR,
        (struct sockaddr *)&ss, MHD_OPTION_THREAD_POOL_SIZE, (unsigned int)cfg->http_threads,
        MHD_OPTION_NOTIFY_COMPLETED, completed_cb, NULL, MHD_OPTION_CONNECTION_TIMEOUT,
        (unsigned int)60, MHD_OPTION_CONNECTION_LIMIT, (unsigned int)4000,
        MHD_OPTION_LISTENING_ADDRESS_REUSE, (unsigned int)1, MHD_OPTION_END);
    if (!d)
        snprintf(errbuf, errcap, "could not listen on %s%s%s:%u", strchr(host, ':') ? "[" : "",
                 host, strchr(host, ':') ? "]" : "", port);
    return d;
}

int srv_http_start(srv_ctx *ctx, srv_http **out, unsigned *bound_port, char *errbuf, size_t errcap)
{
    *out = NULL;
    const srv_config *cfg = ctx->cfg;
    srv_http *h = calloc(1, sizeof *h);
    if (!h) {
        snprintf(errbuf, errcap, "out of memory");
        return -1;
    }
    h->ctx = ctx;
    h->daemon[0] = start_one(ctx, cfg->listen_host, cfg->port, errbuf, errcap);
    if (!h->daemon[0]) {
        free(h);
        return -1;
    }
    h->n = 1;
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(h->daemon[0], MHD_DAEMON_INFO_BIND_PORT);
    *bound_port = info ? info->port : cfg->port;
    if (srv_http_dual_loopback(cfg)) {
        /* The same port on IPv6 loopback, so that "localhost" works whichever family a client
         * tries first. A host without IPv6 keeps the IPv4 socket alone. */
        char why[128];
        h->daemon[1] = start_one(ctx, "::1", *bound_port, why, sizeof why);
        if (h->daemon[1])
            h->n = 2;
        else
            fprintf(stderr, "archsimd: %s (serving IPv4 loopback only)\n", why);
    }
    *out = h;
    return 0;
}

int srv_http_dual_loopback(const srv_config *cfg)
{
    return strcmp(cfg->listen_host, "127.0.0.1") == 0;
}

void srv_http_stop(srv_http *http)
{
    if (!http)
        return;
    for (size_t i = 0; i < http->n; ++i)
        MHD_stop_daemon(http->daemon[i]);
    free(http);
}
