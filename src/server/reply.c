/*
 * reply.c — archsimd's replies: the error shape of SRV_ERROR_TABLE, JSON bodies, the mapping of
 * store failures, paged lists and the small JSON values shared by the endpoint files. A leaf:
 * it calls nothing in http.c, api.c or studies.c (contracts in srv_reply.h).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "codec.h"
#include "srv_reply.h"

static const unsigned error_status[] = {
#define SRV_X_STATUS(name, status, slug) status,
    SRV_ERROR_TABLE(SRV_X_STATUS)
#undef SRV_X_STATUS
};
static const char *const error_slug[] = {
#define SRV_X_SLUG(name, status, slug) slug,
    SRV_ERROR_TABLE(SRV_X_SLUG)
#undef SRV_X_SLUG
};

unsigned srv_error_status(srv_error_code code)
{
    return error_status[code];
}

void srv_sanitize(char *dst, size_t cap, const char *src, size_t len)
{
    size_t o = 0;
    for (size_t i = 0; src && i < len && src[i] && o + 1 < cap; ++i) {
        unsigned char c = (unsigned char)src[i];
        dst[o++] = (c >= 0x20 && c < 0x7f) ? (char)c : '?';
    }
    if (cap)
        dst[o] = '\0';
}

void srv_reply_json(srv_reply *r, unsigned status, char *text)
{
    if (!text) {
        srv_reply_error(r, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    free(r->body);
    r->status = status;
    r->body = text;
    r->len = strlen(text);
    r->content_type = "application/json";
}

void srv_reply_error(srv_reply *r, srv_error_code code, const char *field, const char *fmt, ...)
{
    char raw[512], msg[512], fld[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(raw, sizeof raw, fmt, ap);
    va_end(ap);
    srv_sanitize(msg, sizeof msg, raw, sizeof raw);
    if (field)
        srv_sanitize(fld, sizeof fld, field, strlen(field));
    json_t *e = json_pack("{s:{s:s,s:s,s:o}}", "error", "code", error_slug[code], "message", msg,
                          "field", field ? json_string(fld) : json_null());
    char *text = e ? codec_dumps(e, 0, 0) : NULL;
    json_decref(e);
    free(r->body);
    r->body = NULL;
    r->len = 0;
    r->status = error_status[code];
    r->content_type = "application/json";
    r->etag_buf[0] = '\0'; /* an error is never a cacheable representation */
    if (text) {
        r->body = text;
        r->len = strlen(text);
    }
}

void srv_reply_obj(srv_reply *r, unsigned status, json_t *obj)
{
    char *text = obj ? codec_dumps(obj, 0, 0) : NULL;
    json_decref(obj);
    srv_reply_json(r, status, text);
}

/* Map a store failure to a reply: busy → 503, anything else → 500. */
void srv_reply_store_error(srv_reply *r, const store_error *err)
{
    if (err->code == STORE_EBUSY) {
        srv_reply_error(r, SRV_E_UNAVAILABLE, NULL, "database busy: %s", err->message);
        r->retry_after = 1;
        return;
    }
    srv_reply_error(r, SRV_E_INTERNAL, NULL, "database error: %s", err->message);
}

/* RFC 3339 UTC with milliseconds, or JSON null for 0. */
json_t *srv_time_json(int64_t ms)
{
    if (ms <= 0)
        return json_null();
    time_t s = (time_t)(ms / 1000);
    struct tm tm;
    gmtime_r(&s, &tm);
    char buf[96];
    snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
             tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, (int)(ms % 1000));
    return json_string(buf);
}

/* Parse stored JSON text (NULL → null). Stored text is ours, so a parse failure is a null. */
json_t *srv_stored_json(const char *text)
{
    if (!text)
        return json_null();
    json_t *v = json_loads(text, JSON_DECODE_ANY | JSON_ALLOW_NUL, NULL);
    return v ? v : json_null();
}

void srv_reply_id_page(srv_reply *r, const char *name, json_t *arr, size_t n, size_t limit)
{
    json_t *next = json_null();
    if (n == limit && n > 0) {
        json_t *last = json_array_get(arr, n - 1);
        char buf[32];
        snprintf(buf, sizeof buf, "%lld",
                 (long long)json_integer_value(json_object_get(last, "id")));
        json_decref(next);
        next = json_string(buf);
    }
    srv_reply_obj(r, 200, json_pack("{s:o,s:o}", name, arr, "next_cursor", next));
}

void srv_reply_lookup_error(srv_reply *r, store_status rc, const store_error *err, const char *what,
                            int64_t id)
{
    if (rc == STORE_ENOTFOUND)
        srv_reply_error(r, SRV_E_NOT_FOUND, "id", "no %s %lld", what, (long long)id);
    else if (rc == STORE_ECONFLICT)
        srv_reply_error(r, SRV_E_CONFLICT, "id", "%s", err->message);
    else
        srv_reply_store_error(r, err);
}
