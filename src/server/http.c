/*
 * http.c — libmicrohttpd glue for archsimd: the listening sockets and the gate in front
 * (srv_gate.h), daemon start/stop, per-request state, the body cap, deadline and budget,
 * bearer-token auth and turning an srv_reply into an MHD response. Routing and the endpoints
 * are in api.c.
 *
 * DESIGN
 *   archsimd binds its sockets itself and gives them to the gate, which checks each request
 *   head and hands the connection to libmicrohttpd (MHD_USE_NO_LISTEN_SOCKET,
 *   MHD_add_connection); libmicrohttpd runs its own thread pool. Every response carries
 *   "Connection: close", so each request of a connection is a new connection through the gate.
 *   The access handler is called once with the headers, then once per body chunk, then once
 *   more with no data. Per-request state (the body buffer) is allocated on the first call and
 *   freed in the completed callback — whatever happened to the connection. The body is capped
 *   (the gate answers a Content-Length above --body-max with 413 before the body is read),
 *   grown as it arrives, must arrive within --body-timeout of the headers (a deadline: the gate
 *   answers 408 when it passes, srv_gate_body_due, since libmicrohttpd cannot queue a response
 *   mid-upload; libmicrohttpd's idle timeout, a little later, backs it up), and all bodies
 *   in flight share --body-budget bytes: past it a request gets 503 before its body is read.
 */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <errno.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "codec.h"
#include "srv.h"
#include "srv_gate.h"

struct srv_http {
    struct MHD_Daemon *daemon;
    _Atomic(srv_gate *) gate; /* set after MHD starts; read by its threads in connection_cb */
    srv_ctx *ctx;
};

typedef struct {
    char *body;
    size_t len, cap;
    int too_large;
    int timed_out; /* the body missed --body-timeout: the rest is dropped */
    int fd;        /* the connection's socket while the gate holds a body deadline, else -1 */
    size_t reserved; /* bytes of --body-budget held (released in completed_cb) */
    double t0;       /* monotonic time of the first call */
} req_state;

