/*
 * gate.c — archsimd's front door: accepts connections, enforces the connection limits and the
 * header deadline, checks each request head (head.c) and hands good ones to libmicrohttpd
 * (contract in srv_gate.h).
 *
 * DESIGN
 *   One thread, one edge-triggered epoll set: the listening sockets and every connection whose
 *   head is not complete yet. A new connection takes a slot (refused with a JSON 503 when
 *   conn_max are open, 429 when per_ip_max are open from its address); each time bytes arrive
 *   the gate peeks at them (MSG_PEEK: nothing is consumed, so libmicrohttpd later reads the
 *   request from its first byte) and runs srv_head_check. A complete, acceptable head hands
 *   the socket over; an error is answered here, then the connection is drained for up to
 *   LINGER_S (so that the client reads the answer instead of a reset) and closed. A head not
 *   complete header_timeout_s after the accept gets 408 — a deadline, not an idle timer, so a
 *   byte a second does not keep a connection. The gate allocates nothing per connection
 *   (slots are arrays indexed by descriptor), and the kernel holds the peeked bytes.
 *   After the hand-over, libmicrohttpd names a connection whose body is still arriving
 *   (srv_gate_body_due): if it is not complete body_timeout_s after its head, the gate's sweep
 *   answers 408 on the socket and shuts its read side — libmicrohttpd cannot answer a request
 *   before its body is in, so a stalled or trickled upload would otherwise just be dropped.
 *
 *   Slots: slot[fd].ip is the index of the connection's address in the address table, or -1.
 *   The gate thread takes slots; it releases those of connections it closes itself, and
 *   libmicrohttpd's threads release handed-over ones in srv_gate_closed, which runs before
 *   libmicrohttpd closes the descriptor (so a descriptor number is never reused while its slot
 *   is held). Both under mu.
 */
#define _GNU_SOURCE /* accept4 */
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "srv_gate.h"

#define LINGER_S 2.0 /* draining an answered connection before the close */
#define SWEEP_MS 200 /* deadlines are checked this often */
#define MAX_LISTEN 4

typedef struct {
    unsigned char addr[16]; /* IPv4 in the first 4 bytes */
    int family;             /* 0 = never used */
    size_t count;           /* open connections from it */
} ip_entry;

typedef enum { PEND_NONE = 0, PEND_HEAD, PEND_LINGER } pend_state;

typedef struct {
    int ip;           /* index in ips, -1 = no slot; guarded by mu */
    pend_state state; /* gate thread only */
    double deadline;  /* gate thread only */
    size_t at;        /* index in pending[] (state != PEND_NONE) */
    double body_deadline; /* handed over, its body still arriving: when it is due; 0 = none
                           * (guarded by mu) */
    size_t body_at;       /* index in bodies[] (body_deadline > 0) */
} fd_slot;

struct srv_gate {
    srv_gate_config cfg;
    pthread_t thread;
    int started;
    int epfd, wake_fd;
    int listen_fd[MAX_LISTEN];
    size_t n_listen;
    pthread_mutex_t mu; /* guards slot[].ip, ips, open */
    fd_slot *slot;
    size_t n_slot; /* RLIMIT_NOFILE */
    ip_entry *ips;
    size_t n_ips; /* table size, a power of two > 2 conn_max */
    size_t open;
    int *pending; /* descriptors the gate holds (state != PEND_NONE); gate thread only */
    size_t n_pending;
    int *bodies; /* handed-over descriptors whose body is due by a deadline; guarded by mu */
    size_t n_bodies;
    char *buf; /* head_max bytes for peeking */
};

static double mono_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---------------------------------------------------------------------------------------------
 * Slots (under mu).
 * ------------------------------------------------------------------------------------------- */
static size_t ip_hash(int family, const unsigned char *a)
{
    uint64_t h = 1469598103934665603ull ^ (uint64_t)family;
    for (int i = 0; i < 16; ++i)
        h = (h ^ a[i]) * 1099511628211ull;
    return (size_t)h;
}

