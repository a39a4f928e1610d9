/*
 * codec_int.h — codec-internal declarations: the jansson serialiser behind codec_dumps, the
 * JSON-path helpers and the error helper. Nothing outside src/codec and its tests includes this.
 * (The text buffer every writer uses, codec_buf, is public: codec.h.)
 */
#ifndef CODEC_INT_H
#define CODEC_INT_H

#include <stddef.h>

#include "codec.h"

/* Serialise a jansson value (see codec_dumps); depth is the current nesting level. */
void codec_buf_put_json(codec_buf *b, const json_t *v, int indent, int sort_keys, int depth);

/* JSON paths: parent + ".key" (or parent + "[\"key\"]" for a key that is not an identifier;
 * no leading dot at the root), parent + "[i]". Truncated to cap - 1 bytes. */
void codec_path_key(char *out, size_t cap, const char *parent, const char *key);
void codec_path_index(char *out, size_t cap, const char *parent, size_t i);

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
