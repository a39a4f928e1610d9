/*
 * jsonw.c — the codec's JSON text writer: a growable (optionally streaming) buffer, shortest
 * round-trip number formatting, string escaping and a serialiser for jansson values.
 *
 * DESIGN. jansson prints reals with %.17g (0.1 becomes 0.10000000000000001) and has no notion of
 * a streaming sink, so every text this module emits goes through codec_buf: canonical scene text
 * must not depend on how a number was spelt in the input, and a result with 10^6 numbers must
 * not need a tree of 10^6 json_t. Shortest form: %.15g reads back exactly iff some %.pg with
 * p <= 15 does (15-digit decimals are coarser than doubles, so at most one lies in a double's
 * rounding interval), which lets full-precision values skip the p = 1..14 tries. The candidates
 * are cut from one %.17e conversion instead of one snprintf per precision (the C library's
 * conversion is the expensive part); where cutting could round differently from printf (the
 * dropped digits are exactly 5000...), the candidate comes from snprintf itself. Whether a
 * candidate reads back is decided from its digits by Clinger's exact fast path where it applies
 * (decimal_reads_back), by strtod elsewhere: the same answer, without the library's slow path.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec_int.h"

void codec_buf_init(codec_buf *b, codec_write_fn sink, void *user)
{
    memset(b, 0, sizeof *b);
    b->sink = sink;
    b->user = user;
    b->status = ARCH_OK;
}

void codec_buf_fini(codec_buf *b)
{
    if (!b)
        return;
    free(b->data);
    b->data = NULL;
    b->len = b->cap = 0;
}

void codec_buf_reset(codec_buf *b)
{
    b->len = 0;
    if (b->data)
        b->data[0] = '\0';
    b->status = ARCH_OK;
}

char *codec_buf_take(codec_buf *b)
{
    char *out = NULL;
    if (b->status == ARCH_OK && !b->data) {
        out = malloc(1);
        if (out)
            out[0] = '\0';
    } else if (b->status == ARCH_OK) {
        out = b->data;
        b->data = NULL;
    }
    codec_buf_fini(b);
    return out;
}

arch_status codec_buf_status(const codec_buf *b)
{
    return b->status;
}

arch_status codec_buf_flush(codec_buf *b)
{
    if (b->status != ARCH_OK || !b->sink || b->len == 0)
        return b->status;
    if (b->sink(b->user, b->data, b->len) != 0)
        b->status = ARCH_EINTERNAL;
    b->len = 0;
    return b->status;
}

static int buf_reserve(codec_buf *b, size_t extra)
{
    if (b->status != ARCH_OK)
        return -1;
    if (b->len + extra + 1 <= b->cap)
        return 0;
    size_t cap = b->cap ? b->cap : 256;
    while (cap < b->len + extra + 1) {
        if (cap > SIZE_MAX / 2) {
            b->status = ARCH_ENOMEM;
            return -1;
        }
        cap *= 2;
    }
    char *p = realloc(b->data, cap);
    if (!p) {
        b->status = ARCH_ENOMEM;
        return -1;
    }
    b->data = p;
    b->cap = cap;
    return 0;
}

void codec_buf_put(codec_buf *b, const char *s, size_t n)
{
    if (buf_reserve(b, n) != 0)
        return;
    memcpy(b->data + b->len, s, n);
    b->len += n;
    b->data[b->len] = '\0';
    if (b->sink && b->len >= CODEC_BUF_FLUSH)
        codec_buf_flush(b);
}

void codec_buf_puts(codec_buf *b, const char *s)
{
    codec_buf_put(b, s, strlen(s));
}

void codec_buf_putc(codec_buf *b, char c)
{
    codec_buf_put(b, &c, 1);
}

void codec_buf_vprintf(codec_buf *b, const char *fmt, va_list ap)
{
    if (b->status != ARCH_OK)
        return;
    char small[512];
    va_list aq;
    va_copy(aq, ap);
    int k = vsnprintf(small, sizeof small, fmt, aq);
    va_end(aq);
    if (k < 0) {
        b->status = ARCH_EINTERNAL;
        return;
    }
    if ((size_t)k < sizeof small) {
        codec_buf_put(b, small, (size_t)k);
        return;
    }
    if (buf_reserve(b, (size_t)k) != 0)
        return;
    vsnprintf(b->data + b->len, (size_t)k + 1, fmt, ap);
    b->len += (size_t)k;
    if (b->sink && b->len >= CODEC_BUF_FLUSH)
        codec_buf_flush(b);
}

void codec_buf_printf(codec_buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    codec_buf_vprintf(b, fmt, ap);
    va_end(ap);
}

/* Rewrite the exponent of a %g result in place: "1e-06" -> "1e-6", "2.5e+20" -> "2.5e20". */
static size_t tidy_exponent(char *s)
{
    char *e = strchr(s, 'e');
    if (!e)
        return strlen(s);
    char *src = e + 1, *dst = e + 1;
    if (*src == '+')
        ++src;
    else if (*src == '-')
        *dst++ = *src++;
    while (*src == '0' && src[1] != '\0')
        ++src;
    memmove(dst, src, strlen(src) + 1);
    return strlen(s);
}