/* The table index of the address (inserted with count 0 if new), -1 if the table is full. */
static long ip_find(srv_gate *g, int family, const unsigned char *a)
{
    size_t mask = g->n_ips - 1, i = ip_hash(family, a) & mask;
    long free_at = -1;
    for (size_t probes = 0; probes < g->n_ips; ++probes, i = (i + 1) & mask) {
        ip_entry *e = &g->ips[i];
        if (e->family == family && memcmp(e->addr, a, 16) == 0)
            return (long)i;
        if (e->count == 0 && free_at < 0)
            free_at = (long)i;
        if (e->family == 0)
            break; /* never used: the address is not further on */
    }
    if (free_at >= 0) {
        ip_entry *e = &g->ips[free_at];
        e->family = family;
        memcpy(e->addr, a, 16);
        e->count = 0;
    }
    return free_at;
}

/* Take a slot for fd from addr: 0, or the error code to answer. */
static int slot_take(srv_gate *g, int fd, const struct sockaddr_storage *ss, srv_error_code *why)
{
    unsigned char a[16] = {0};
    int family = ss->ss_family;
    if (family == AF_INET)
        memcpy(a, &((const struct sockaddr_in *)ss)->sin_addr, 4);
    else if (family == AF_INET6)
        memcpy(a, &((const struct sockaddr_in6 *)ss)->sin6_addr, 16);
    int rc = 0;
    pthread_mutex_lock(&g->mu);
    long ip = g->open < g->cfg.conn_max ? ip_find(g, family, a) : -1;
    if (ip < 0) {
        *why = SRV_E_UNAVAILABLE;
        rc = -1;
    } else if (g->ips[ip].count >= g->cfg.per_ip_max) {
        *why = SRV_E_TOO_MANY_CONNECTIONS;
        rc = -1;
    } else {
        g->ips[ip].count++;
        g->open++;
        g->slot[fd].ip = (int)ip;
    }
    pthread_mutex_unlock(&g->mu);
    return rc;
}

static void body_drop_locked(srv_gate *g, int fd)
{
    fd_slot *s = &g->slot[fd];
    if (s->body_deadline <= 0)
        return;
    int last = g->bodies[--g->n_bodies];
    g->bodies[s->body_at] = last;
    g->slot[last].body_at = s->body_at;
    s->body_deadline = 0;
}

static void slot_release_locked(srv_gate *g, int fd)
{
    if (fd < 0 || (size_t)fd >= g->n_slot)
        return;
    body_drop_locked(g, fd);
    if (g->slot[fd].ip < 0)
        return;
    g->ips[g->slot[fd].ip].count--;
    g->open--;
    g->slot[fd].ip = -1;
}

void srv_gate_closed(srv_gate *g, int fd)
{
    pthread_mutex_lock(&g->mu);
    slot_release_locked(g, fd);
    pthread_mutex_unlock(&g->mu);
}

void srv_gate_body_due(srv_gate *g, int fd, double seconds)
{
    if (!g || fd < 0 || (size_t)fd >= g->n_slot)
        return;
    pthread_mutex_lock(&g->mu);
    fd_slot *s = &g->slot[fd];
    if (s->ip >= 0 && seconds > 0) {
        if (s->body_deadline <= 0) {
            s->body_at = g->n_bodies;
            g->bodies[g->n_bodies++] = fd;
        }
        s->body_deadline = mono_now() + seconds;
    } else if (seconds <= 0) {
        body_drop_locked(g, fd);
    }
    pthread_mutex_unlock(&g->mu);
}

size_t srv_gate_open(srv_gate *g)
{
    pthread_mutex_lock(&g->mu);
    size_t n = g->open;
    pthread_mutex_unlock(&g->mu);
    return n;
}

/* ---------------------------------------------------------------------------------------------
 * Connections the gate holds (gate thread).
 * ------------------------------------------------------------------------------------------- */
static void pending_add(srv_gate *g, int fd, pend_state st, double deadline)
{
    fd_slot *s = &g->slot[fd];
    if (s->state == PEND_NONE) {
        s->at = g->n_pending;
        g->pending[g->n_pending++] = fd;
    }
    s->state = st;
    s->deadline = deadline;
}