static double mono_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Reserve n bytes of the body budget; 0, or -1 when it is spent. */
static int budget_take(srv_ctx *ctx, size_t n)
{
    size_t cur = atomic_load(&ctx->body_bytes);
    do {
        if (n > ctx->cfg->body_budget - cur || cur > ctx->cfg->body_budget)
            return -1;
    } while (!atomic_compare_exchange_weak(&ctx->body_bytes, &cur, cur + n));
    return 0;
}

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
    if (r->csp) {
        ok &= MHD_add_response_header(resp, "Content-Security-Policy", r->csp) == MHD_YES;
        ok &= MHD_add_response_header(resp, "Referrer-Policy", "no-referrer") == MHD_YES;
        ok &= MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache") == MHD_YES;
    }
    /* Every body is what its Content-Type says: no browser may guess another type. */
    ok &= MHD_add_response_header(resp, "X-Content-Type-Options", "nosniff") == MHD_YES;
    /* One request per connection: the next one goes through the gate's head check again. */
    ok &= MHD_add_response_header(resp, MHD_HTTP_HEADER_CONNECTION, "close") == MHD_YES;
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
    if (!cfg->token[0] || strcmp(path, "/v1/health") == 0 || srv_dashboard_path(path))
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
    srv_http *h = cls;
    srv_ctx *ctx = h->ctx;
    const srv_config *cfg = ctx->cfg;
    req_state *rs = *con_cls;
    if (!rs) {
        rs = calloc(1, sizeof *rs);
        if (!rs)
            return MHD_NO;
        rs->fd = -1;
        *con_cls = rs;
        if (!token_ok(cfg, conn, url)) {
            rs->too_large = 1; /* discard any body */
            return send_error(ctx, conn, SRV_E_UNAUTHORIZED, "Authorization",
                              "a valid bearer token is required");
        }
        rs->t0 = mono_now();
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
            if (end != cl && n > 0) {
                if (budget_take(ctx, (size_t)n) != 0) {
                    rs->too_large = 1;
                    srv_reply r;
                    memset(&r, 0, sizeof r);
                    srv_reply_error(&r, SRV_E_UNAVAILABLE, "body",
                                    "too many request bodies in flight (%zu bytes); try again",
                                    cfg->body_budget);
                    r.retry_after = 1;
                    return send_reply(ctx, conn, &r);
                }
                rs->reserved = (size_t)n;
                /* The gate answers 408 at the deadline; libmicrohttpd's idle timeout, later,
                 * only backs it up. */
                const union MHD_ConnectionInfo *ci =
                    MHD_get_connection_info(conn, MHD_CONNECTION_INFO_CONNECTION_FD);
                rs->fd = ci ? (int)ci->connect_fd : -1;
                srv_gate_body_due(atomic_load(&h->gate), rs->fd, (double)cfg->body_timeout_s);
                MHD_set_connection_option(conn, MHD_CONNECTION_OPTION_TIMEOUT,
                                          (unsigned int)cfg->body_timeout_s + SRV_BODY_GRACE_S);
            }
        }
        return MHD_YES;
    }
    if (*upload_data_size != 0) {
        size_t n = *upload_data_size;
        *upload_data_size = 0;
        if (rs->too_large)
            return MHD_YES;
        if (mono_now() - rs->t0 > cfg->body_timeout_s) {
            /* A deadline, not an idle timer: trickling does not extend it. The rest is dropped;
             * the gate answers 408 (a response cannot be queued mid-upload), or the last call
             * does when the body completes first. */
            rs->timed_out = 1;
            return MHD_YES;
        }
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
    if (rs->fd >= 0)
        srv_gate_body_due(atomic_load(&h->gate), rs->fd, 0); /* the body is in */
    if (rs->timed_out && !rs->too_large) {
        char msg[96];
        snprintf(msg, sizeof msg, "the request body did not arrive within %u s",
                 cfg->body_timeout_s);
        return send_error(ctx, conn, SRV_E_TIMEOUT, "body", msg);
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
    srv_ctx *ctx = cls;
    req_state *rs = *con_cls;
    if (rs) {
        if (rs->reserved)
            atomic_fetch_sub(&ctx->body_bytes, rs->reserved);
        free(rs->body);
        free(rs);
        *con_cls = NULL;
    }
}

static void connection_cb(void *cls, struct MHD_Connection *conn, void **socket_context,
                          enum MHD_ConnectionNotificationCode toe)
{
    (void)socket_context;
    srv_http *h = cls;
    srv_gate *g = atomic_load(&h->gate);
    if (toe != MHD_CONNECTION_NOTIFY_CLOSED || !g)
        return;
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(conn, MHD_CONNECTION_INFO_CONNECTION_FD);
    if (ci)
        srv_gate_closed(g, ci->connect_fd);
}

/* A listening socket on host:port (port 0 = any). Returns the descriptor, or -1 with errbuf. */
static int listen_on(const char *host, unsigned port, char *errbuf, size_t errcap)
{
    struct sockaddr_storage ss;
    memset(&ss, 0, sizeof ss);
    struct sockaddr_in *sa4 = (struct sockaddr_in *)&ss;
    struct sockaddr_in6 *sa6 = (struct sockaddr_in6 *)&ss;
    socklen_t sl;
    if (inet_pton(AF_INET, host, &sa4->sin_addr) == 1) {
        sa4->sin_family = AF_INET;
        sa4->sin_port = htons((uint16_t)port);
        sl = sizeof *sa4;
    } else if (inet_pton(AF_INET6, host, &sa6->sin6_addr) == 1) {
        sa6->sin6_family = AF_INET6;
        sa6->sin6_port = htons((uint16_t)port);
        sl = sizeof *sa6;
    } else {
        snprintf(errbuf, errcap, "--listen: '%s' is not an IPv4 or IPv6 address", host);
        return -1;
    }
    int fd = socket(ss.ss_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    int one = 1;
    int ok = fd >= 0 && setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) == 0;
    if (ok && ss.ss_family == AF_INET6)
        ok = setsockopt(fd, IPPROTO_IPV6, IPV6_V6ONLY, &one, sizeof one) == 0;
    ok = ok && bind(fd, (struct sockaddr *)&ss, sl) == 0 && listen(fd, 1024) == 0;
    if (!ok) {
        snprintf(errbuf, errcap, "could not listen on %s%s%s:%u: %s",
                 strchr(host, ':') ? "[" : "", host, strchr(host, ':') ? "]" : "", port,
                 strerror(errno));
        if (fd >= 0)
            close(fd);
        return -1;
    }
    return fd;
}

static unsigned bound_port_of(int fd)
{
    struct sockaddr_storage ss;
    socklen_t sl = sizeof ss;
    if (getsockname(fd, (struct sockaddr *)&ss, &sl) != 0)
        return 0;
    return ntohs(ss.ss_family == AF_INET6 ? ((struct sockaddr_in6 *)&ss)->sin6_port
                                          : ((struct sockaddr_in *)&ss)->sin_port);
}

int srv_http_start(srv_ctx *ctx, srv_http **out, unsigned *bound_port, char *errbuf, size_t errcap)
{
    *out = NULL;
    const srv_config *cfg = ctx->cfg;
    int fds[2];
    size_t n = 0;
    fds[0] = listen_on(cfg->listen_host, cfg->port, errbuf, errcap);
    if (fds[0] < 0)
        return -1;
    n = 1;
    *bound_port = bound_port_of(fds[0]);
    if (strcmp(cfg->listen_host, "127.0.0.1") == 0) {
        /* The same port on IPv6 loopback, so that "localhost" works whichever family a client
         * tries first. A host without IPv6 keeps the IPv4 socket alone. */
        char why[160];
        fds[1] = listen_on("::1", *bound_port, why, sizeof why);
        if (fds[1] >= 0)
            n = 2;
        else
            fprintf(stderr, "archsimd: %s (serving IPv4 loopback only)\n", why);
    }
    srv_http *h = calloc(1, sizeof *h);
    if (!h) {
        snprintf(errbuf, errcap, "out of memory");
        goto fail;
    }
    h->ctx = ctx;
    h->daemon = MHD_start_daemon(
        MHD_USE_AUTO_INTERNAL_THREAD | MHD_USE_NO_LISTEN_SOCKET | MHD_USE_ITC | MHD_USE_ERROR_LOG,
        0, NULL, NULL, access_cb, h, MHD_OPTION_THREAD_POOL_SIZE,
        (unsigned int)cfg->http_threads, MHD_OPTION_NOTIFY_COMPLETED, completed_cb, ctx,
        MHD_OPTION_NOTIFY_CONNECTION, connection_cb, h, MHD_OPTION_CONNECTION_TIMEOUT,
        (unsigned int)SRV_IDLE_TIMEOUT_S, MHD_OPTION_CONNECTION_LIMIT,
        (unsigned int)(cfg->conn_max + 16), MHD_OPTION_CONNECTION_MEMORY_LIMIT,
        (size_t)SRV_MHD_POOL_BYTES, MHD_OPTION_END);
    if (!h->daemon) {
        snprintf(errbuf, errcap, "could not start libmicrohttpd");
        goto fail;
    }
    srv_gate_config gc = {.limits = {.head_max = SRV_HEAD_MAX,
                                     .uri_max = SRV_URI_MAX,
                                     .headers_max = SRV_HEADERS_MAX,
                                     .args_max = SRV_MAX_QUERY_ARGS,
                                     .body_max = cfg->body_max},
                          .conn_max = cfg->conn_max,
                          .per_ip_max = cfg->per_ip_max,
                          .header_timeout_s = cfg->header_timeout_s,
                          .body_timeout_s = cfg->body_timeout_s,
                          .mhd = h->daemon,
                          .metrics = ctx->metrics};
    srv_gate *g = NULL;
    int rc = srv_gate_start(&gc, fds, n, &g, errbuf, errcap);
    n = 0; /* taken */
    if (rc != 0)
        goto fail;
    atomic_store(&h->gate, g);
    *out = h;
    return 0;
fail:
    for (size_t i = 0; i < n; ++i)
        close(fds[i]);
    if (h && h->daemon)
        MHD_stop_daemon(h->daemon);
    free(h);
    return -1;
}

void srv_http_stop(srv_http *http)
{
    if (!http)
        return;
    srv_gate *g = atomic_load(&http->gate);
    srv_gate_stop(g);              /* no new connection reaches libmicrohttpd */
    MHD_stop_daemon(http->daemon); /* in-flight requests finish; their slots are released */
    srv_gate_destroy(g);
    free(http);
}