/* A finite non-zero double as decimal digits: value = (-1)^neg 0.d[0]d[1]... x 10^(exp+1),
 * i.e. d[0] is the digit of 10^exp. */
typedef struct {
    char d[18];
    int n;
    int exp;
    int neg;
} decimal;

__extension__ typedef unsigned __int128 codec_u128;

/* The 18 digits of |v| (1e-5 <= |v| < 1e17) as %.17e gives them, from exact integer arithmetic:
 * |v| = m 2^e (m < 2^53), so |v| 10^q with q = 17 - exp <= 22 is m 10^q 2^e, m 10^q < 2^127,
 * and the 18-digit integer is its quotient by 2^-e, rounded to nearest with ties to even as
 * printf rounds in the default mode. The exponent estimate from log10 is checked against the
 * quotient (it must have 18 digits) and moved by one when it is off. 0 outside that range (the
 * caller then asks the C library). */
static int decimal_of_exact(double v, decimal *x)
{
    const double a = fabs(v);
    if (!(a >= 1e-5 && a < 1e17))
        return 0;
    static const uint64_t p10[20] = {1u,
                                     10u,
                                     100u,
                                     1000u,
                                     10000u,
                                     100000u,
                                     1000000u,
                                     10000000u,
                                     100000000u,
                                     1000000000u,
                                     10000000000u,
                                     100000000000u,
                                     1000000000000u,
                                     10000000000000u,
                                     100000000000000u,
                                     1000000000000000u,
                                     10000000000000000u,
                                     100000000000000000u,
                                     1000000000000000000u,
                                     10000000000000000000u};
    int E2;
    const uint64_t m = (uint64_t)ldexp(frexp(a, &E2), 53); /* exact: a = m 2^(E2 - 53) */
    const int e = E2 - 53;
    int X = (int)floor(log10(a));
    for (int tries = 0; tries < 3; ++tries) {
        const int q = 17 - X;
        if (q < 0 || q > 22)
            return 0;
        const codec_u128 p = q <= 19 ? (codec_u128)p10[q] : (codec_u128)p10[19] * p10[q - 19];
        const codec_u128 num = (codec_u128)m * p;
        codec_u128 F, rem = 0, half = 0;
        if (e >= 0) {
            F = num << e;
        } else {
            const int sh = -e;
            F = num >> sh;
            rem = num & ((((codec_u128)1) << sh) - 1);
            half = ((codec_u128)1) << (sh - 1);
        }
        if (F >= p10[18]) {
            ++X;
            continue;
        }
        if (F < p10[17]) {
            --X;
            continue;
        }
        uint64_t N = (uint64_t)F + (rem > half || (rem == half && rem != 0 && (F & 1)));
        if (N == p10[18]) {
            N = p10[17];
            ++X;
        }
        x->neg = v < 0.0;
        for (int i = 17; i >= 0; --i) {
            x->d[i] = (char)('0' + N % 10);
            N /= 10;
        }
        x->n = 18;
        x->exp = X;
        return 1;
    }
    return 0;
}

/* The 18 significant digits of %.17e (correctly rounded by the C library). */
static void decimal_of(double v, decimal *x)
{
    if (decimal_of_exact(v, x))
        return;
    char tmp[40];
    snprintf(tmp, sizeof tmp, "%.17e", v);
    const char *p = tmp;
    x->neg = *p == '-';
    p += x->neg;
    x->d[0] = *p++;
    ++p; /* '.' */
    for (int i = 1; i < 18; ++i)
        x->d[i] = *p++;
    x->n = 18;
    x->exp = atoi(p + 1);
}

/* Round x to p < 18 digits. The 18-digit x is itself rounded, so the result equals %.{p}e of
 * the exact value unless the dropped digits are exactly 5000...: then return 0 (ambiguous). */