/* Forget fd (not closed here). */
static void pending_drop(srv_gate *g, int fd)
{
    fd_slot *s = &g->slot[fd];
    if (s->state == PEND_NONE)
        return;
    int last = g->pending[--g->n_pending];
    g->pending[s->at] = last;
    g->slot[last].at = s->at;
    s->state = PEND_NONE;
    epoll_ctl(g->epfd, EPOLL_CTL_DEL, fd, NULL);
}

static void conn_close(srv_gate *g, int fd)
{
    pending_drop(g, fd);
    pthread_mutex_lock(&g->mu);
    slot_release_locked(g, fd); /* before close: the number may be reused at once */
    pthread_mutex_unlock(&g->mu);
    close(fd);
}

static const char *reason(unsigned status)
{
    switch (status) {
    case 400:
        return "Bad Request";
    case 408:
        return "Request Timeout";
    case 411:
        return "Length Required";
    case 413:
        return "Content Too Large";
    case 414:
        return "URI Too Long";
    case 429:
        return "Too Many Requests";
    case 431:
        return "Request Header Fields Too Large";
    case 503:
        return "Service Unavailable";
    case 505:
        return "HTTP Version Not Supported";
    default:
        return "Error";
    }
}

/* Write the JSON error as a whole response (best effort: the socket buffer of a fresh
 * connection takes it at once) and half-close. */
static void send_error(srv_gate *g, int fd, srv_error_code code, const char *field,
                       const char *message)
{
    srv_reply r;
    memset(&r, 0, sizeof r);
    srv_reply_error(&r, code, field, "%s", message);
    char head[256];
    int retry = code == SRV_E_UNAVAILABLE || code == SRV_E_TOO_MANY_CONNECTIONS;
    int n = snprintf(head, sizeof head,
                     "HTTP/1.1 %u %s\r\nContent-Type: application/json\r\nContent-Length: %zu\r\n"
                     "%sConnection: close\r\n\r\n",
                     r.status, reason(r.status), r.len, retry ? "Retry-After: 1\r\n" : "");
    struct iovec iov[2] = {{head, (size_t)n}, {r.body, r.len}};
    struct msghdr mh = {.msg_iov = iov, .msg_iovlen = r.body ? 2 : 1};
    (void)sendmsg(fd, &mh, MSG_NOSIGNAL | MSG_DONTWAIT);
    shutdown(fd, SHUT_WR);
    srv_metrics_http(g->cfg.metrics, r.status);
    free(r.body);
}

/* Answer and keep draining until the client closes or LINGER_S. */
static void answer_and_linger(srv_gate *g, int fd, srv_error_code code, const char *field,
                              const char *message)
{
    send_error(g, fd, code, field, message);
    pending_add(g, fd, PEND_LINGER, mono_now() + LINGER_S);
}

/* Read and drop whatever is there; 1 if the peer has closed or failed. */
static int drain(srv_gate *g, int fd)
{
    for (;;) {
        ssize_t n = recv(fd, g->buf, g->cfg.limits.head_max, MSG_DONTWAIT);
        if (n > 0)
            continue;
        return n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
    }
}

static void hand_over(srv_gate *g, int fd)
{
    pending_drop(g, fd);
    struct sockaddr_storage ss;
    socklen_t sl = sizeof ss;
    if (getpeername(fd, (struct sockaddr *)&ss, &sl) != 0) {
        conn_close(g, fd);
        return;
    }
    if (MHD_add_connection(g->cfg.mhd, fd, (struct sockaddr *)&ss, sl) != MHD_YES) {
        /* libmicrohttpd has closed the socket; its slot may still be held. */
        srv_gate_closed(g, fd);
    }
}

/* Bytes arrived on a connection in its head. */
static void on_head_bytes(srv_gate *g, int fd)
{
    ssize_t n = recv(fd, g->buf, g->cfg.limits.head_max, MSG_PEEK | MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        conn_close(g, fd);
        return;
    }
    if (n < 0)
        return;
    srv_head_verdict v;
    if (!srv_head_check(g->buf, (size_t)n, &g->cfg.limits, &v))
        return; /* wait for more (edge-triggered: the next arrival wakes us) */
    if (v.status == 0) {
        hand_over(g, fd);
        return;
    }
    (void)drain(g, fd);
    answer_and_linger(g, fd, v.code, v.field, v.message);
}

