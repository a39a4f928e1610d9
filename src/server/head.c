/*
 * head.c — the check every request head passes before libmicrohttpd sees it (srv_head_check,
 * contract in srv_gate.h). Pure: no I/O, no allocation, no globals; the fuzz target
 * tests/fuzz/fuzz_http.c drives it directly.
 *
 * DESIGN
 *   The gate (gate.c) peeks at a new connection's bytes and calls this until it returns a
 *   verdict. Whatever libmicrohttpd would refuse with its own (HTML) page, or would accept
 *   although it is dangerous, is refused here first with the JSON error shape: a malformed
 *   request line (400), an HTTP version other than 1.0 and 1.1 (505), a target longer than
 *   uri_max (414), %00 in the path or the query (400), more query parameters than args_max
 *   (400, field "query"), a head larger than head_max or with more than headers_max lines
 *   (431), a header line that is not `name: value` or is folded (400), two Content-Length
 *   values that differ or one that is not a decimal number (400), any Transfer-Encoding (411:
 *   bodies come with a Content-Length), and a Content-Length above body_max (413). A head that
 *   passes is therefore one libmicrohttpd parses within its memory pool without an error page.
 */
#include <stdio.h>
#include <string.h>

#include "srv_gate.h"

static int is_tchar(unsigned char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           (c != '\0' && strchr("!#$%&'*+-.^_`|~", c) != NULL);
}

static int verdict(srv_head_verdict *v, unsigned status, srv_error_code code, const char *field,
                   const char *message)
{
    v->status = status;
    v->code = code;
    v->field = field;
    snprintf(v->message, sizeof v->message, "%s", message);
    return 1;
}

/* Case-insensitive equality of a header name with want. */
static int name_is(const char *name, size_t len, const char *want)
{
    if (strlen(want) != len)
        return 0;
    for (size_t i = 0; i < len; ++i) {
        char a = name[i], b = want[i];
        if (a >= 'A' && a <= 'Z')
            a = (char)(a - 'A' + 'a');
        if (b >= 'A' && b <= 'Z')
            b = (char)(b - 'A' + 'a');
        if (a != b)
            return 0;
    }
    return 1;
}

/* The request line [p, p + len): METHOD SP TARGET SP HTTP/1.x. */
static int check_request_line(const char *p, size_t len, const srv_head_limits *lim,
                              srv_head_verdict *v)
{
    size_t i = 0;
    while (i < len && i < 16 && p[i] >= 'A' && p[i] <= 'Z')
        ++i;
    if (i == 0 || i >= len || p[i] != ' ')
        return verdict(v, 400, SRV_E_BAD_REQUEST, "request",
                       "the request line must be METHOD SP TARGET SP HTTP/1.1");
    const char *target = p + i + 1;
    const char *sp = memchr(target, ' ', len - i - 1);
    if (!sp)
        return verdict(v, 400, SRV_E_BAD_REQUEST, "request",
                       "the request line must be METHOD SP TARGET SP HTTP/1.1");
    size_t tlen = (size_t)(sp - target);
    const char *version = sp + 1;
    size_t vlen = len - (size_t)(version - p);
    if (vlen != 8 || memcmp(version, "HTTP/", 5) != 0 || version[6] != '.')
        return verdict(v, 400, SRV_E_BAD_REQUEST, "request",
                       "the request line must be METHOD SP TARGET SP HTTP/1.1");
    if (memcmp(version, "HTTP/1.1", 8) != 0 && memcmp(version, "HTTP/1.0", 8) != 0)
        return verdict(v, 505, SRV_E_HTTP_VERSION, "version",
                       "only HTTP/1.1 and HTTP/1.0 are served");
    if (tlen > lim->uri_max) {
        char msg[96];
        snprintf(msg, sizeof msg, "the request target is longer than %zu bytes", lim->uri_max);
        return verdict(v, 414, SRV_E_URI_TOO_LONG, "path", msg);
    }
    if (tlen == 0 || target[0] != '/')
        return verdict(v, 400, SRV_E_BAD_REQUEST, "path", "the request target must start with /");
    int in_query = 0;
    size_t args = 0;
    for (size_t k = 0; k < tlen; ++k) {
        unsigned char c = (unsigned char)target[k];
        if (c <= 0x20 || c >= 0x7f)
            return verdict(v, 400, SRV_E_BAD_REQUEST, in_query ? "query" : "path",
                           "the request target holds a control, blank or non-ASCII byte");
        if (c == '%' && k + 2 < tlen && target[k + 1] == '0' && target[k + 2] == '0')
            return verdict(v, 400, SRV_E_BAD_REQUEST, in_query ? "query" : "path",
                           in_query ? "%00 (NUL) is not allowed in a query value"
                                    : "%00 (NUL) is not allowed in a path");
        if (c == '#')
            return verdict(v, 400, SRV_E_BAD_REQUEST, "path",
                           "a fragment (#) is never sent in a request");
        if (!in_query && c == '?') {
            in_query = 1;
            args = k + 1 < tlen && target[k + 1] != '&';
        } else if (in_query && c == '&' && k + 1 < tlen && target[k + 1] != '&') {
            ++args;
        }
    }
    if (args > lim->args_max) {
        char msg[96];
        snprintf(msg, sizeof msg, "more than %zu query parameters", lim->args_max);
        return verdict(v, 400, SRV_E_BAD_REQUEST, "query", msg);
    }
    return 0;
}