static int decimal_round(const decimal *x, int p, decimal *r)
{
    *r = *x;
    r->n = p;
    int up = x->d[p] > '5';
    if (x->d[p] == '5') {
        for (int i = p + 1; i < x->n && !up; ++i)
            up = x->d[i] != '0';
        if (!up)
            return 0;
    }
    if (!up)
        return 1;
    int i = p - 1;
    while (i >= 0 && r->d[i] == '9')
        r->d[i--] = '0';
    if (i >= 0) {
        r->d[i]++;
    } else { /* 9.99 -> 10.0: one more power of ten */
        r->d[0] = '1';
        r->exp++;
    }
    return 1;
}

/* Write r like printf's %.{p}g (trailing zeros dropped) with a tidy exponent. */
static size_t decimal_format_g(const decimal *r, int p, char *out)
{
    int k = r->n, X = r->exp;
    char *o = out;
    while (k > 1 && r->d[k - 1] == '0')
        --k;
    if (r->neg)
        *o++ = '-';
    if (X < -4 || X >= p) {
        *o++ = r->d[0];
        if (k > 1) {
            *o++ = '.';
            memcpy(o, r->d + 1, (size_t)(k - 1));
            o += k - 1;
        }
        o += snprintf(o, 8, "e%d", X);
    } else if (X >= 0) {
        for (int i = 0; i <= X; ++i)
            *o++ = i < k ? r->d[i] : '0';
        if (k > X + 1) {
            *o++ = '.';
            memcpy(o, r->d + X + 1, (size_t)(k - X - 1));
            o += k - X - 1;
        }
    } else {
        *o++ = '0';
        *o++ = '.';
        for (int i = 0; i < -X - 1; ++i)
            *o++ = '0';
        memcpy(o, r->d, (size_t)k);
        o += k;
    }
    *o = '\0';
    return (size_t)(o - out);
}

/* Whether the decimal r (r->n digits) reads back as v, without strtod where Clinger's fast path
 * applies: with the digits as an integer D <= 2^53 and the value D 10^E, |E| <= 22, both D and
 * 10^|E| are doubles exactly, so one IEEE multiplication or division rounds D 10^E correctly,
 * which is what strtod returns. Elsewhere (about one 16-digit candidate in ten, and extreme
 * exponents) the text goes through strtod. 1 if it reads back. */
static int decimal_reads_back(double v, const decimal *r, int p)
{
    static const double pow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                     1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                     1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    int k = r->n;
    while (k > 1 && r->d[k - 1] == '0')
        --k;
    uint64_t D = 0;
    for (int i = 0; i < k; ++i)
        D = 10 * D + (uint64_t)(r->d[i] - '0');
    const int E = r->exp - (k - 1);
    if (D <= (UINT64_C(1) << 53) && E >= -22 && E <= 22) {
        const double a = E >= 0 ? (double)D * pow10[E] : (double)D / pow10[-E];
        return (r->neg ? -a : a) == v;
    }
    char text[CODEC_REAL_MAX];
    decimal_format_g(r, p, text);
    return strtod(text, NULL) == v;
}

/* %.{p}g of v with a tidy exponent, from the digits in x where possible, into out if it reads
 * back (not checked for p = 17, which always does): 1 then, else 0 and out untouched. */
static int candidate(double v, const decimal *x, int p, char out[CODEC_REAL_MAX])
{
    decimal r;
    if (decimal_round(x, p, &r)) {
        if (p < 17 && !decimal_reads_back(v, &r, p))
            return 0;
        decimal_format_g(&r, p, out);
        return 1;
    }
    char text[CODEC_REAL_MAX];
    snprintf(text, CODEC_REAL_MAX, "%.*g", p, v);
    tidy_exponent(text);
    if (p < 17 && strtod(text, NULL) != v)
        return 0;
    memcpy(out, text, CODEC_REAL_MAX);
    return 1;
}

size_t codec_format_real(double v, char out[CODEC_REAL_MAX])
{
    if (!isfinite(v)) {
        memcpy(out, "null", 5);
        return 4;
    }
    if (v == 0.0) { /* also -0: the sign of zero carries no meaning in a scene or a result */
        memcpy(out, "0", 2);
        return 1;
    }
    if (fabs(v) < 1e16 && v == floor(v)) /* exact: 900, not 9e2 */
        return (size_t)snprintf(out, CODEC_REAL_MAX, "%.0f", v);
    decimal x;
    decimal_of(v, &x);
    if (candidate(v, &x, 15, out)) {
        for (int p = 1; p < 15; ++p)
            if (candidate(v, &x, p, out))
                return strlen(out);
    } else if (!candidate(v, &x, 16, out)) {
        candidate(v, &x, 17, out); /* 17 significant digits always read back */
    }
    return strlen(out);
}