static void on_accept(srv_gate *g, int lfd)
{
    for (;;) {
        struct sockaddr_storage ss;
        socklen_t sl = sizeof ss;
        int fd = accept4(lfd, (struct sockaddr *)&ss, &sl, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0)
            return; /* EAGAIN, or out of descriptors: the backlog waits for the next sweep */
        if ((size_t)fd >= g->n_slot) {
            close(fd);
            continue;
        }
        srv_error_code why = SRV_E_UNAVAILABLE;
        if (slot_take(g, fd, &ss, &why) != 0) {
            send_error(g, fd, why, NULL,
                       why == SRV_E_TOO_MANY_CONNECTIONS ? "too many connections from this address"
                                                         : "too many connections");
            (void)drain(g, fd); /* unread bytes would turn the close into a reset */
            close(fd);
            continue;
        }
        struct epoll_event ev = {.events = EPOLLIN | EPOLLRDHUP | EPOLLET, .data.fd = fd};
        if (epoll_ctl(g->epfd, EPOLL_CTL_ADD, fd, &ev) != 0) {
            conn_close(g, fd);
            continue;
        }
        pending_add(g, fd, PEND_HEAD, mono_now() + g->cfg.header_timeout_s);
        on_head_bytes(g, fd); /* bytes that came with the handshake raise no edge later */
    }
}

/* Bodies past their deadline: answered 408 here (libmicrohttpd cannot answer a request whose
 * body has not arrived), then the read side shut so that libmicrohttpd sees the end and closes
 * the connection (its srv_gate_closed releases the slot). */
static void sweep_bodies(srv_gate *g, double now)
{
    pthread_mutex_lock(&g->mu);
    for (size_t i = 0; i < g->n_bodies;) {
        int fd = g->bodies[i];
        if (now < g->slot[fd].body_deadline) {
            ++i;
            continue;
        }
        body_drop_locked(g, fd); /* moves the last entry to i */
        char msg[96];
        snprintf(msg, sizeof msg, "the request body did not arrive within %g s",
                 g->cfg.body_timeout_s);
        (void)drain(g, fd);
        send_error(g, fd, SRV_E_TIMEOUT, "body", msg);
        shutdown(fd, SHUT_RD);
    }
    pthread_mutex_unlock(&g->mu);
}

static void sweep(srv_gate *g)
{
    double now = mono_now();
    sweep_bodies(g, now);
    for (size_t i = 0; i < g->n_pending;) {
        int fd = g->pending[i];
        fd_slot *s = &g->slot[fd];
        if (now < s->deadline) {
            ++i;
            continue;
        }
        if (s->state == PEND_HEAD) {
            char msg[96];
            snprintf(msg, sizeof msg, "the request head did not arrive within %g s",
                     g->cfg.header_timeout_s);
            (void)drain(g, fd);
            answer_and_linger(g, fd, SRV_E_TIMEOUT, "headers", msg);
            ++i;
        } else {
            conn_close(g, fd); /* moves the last pending entry to i */
        }
    }
}

static int is_listen(const srv_gate *g, int fd)
{
    for (size_t i = 0; i < g->n_listen; ++i)
        if (g->listen_fd[i] == fd)
            return 1;
    return 0;
}

static void *gate_main(void *arg)
{
    srv_gate *g = arg;
    struct epoll_event ev[64];
    double next_sweep = mono_now();
    for (;;) {
        int n = epoll_wait(g->epfd, ev, 64, SWEEP_MS);
        for (int i = 0; i < n; ++i) {
            int fd = ev[i].data.fd;
            if (fd == g->wake_fd)
                return NULL;
            if (is_listen(g, fd)) {
                on_accept(g, fd);
            } else if (g->slot[fd].state == PEND_HEAD) {
                on_head_bytes(g, fd);
            } else if (g->slot[fd].state == PEND_LINGER && drain(g, fd)) {
                conn_close(g, fd);
            }
        }
        double now = mono_now();
        if (now >= next_sweep) {
            sweep(g);
            for (size_t i = 0; i < g->n_listen; ++i)
                on_accept(g, g->listen_fd[i]); /* a backlog left by EMFILE */
            next_sweep = now + SWEEP_MS * 1e-3;
        }
    }
}