/* One header line [p, p + len) (no CRLF). Updates the Content-Length state. */
static int check_header(const char *p, size_t len, const srv_head_limits *lim, srv_head_verdict *v,
                        int *have_cl)
{
    if (len > 0 && (p[0] == ' ' || p[0] == '\t'))
        return verdict(v, 400, SRV_E_BAD_REQUEST, "headers",
                       "folded header lines (obs-fold) are not accepted");
    size_t n = 0;
    while (n < len && is_tchar((unsigned char)p[n]))
        ++n;
    if (n == 0 || n >= len || p[n] != ':')
        return verdict(v, 400, SRV_E_BAD_REQUEST, "headers",
                       "a header line must be NAME: VALUE (no blank before the colon)");
    const char *val = p + n + 1;
    size_t vlen = len - n - 1;
    for (size_t k = 0; k < vlen; ++k) {
        unsigned char c = (unsigned char)val[k];
        if ((c < 0x20 && c != '\t') || c == 0x7f)
            return verdict(v, 400, SRV_E_BAD_REQUEST, "headers",
                           "a header value holds a control byte");
    }
    while (vlen && (val[0] == ' ' || val[0] == '\t'))
        ++val, --vlen;
    while (vlen && (val[vlen - 1] == ' ' || val[vlen - 1] == '\t'))
        --vlen;
    if (name_is(p, n, "Transfer-Encoding"))
        return verdict(v, 411, SRV_E_LENGTH_REQUIRED, "Transfer-Encoding",
                       "send the body with a Content-Length (Transfer-Encoding is not accepted)");
    if (!name_is(p, n, "Content-Length"))
        return 0;
    uint64_t cl = 0;
    if (vlen == 0 || vlen > 19)
        return verdict(v, 400, SRV_E_BAD_REQUEST, "Content-Length",
                       "Content-Length must be a decimal number of bytes");
    for (size_t k = 0; k < vlen; ++k) {
        if (val[k] < '0' || val[k] > '9')
            return verdict(v, 400, SRV_E_BAD_REQUEST, "Content-Length",
                           "Content-Length must be a decimal number of bytes");
        cl = cl * 10 + (uint64_t)(val[k] - '0');
    }
    if (*have_cl && cl != v->content_length)
        return verdict(v, 400, SRV_E_BAD_REQUEST, "Content-Length",
                       "Content-Length given twice with different values");
    *have_cl = 1;
    v->content_length = cl;
    if (cl > lim->body_max) {
        char msg[96];
        snprintf(msg, sizeof msg, "request body larger than %zu bytes", lim->body_max);
        return verdict(v, 413, SRV_E_TOO_LARGE, "body", msg);
    }
    return 0;
}

int srv_head_check(const char *buf, size_t len, const srv_head_limits *lim, srv_head_verdict *v)
{
    memset(v, 0, sizeof *v);
    size_t scan = len < lim->head_max ? len : lim->head_max;
    /* The request line first, as soon as it is complete: a bad version or target is answered
     * without waiting for the rest of the head. Only its first line_max bytes decide, so that a
     * verdict never depends on bytes that arrive later. */
    const size_t line_max = lim->uri_max + 32; /* method, blanks, version, CRLF */
    const size_t line_scan = scan < line_max ? scan : line_max;
    const char *eol = NULL;
    for (size_t i = 0; i + 1 < line_scan && !eol; ++i) {
        if (buf[i] == '\r' && buf[i + 1] == '\n')
            eol = buf + i;
        else if (buf[i] == '\n' || buf[i] == '\0' || (buf[i] == '\r' && buf[i + 1] != '\n'))
            return verdict(v, 400, SRV_E_BAD_REQUEST, "request",
                           "request lines must end in CRLF and hold no NUL");
    }
    if (!eol) {
        if (scan >= line_max)
            return verdict(v, 414, SRV_E_URI_TOO_LONG, "path", "the request line is too long");
        if (len >= lim->head_max)
            return verdict(v, 431, SRV_E_HEADERS_TOO_LARGE, "headers",
                           "the request head is too large");
        return 0;
    }
    if (check_request_line(buf, (size_t)(eol - buf), lim, v))
        return 1;
    const char *p = eol + 2, *end = buf + scan;
    size_t lines = 0;
    int have_cl = 0;
    while (p < end) {
        const char *e = p;
        while (e + 1 < end && !(e[0] == '\r' && e[1] == '\n')) {
            if (*e == '\n' || *e == '\0' || *e == '\r')
                return verdict(v, 400, SRV_E_BAD_REQUEST, "headers",
                               "header lines must end in CRLF and hold no NUL");
            ++e;
        }
        if (e + 1 >= end)
            break; /* this line is not complete yet */
        if (e == p) {
            v->head_len = (size_t)(e + 2 - buf);
            return verdict(v, 0, SRV_E_COUNT, NULL, "");
        }
        if (++lines > lim->headers_max) {
            char msg[96];
            snprintf(msg, sizeof msg, "more than %zu header lines", lim->headers_max);
            return verdict(v, 431, SRV_E_HEADERS_TOO_LARGE, "headers", msg);
        }
        if (check_header(p, (size_t)(e - p), lim, v, &have_cl))
            return 1;
        p = e + 2;
    }
    if (len >= lim->head_max) {
        char msg[96];
        snprintf(msg, sizeof msg, "the request head is larger than %zu bytes", lim->head_max);
        return verdict(v, 431, SRV_E_HEADERS_TOO_LARGE, "headers", msg);
    }
    return 0;
}