size_t codec_progress_json(const arch_progress *p, double wall_budget, char *out, size_t cap)
{
    char t[CODEC_REAL_MAX], t_end[CODEC_REAL_MAX], frac[CODEC_REAL_MAX], wall[CODEC_REAL_MAX];
    char resid[CODEC_REAL_MAX], max_beats[24], budget[CODEC_REAL_MAX];
    codec_format_real(p->t, t);
    codec_format_real(p->t_end, t_end);
    codec_format_real(p->t_end > 0 ? p->t / p->t_end : 0.0, frac);
    codec_format_real(p->wall, wall);
    codec_format_real(p->residual, resid); /* NaN before two beats: null */
    codec_format_real(wall_budget > 0 ? wall_budget : NAN, budget);
    if (p->max_beats > 0)
        snprintf(max_beats, sizeof max_beats, "%zu", p->max_beats);
    else
        snprintf(max_beats, sizeof max_beats, "null");
    int n = snprintf(out, cap,
                     "{\"t\":%s,\"t_end\":%s,\"fraction\":%s,\"steps\":%ld,\"wall\":%s,"
                     "\"beats\":%zu,\"max_beats\":%s,\"residual\":%s,\"wall_budget\":%s}",
                     t, t_end, frac, p->steps, wall, p->beats, max_beats, resid, budget);
    return n > 0 && (size_t)n < cap ? (size_t)n : 0;
}

void codec_buf_put_real(codec_buf *b, double v)
{
    char tmp[CODEC_REAL_MAX];
    size_t n = codec_format_real(v, tmp);
    codec_buf_put(b, tmp, n);
}

void codec_buf_put_size(codec_buf *b, size_t v)
{
    char tmp[32];
    int n = snprintf(tmp, sizeof tmp, "%zu", v);
    codec_buf_put(b, tmp, (size_t)n);
}

void codec_buf_put_reals(codec_buf *b, const double *v, size_t n)
{
    codec_buf_putc(b, '[');
    for (size_t i = 0; i < n; ++i) {
        if (i)
            codec_buf_putc(b, ',');
        codec_buf_put_real(b, v[i]);
    }
    codec_buf_putc(b, ']');
}

void codec_buf_put_string(codec_buf *b, const char *s)
{
    static const char hex[] = "0123456789abcdef";
    codec_buf_putc(b, '"');
    const char *run = s;
    for (const char *p = s;; ++p) {
        unsigned char c = (unsigned char)*p;
        if (c != '\0' && c >= 0x20 && c != '"' && c != '\\')
            continue;
        codec_buf_put(b, run, (size_t)(p - run));
        if (c == '\0')
            break;
        char esc[7] = {'\\', 0, 0, 0, 0, 0, 0};
        size_t n = 2;
        switch (c) {
        case '"': esc[1] = '"'; break;
        case '\\': esc[1] = '\\'; break;
        case '\n': esc[1] = 'n'; break;
        case '\t': esc[1] = 't'; break;
        case '\r': esc[1] = 'r'; break;
        case '\b': esc[1] = 'b'; break;
        case '\f': esc[1] = 'f'; break;
        default:
            esc[1] = 'u';
            esc[2] = '0';
            esc[3] = '0';
            esc[4] = hex[c >> 4];
            esc[5] = hex[c & 15];
            n = 6;
        }
        codec_buf_put(b, esc, n);
        run = p + 1;
    }
    codec_buf_putc(b, '"');
}

static void put_newline(codec_buf *b, int indent, int depth)
{
    if (indent <= 0)
        return;
    codec_buf_putc(b, '\n');
    for (int i = 0; i < indent * depth; ++i)
        codec_buf_putc(b, ' ');
}

