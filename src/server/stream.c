/*
 * stream.c — large reply bodies: a stored waveform served as the JSON samples object or as the
 * waveform CSV table, produced a chunk at a time while libmicrohttpd sends it, and the budget
 * of large replies that keeps HTTP threads free for health checks and small requests.
 *
 * DESIGN
 *   A stored row is decoded through the codec (store_result_decode: nothing stored reaches the
 *   client undecoded), then the body is written by a cursor (codec_samples_next for JSON,
 *   render_csv_waveform_next for CSV) into one chunk buffer of about SRV_STREAM_CHUNK bytes
 *   whenever libmicrohttpd has sent the previous one. So one response holds the decoded samples
 *   (8 bytes per number) and one chunk, never the whole text; the decoding itself briefly holds
 *   the parsed stored JSON.
 *   Decoding a big row takes an HTTP thread for as long as it lasts, so at most
 *   srv_large_budget() replies from rows whose waveform has SRV_LARGE_BYTES or more are in
 *   progress at once (half the HTTP threads, at least one); one more is answered 503 with
 *   Retry-After at once, right after the row was read. The other threads stay free for
 *   /v1/health and everything small (small waveforms need no token). A token is held from the
 *   decode until the stream is finished or abandoned (the MHD free callback).
 */
#define _POSIX_C_SOURCE 200809L
#include <microhttpd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "render.h"
#include "srv.h"
#include "store_codec.h"

size_t srv_large_budget(const srv_config *cfg)
{
    size_t n = cfg->http_threads / 2;
    return n ? n : 1;
}

static int large_busy(srv_reply *reply, size_t budget)
{
    srv_reply_error(reply, SRV_E_UNAVAILABLE, NULL,
                    "%zu large replies (waveforms, plots) are in progress; retry shortly", budget);
    reply->retry_after = 1;
    return -1;
}

int srv_large_full(srv_ctx *ctx, size_t bytes, srv_reply *reply)
{
    size_t budget = srv_large_budget(ctx->cfg);
    if (bytes < SRV_LARGE_BYTES || atomic_load(&ctx->large_replies) < budget)
        return 0;
    return large_busy(reply, budget);
}

int srv_large_acquire(srv_ctx *ctx, const store_result *row, srv_reply *reply)
{
    if (row->waveform_len < SRV_LARGE_BYTES)
        return 0;
    size_t budget = srv_large_budget(ctx->cfg);
    size_t now = atomic_load(&ctx->large_replies);
    while (now < budget) {
        if (atomic_compare_exchange_weak(&ctx->large_replies, &now, now + 1))
            return 0;
    }
    return large_busy(reply, budget);
}

void srv_large_release(srv_ctx *ctx, const store_result *row)
{
    if (row->waveform_len >= SRV_LARGE_BYTES)
        atomic_fetch_sub(&ctx->large_replies, 1);
}

typedef struct {
    srv_ctx *ctx;
    int token;   /* holds a token of the large-reply budget */
    arch_scene sc;
    arch_result res;
    int csv;
    render_csv_cursor cc;
    codec_samples_cursor jc;
    codec_buf chunk;
    size_t off;  /* bytes of chunk already sent */
    int done;    /* the cursor has written everything */
} wave_stream;

static ssize_t wave_read(void *cls, uint64_t pos, char *buf, size_t max)
{
    (void)pos;
    wave_stream *w = cls;
    if (w->off == w->chunk.len) {
        if (w->done)
            return MHD_CONTENT_READER_END_OF_STREAM;
        codec_buf_reset(&w->chunk);
        w->off = 0;
        int more = w->csv ? render_csv_waveform_next(&w->cc, &w->chunk, SRV_STREAM_CHUNK)
                          : codec_samples_next(&w->jc, &w->chunk, SRV_STREAM_CHUNK);
        if (more < 0)
            return MHD_CONTENT_READER_END_WITH_ERROR;
        w->done = more == 0;
        if (w->chunk.len == 0)
            return MHD_CONTENT_READER_END_OF_STREAM;
    }
    size_t n = w->chunk.len - w->off;
    n = n < max ? n : max;
    memcpy(buf, w->chunk.data + w->off, n);
    w->off += n;
    return (ssize_t)n;
}

static void wave_done(void *cls)
{
    wave_stream *w = cls;
    srv_ctx *ctx = w->ctx;
    codec_buf_fini(&w->chunk);
    arch_result_fini(&w->res);
    arch_scene_fini(&w->sc);
    int token = w->token;
    free(w);
    if (token)
        atomic_fetch_sub(&ctx->large_replies, 1);
}

void srv_reply_stored_error(srv_reply *reply, const char *key, const arch_error *err)
{
    if (err->code == ARCH_ENOMEM) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory decoding result %s", key);
        return;
    }
    srv_reply_error(reply, SRV_E_INTERNAL, err->field[0] ? err->field : NULL,
                    "the stored result %s does not decode: %s", key, err->message);
}

void srv_reply_waveform(srv_ctx *ctx, store_result *row, int csv, srv_reply *reply)
{
    wave_stream *w = calloc(1, sizeof *w);
    arch_error err;
    arch_error_clear(&err);
    if (!w) {
        srv_large_release(ctx, row);
        store_result_fini(row);
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    w->ctx = ctx;
    w->token = row->waveform_len >= SRV_LARGE_BYTES;
    w->csv = csv;
    codec_buf_init(&w->chunk, NULL, NULL);
    arch_status rc = store_result_decode(row, &w->sc, &w->res, &err);
    if (rc == ARCH_OK)
        rc = csv ? render_csv_waveform_begin(&w->cc, &w->res.samples, &err)
                 : codec_samples_begin(&w->jc, &w->sc, &w->res.samples);
    if (rc != ARCH_OK) {
        if (err.code == ARCH_OK) {
            err.code = rc;
            snprintf(err.message, sizeof err.message, "samples inconsistent with the scene");
        }
        srv_reply_stored_error(reply, row->key, &err);
        srv_large_release(ctx, row);
        store_result_fini(row);
        arch_result_fini(&w->res);
        arch_scene_fini(&w->sc);
        codec_buf_fini(&w->chunk);
        free(w);
        return;
    }
    store_result_fini(row); /* the decoded samples are all the stream needs */
    reply->status = 200;
    reply->content_type = csv ? "text/csv; charset=utf-8" : "application/json";
    reply->stream.read = wave_read;
    reply->stream.done = wave_done;
    reply->stream.cls = w;
}