/* ---------------------------------------------------------------------------------------------
 * Life cycle.
 * ------------------------------------------------------------------------------------------- */
int srv_gate_start(const srv_gate_config *cfg, const int *fds, size_t n, srv_gate **out,
                   char *errbuf, size_t errcap)
{
    *out = NULL;
    srv_gate *g = calloc(1, sizeof *g);
    if (!g || n > MAX_LISTEN) {
        for (size_t i = 0; i < n; ++i)
            close(fds[i]);
        free(g);
        snprintf(errbuf, errcap, "gate: out of memory");
        return -1;
    }
    g->cfg = *cfg;
    g->epfd = g->wake_fd = -1;
    for (size_t i = 0; i < n; ++i)
        g->listen_fd[g->n_listen++] = fds[i];
    pthread_mutex_init(&g->mu, NULL);
    struct rlimit rl;
    g->n_slot = getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY
                    ? (size_t)rl.rlim_cur
                    : 65536;
    g->n_ips = 16;
    while (g->n_ips < 2 * cfg->conn_max + 2)
        g->n_ips *= 2;
    g->slot = calloc(g->n_slot, sizeof *g->slot);
    g->ips = calloc(g->n_ips, sizeof *g->ips);
    g->pending = calloc(g->n_slot, sizeof *g->pending);
    g->bodies = calloc(g->n_slot, sizeof *g->bodies);
    g->buf = malloc(cfg->limits.head_max + 1);
    g->epfd = epoll_create1(EPOLL_CLOEXEC);
    g->wake_fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    if (!g->slot || !g->ips || !g->pending || !g->bodies || !g->buf || g->epfd < 0 || g->wake_fd < 0) {
        snprintf(errbuf, errcap, "gate: %s", strerror(errno ? errno : ENOMEM));
        goto fail;
    }
    for (size_t i = 0; i < g->n_slot; ++i)
        g->slot[i].ip = -1;
    struct epoll_event ev = {.events = EPOLLIN, .data.fd = g->wake_fd};
    int ok = epoll_ctl(g->epfd, EPOLL_CTL_ADD, g->wake_fd, &ev) == 0;
    for (size_t i = 0; ok && i < g->n_listen; ++i) {
        struct epoll_event le = {.events = EPOLLIN, .data.fd = g->listen_fd[i]};
        ok = epoll_ctl(g->epfd, EPOLL_CTL_ADD, g->listen_fd[i], &le) == 0;
    }
    if (!ok) {
        snprintf(errbuf, errcap, "gate: epoll: %s", strerror(errno));
        goto fail;
    }
    int rc = pthread_create(&g->thread, NULL, gate_main, g);
    if (rc != 0) {
        snprintf(errbuf, errcap, "gate: pthread_create: %s", strerror(rc));
        goto fail;
    }
    g->started = 1;
    *out = g;
    return 0;
fail:
    srv_gate_stop(g);
    srv_gate_destroy(g);
    return -1;
}

void srv_gate_stop(srv_gate *g)
{
    if (!g)
        return;
    if (g->started) {
        uint64_t one = 1;
        ssize_t w = write(g->wake_fd, &one, sizeof one);
        (void)w;
        pthread_join(g->thread, NULL);
        g->started = 0;
    }
    for (size_t i = 0; i < g->n_listen; ++i)
        close(g->listen_fd[i]);
    g->n_listen = 0;
    while (g->pending && g->n_pending > 0)
        conn_close(g, g->pending[g->n_pending - 1]);
}

void srv_gate_destroy(srv_gate *g)
{
    if (!g)
        return;
    if (g->epfd >= 0)
        close(g->epfd);
    if (g->wake_fd >= 0)
        close(g->wake_fd);
    free(g->slot);
    free(g->ips);
    free(g->pending);
    free(g->bodies);
    free(g->buf);
    pthread_mutex_destroy(&g->mu);
    free(g);
}