static int cmp_keys(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

static void put_object(codec_buf *b, const json_t *v, int indent, int sort_keys, int depth)
{
    size_t n = json_object_size(v);
    if (n == 0) {
        codec_buf_puts(b, "{}");
        return;
    }
    const char **keys = malloc(n * sizeof *keys);
    if (!keys) {
        b->status = ARCH_ENOMEM;
        return;
    }
    size_t k = 0;
    const char *key;
    json_t *val;
    json_object_foreach((json_t *)v, key, val) keys[k++] = key;
    if (sort_keys)
        qsort(keys, n, sizeof *keys, cmp_keys);
    codec_buf_putc(b, '{');
    for (size_t i = 0; i < n; ++i) {
        if (i)
            codec_buf_putc(b, ',');
        put_newline(b, indent, depth + 1);
        codec_buf_put_string(b, keys[i]);
        codec_buf_puts(b, indent > 0 ? ": " : ":");
        codec_buf_put_json(b, json_object_get(v, keys[i]), indent, sort_keys, depth + 1);
    }
    put_newline(b, indent, depth);
    codec_buf_putc(b, '}');
    free(keys);
}

/* Arrays of scalars stay on one line even when indenting: a theta profile is one row. */
static void put_array(codec_buf *b, const json_t *v, int indent, int sort_keys, int depth)
{
    size_t n = json_array_size(v);
    int flat = 1;
    for (size_t i = 0; i < n && flat; ++i)
        flat = !json_is_object(json_array_get(v, i)) && !json_is_array(json_array_get(v, i));
    codec_buf_putc(b, '[');
    for (size_t i = 0; i < n; ++i) {
        if (i)
            codec_buf_puts(b, flat && indent > 0 ? ", " : ",");
        if (!flat)
            put_newline(b, indent, depth + 1);
        codec_buf_put_json(b, json_array_get(v, i), indent, sort_keys, depth + 1);
    }
    if (!flat && n)
        put_newline(b, indent, depth);
    codec_buf_putc(b, ']');
}

void codec_buf_put_json(codec_buf *b, const json_t *v, int indent, int sort_keys, int depth)
{
    char tmp[32];
    switch (json_typeof(v)) {
    case JSON_OBJECT:
        put_object(b, v, indent, sort_keys, depth);
        break;
    case JSON_ARRAY:
        put_array(b, v, indent, sort_keys, depth);
        break;
    case JSON_STRING:
        codec_buf_put_string(b, json_string_value(v));
        break;
    case JSON_INTEGER:
        snprintf(tmp, sizeof tmp, "%" JSON_INTEGER_FORMAT, json_integer_value(v));
        codec_buf_puts(b, tmp);
        break;
    case JSON_REAL:
        codec_buf_put_real(b, json_real_value(v));
        break;
    case JSON_TRUE:
        codec_buf_puts(b, "true");
        break;
    case JSON_FALSE:
        codec_buf_puts(b, "false");
        break;
    case JSON_NULL:
        codec_buf_puts(b, "null");
        break;
    }
}

char *codec_dumps(const json_t *v, int indent, int sort_keys)
{
    if (!v)
        return NULL;
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    codec_buf_put_json(&b, v, indent, sort_keys, 0);
    return codec_buf_take(&b);
}

/* ---------------------------------------------------------------------------------------------
 * Paths and errors.
 * ------------------------------------------------------------------------------------------- */
static int is_identifier(const char *s)
{
    if (!((*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || *s == '_'))
        return 0;
    for (++s; *s; ++s)
        if (!((*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || (*s >= '0' && *s <= '9') ||
              *s == '_'))
            return 0;
    return 1;
}

void codec_path_key(char *out, size_t cap, const char *parent, const char *key)
{
    if (is_identifier(key)) {
        snprintf(out, cap, "%s%s%s", parent, parent[0] ? "." : "", key);
        return;
    }
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    codec_buf_puts(&b, parent);
    codec_buf_putc(&b, '[');
    codec_buf_put_string(&b, key);
    codec_buf_putc(&b, ']');
    snprintf(out, cap, "%s", b.status == ARCH_OK && b.data ? b.data : parent);
    codec_buf_fini(&b);
}

void codec_path_index(char *out, size_t cap, const char *parent, size_t i)
{
    snprintf(out, cap, "%s[%zu]", parent, i);
}

const char *codec_json_type_name(const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_OBJECT: return "object";
    case JSON_ARRAY: return "array";
    case JSON_STRING: return "string";
    case JSON_INTEGER: return "integer";
    case JSON_REAL: return "real";
    case JSON_TRUE: return "true";
    case JSON_FALSE: return "false";
    case JSON_NULL: return "null";
    }
    return "unknown";
}

arch_status codec_get_real(const json_t *v, const char *path, int allow_null, double *out,
                           arch_error *err)
{
    if (json_is_number(v)) {
        *out = json_number_value(v);
        return ARCH_OK;
    }
    if (allow_null && json_is_null(v)) {
        *out = NAN;
        return ARCH_OK;
    }
    return arch_error_set(err, ARCH_EINVAL, path, "%s must be a number%s (got %s)", path,
                          allow_null ? " or null" : "", v ? codec_json_type_name(v) : "nothing");
}

arch_status codec_get_reals(const json_t *a, const char *path, int allow_null, double *v, size_t n,
                            arch_error *err)
{
    char elem[160];
    for (size_t i = 0; i < n; ++i) {
        codec_path_index(elem, sizeof elem, path, i);
        arch_status rc = codec_get_real(json_array_get(a, i), elem, allow_null, &v[i], err);
        if (rc != ARCH_OK)
            return rc;
    }
    return ARCH_OK;
}
