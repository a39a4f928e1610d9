/*
 * srv_reply.h — what an archsimd handler answers (internal to src/server; reply.c).
 *
 * Errors: HTTP failures are one table (SRV_ERROR_TABLE) mapping a stable code to a status; the
 * reply body is always {"error": {"code", "message", "field"}} and matches openapi.yaml.
 * Every function here is reentrant and touches only its arguments.
 */
#ifndef SRV_REPLY_H
#define SRV_REPLY_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include <jansson.h>

#include "store.h"

#define SRV_ERROR_TABLE(X)                                                                         \
    X(SRV_E_BAD_REQUEST, 400, "bad_request")                                                       \
    X(SRV_E_UNAUTHORIZED, 401, "unauthorized")                                                     \
    X(SRV_E_NOT_FOUND, 404, "not_found")                                                           \
    X(SRV_E_METHOD, 405, "method_not_allowed")                                                     \
    X(SRV_E_NOT_ACCEPTABLE, 406, "not_acceptable")                                                 \
    X(SRV_E_TIMEOUT, 408, "request_timeout")                                                       \
    X(SRV_E_CONFLICT, 409, "conflict")                                                             \
    X(SRV_E_LENGTH_REQUIRED, 411, "length_required")                                               \
    X(SRV_E_TOO_LARGE, 413, "payload_too_large")                                                   \
    X(SRV_E_URI_TOO_LONG, 414, "uri_too_long")                                                     \
    X(SRV_E_MEDIA_TYPE, 415, "unsupported_media_type")                                             \
    X(SRV_E_TOO_MANY_CONNECTIONS, 429, "too_many_connections")                                     \
    X(SRV_E_HEADERS_TOO_LARGE, 431, "header_fields_too_large")                                     \
    X(SRV_E_INTERNAL, 500, "internal")                                                             \
    X(SRV_E_QUEUE_FULL, 503, "queue_full")                                                         \
    X(SRV_E_UNAVAILABLE, 503, "unavailable")                                                       \
    X(SRV_E_HTTP_VERSION, 505, "http_version_not_supported")

typedef enum {
#define SRV_X_ENUM(name, status, slug) name,
    SRV_ERROR_TABLE(SRV_X_ENUM)
#undef SRV_X_ENUM
        SRV_E_COUNT
} srv_error_code;

/* A body produced while it is sent (stream.c): read has libmicrohttpd's content-reader
 * contract (bytes copied into buf, at most max; MHD_CONTENT_READER_END_OF_STREAM at the end),
 * done releases cls once the response is finished or abandoned. */
typedef struct {
    ssize_t (*read)(void *cls, uint64_t pos, char *buf, size_t max);
    void (*done)(void *cls);
    void *cls;
} srv_stream;

/* What a handler answers. body is malloc'ed (or NULL) and owned by the reply; a reply with
 * stream.read set sends that instead (and owns stream.cls). */
typedef struct {
    unsigned status;
    char *body;
    size_t len;
    srv_stream stream;
    const char *content_type; /* static string */
    const char *allow;        /* 405: static list of methods */
    char etag_buf[72];        /* ETag header value, "" = none */
    int retry_after;          /* seconds, 0 = no header */
    const char *csp;          /* static Content-Security-Policy (the dashboard), NULL = none */
} srv_reply;

/* Fill reply with the error shape. field may be NULL (null in JSON); fmt is printf-like. Any
 * text copied from the request is made printable ASCII first. */
void srv_reply_error(srv_reply *r, srv_error_code code, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* Take a malloc'ed JSON text as the body (NULL → 500 out of memory). */
void srv_reply_json(srv_reply *r, unsigned status, char *text);

/* 200 {name: arr, next_cursor}: arr (taken) holds n objects with an "id"; next_cursor is the
 * last id when the page is full (n == limit), else null. */
void srv_reply_id_page(srv_reply *r, const char *name, json_t *arr, size_t n, size_t limit);
/* A failed lookup of WHAT id: STORE_ENOTFOUND → 404 "no WHAT ID" (field id), STORE_ECONFLICT →
 * 409 with the store's message, anything else as srv_reply_store_error. */
void srv_reply_lookup_error(srv_reply *r, store_status rc, const store_error *err, const char *what,
                            int64_t id);
/* The object as the body (taken; NULL → 500 out of memory). */
void srv_reply_obj(srv_reply *r, unsigned status, json_t *obj);
/* A store failure: busy → 503 with Retry-After, anything else → 500. */
void srv_reply_store_error(srv_reply *r, const store_error *err);
/* Stored JSON text parsed (NULL or unparsable → null). New reference. */
json_t *srv_stored_json(const char *text);
/* RFC 3339 UTC with milliseconds, or JSON null for 0. New reference. */
json_t *srv_time_json(int64_t ms);
/* The status of an error code (SRV_ERROR_TABLE). */
unsigned srv_error_status(srv_error_code code);

/* Copy src into dst (cap bytes) replacing anything outside printable ASCII by '?'. */
void srv_sanitize(char *dst, size_t cap, const char *src, size_t len);

#endif /* SRV_REPLY_H */
