/*
 * srv_gate.h — archsimd's front door (internal to src/server): the listening sockets, the
 * connection limits and the request-head check that run before libmicrohttpd sees a request.
 *
 * Pieces
 *   srv_head_check  a pure check of the bytes a connection has sent so far (head.c): either
 *                   "need more", "a complete acceptable head", or the JSON error to answer.
 *   srv_gate        one thread (gate.c) that accepts every connection, counts connections per
 *                   client address and in all, peeks at each new connection's head until it is
 *                   complete (within header_timeout of the accept, however slowly it trickles)
 *                   and checks it, then hands the socket to libmicrohttpd (MHD_add_connection)
 *                   — or answers the error itself and closes. libmicrohttpd reads the same
 *                   bytes again (the gate only peeks), so a request it sees has passed the
 *                   check; every response closes its connection, so every request passes it.
 *
 * Threads: srv_head_check is reentrant. The gate's state is its thread's, except the slot
 * counts, which srv_gate_closed (called on libmicrohttpd's threads) releases under the gate's
 * leaf lock mu (never held while calling anything else).
 */
#ifndef SRV_GATE_H
#define SRV_GATE_H

#include <stddef.h>
#include <stdint.h>

#include "srv.h"

typedef struct {
    size_t head_max;    /* bytes of request line + header lines + blank line; 431 above */
    size_t uri_max;     /* bytes of the request target; 414 above */
    size_t headers_max; /* header lines; 431 above */
    size_t args_max;    /* query parameters; 400 (field "query") above */
    size_t body_max;    /* Content-Length; 413 above */
} srv_head_limits;

typedef struct {
    unsigned status;         /* 0: the head is complete and acceptable; else the HTTP status */
    srv_error_code code;     /* the error (status != 0) */
    const char *field;       /* static string naming what was wrong */
    char message[160];       /* for the error body */
    size_t head_len;         /* status 0: bytes of the head, blank line included */
    uint64_t content_length; /* status 0: the declared body length (0 if none) */
} srv_head_verdict;

/* Check the first len bytes a connection sent. Returns 0 when more bytes are needed (no
 * verdict; len < head_max), 1 with *v filled otherwise. Reads at most head_max bytes. */
int srv_head_check(const char *buf, size_t len, const srv_head_limits *lim, srv_head_verdict *v);

typedef struct srv_gate srv_gate;

typedef struct {
    srv_head_limits limits;
    size_t conn_max;         /* connections open at once (gate and libmicrohttpd); 503 above */
    size_t per_ip_max;       /* of them from one client address; 429 above */
    double header_timeout_s; /* accept → complete head, a deadline that bytes do not reset */
    double body_timeout_s;   /* head → complete body (srv_gate_body_due), for the message */
    struct MHD_Daemon *mhd;  /* where accepted heads go (started with MHD_USE_NO_LISTEN_SOCKET) */
    srv_metrics *metrics;    /* borrowed; counts the gate's own replies */
} srv_gate_config;

/* Start the gate thread on the listening sockets fds[0..n) (taken: closed by srv_gate_stop).
 * Returns 0, or -1 with errbuf filled (the fds are closed). */
int srv_gate_start(const srv_gate_config *cfg, const int *fds, size_t n, srv_gate **out,
                   char *errbuf, size_t errcap);
/* Stop accepting: join the thread, close the listening sockets and every connection not yet
 * handed over. Connections libmicrohttpd holds stay counted until srv_gate_closed. */
void srv_gate_stop(srv_gate *g);
/* Free (after libmicrohttpd has stopped: no srv_gate_closed can follow). Accepts NULL. */
void srv_gate_destroy(srv_gate *g);
/* libmicrohttpd closes connection fd (MHD_CONNECTION_NOTIFY_CLOSED, before the close): its slot
 * is free again. Thread-safe; unknown fds are ignored. */
void srv_gate_closed(srv_gate *g, int fd);
/* Handed-over connection fd has a body to come: answer it 408 (field "body") and shut its read
 * side if the body is not complete within seconds; seconds <= 0 says it is complete (the
 * deadline is dropped; srv_gate_closed drops it too). Thread-safe; unknown fds are ignored. */
void srv_gate_body_due(srv_gate *g, int fd, double seconds);
/* Connections open now (the gate's and libmicrohttpd's). Thread-safe. */
size_t srv_gate_open(srv_gate *g);

#endif /* SRV_GATE_H */
