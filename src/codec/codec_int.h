/*
 * codec_int.h — codec-internal declarations: the growable text buffer behind every writer, the
 * JSON-path helpers and the error helper. Nothing outside src/codec and its tests includes this.
 *
 * A codec_buf either accumulates everything (sink NULL: canonical text, codec_dumps) or flushes to
 * a sink whenever it holds CODEC_BUF_FLUSH bytes (result streaming). Failures are sticky: after
 * the first ENOMEM or sink error every put is a no-op and codec_buf_status() reports it, so
 * writers check once at the end instead of after every put.
 */
#ifndef CODEC_INT_H
#define CODEC_INT_H

#include <stddef.h>

#include "codec.h"

#define CODEC_BUF_FLUSH 65536

typedef struct {
    char *data;          /* owned; NUL-terminated while status is ARCH_OK */
    size_t len, cap;
    codec_write_fn sink; /* NULL: keep everything in data */
    void *user;          /* borrowed, passed to sink */
    arch_status status;  /* ARCH_OK, ARCH_ENOMEM, or ARCH_EINTERNAL after a sink failure */
} codec_buf;

void codec_buf_init(codec_buf *b, codec_write_fn sink, void *user);
void codec_buf_fini(codec_buf *b);
/* Hand data out (malloc'ed, NUL-terminated) and reset b; NULL if b failed. */
char *codec_buf_take(codec_buf *b);
/* Flush what is buffered to the sink (no-op without one); returns the sticky status. */
arch_status codec_buf_flush(codec_buf *b);
arch_status codec_buf_status(const codec_buf *b);

void codec_buf_put(codec_buf *b, const char *s, size_t n);
void codec_buf_puts(codec_buf *b, const char *s);
void codec_buf_putc(codec_buf *b, char c);
void codec_buf_put_real(codec_buf *b, double v);           /* shortest form, non-finite: null */
void codec_buf_put_size(codec_buf *b, size_t v);
void codec_buf_put_string(codec_buf *b, const char *s);    /* quoted, JSON-escaped */
/* [v0,v1,...] of n reals. */
void codec_buf_put_reals(codec_buf *b, const double *v, size_t n);
/* Serialise a jansson value (see codec_dumps); depth is the current nesting level. */
void codec_buf_put_json(codec_buf *b, const json_t *v, int indent, int sort_keys, int depth);

/* JSON paths: parent + ".key" (or parent + "[\"key\"]" for a key that is not an identifier;
 * no leading dot at the root), parent + "[i]". Truncated to cap - 1 bytes. */
void codec_path_key(char *out, size_t cap, const char *parent, const char *key);
void codec_path_index(char *out, size_t cap, const char *parent, size_t i);

/* Fill err (if non-NULL) with code, field = path and the formatted message; returns code. */
arch_status codec_fail(arch_error *err, arch_status code, const char *path, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* "integer", "real", "string", "object", "array", "true", "false", "null". */
const char *codec_json_type_name(const json_t *v);

/* Read a JSON number (integer or real) or null (NaN when allow_null, else an error). */
arch_status codec_get_real(const json_t *v, const char *path, int allow_null, double *out,
                           arch_error *err);

/* Read elements 0..n-1 of array a (the caller checked its size) into v, each a number (or null
 * giving NaN when allow_null); element paths are path[i]. */
arch_status codec_get_reals(const json_t *a, const char *path, int allow_null, double *v, size_t n,
                            arch_error *err);

#endif
