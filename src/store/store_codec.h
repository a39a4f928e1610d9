/*
 * store_codec.h — a results row and the result it holds, in both directions, through the codec
 * (codec.h owns the result's JSON shape; the store only keeps it in columns, docs/store.md).
 *
 *   store_result_build   a finished run -> a row to insert (the worker pool)
 *   store_result_decode  a row read back -> scene and result, decoded strictly (everyone who
 *                        serves or analyses a stored result: plots, waveforms, replies, studies)
 *   store_result_check   decode plus what the row claims about itself: its key is the cache key
 *                        of its own scene text, model version (>= 1) and lineage, whatever the
 *                        version (for the current one also of the decoded scene), its query
 *                        columns S, rho, M, kappa_c are the scene's (store_merge runs it on every
 *                        row it folds in)
 *   store_job_state_of   the state a job ends in when its run ended with a status
 *
 * Reentrant; no SQL and no I/O here. Errors: arch_error with the column and JSON path in field.
 */
#ifndef STORE_CODEC_H
#define STORE_CODEC_H

#include "arch.h"
#include "store.h"

/* Fill row (zeroed here; store_result_fini releases it) from a run of sc that ended in res:
 * key, scene (the canonical scene text) and lineage are copied. Returns ARCH_OK, ARCH_ENOMEM,
 * or ARCH_EINVAL (samples inconsistent with the scene); row is fini'd on failure. */
arch_status store_result_build(const char *key, const char *scene, const char *lineage,
                               const arch_scene *sc, const arch_result *res, store_result *row);

/* Decode row (with or without its waveform) as codec_result_from_row does (every column parsed
 * strictly and held to what the engine writes: status and error, t_final within run.t_end, the
 * metrics in range; codec.h); created valid (below); the waveform must be
 * in STORE_WAVEFORM_JSON format. sc and res as in codec_result_from_json. */
arch_status store_result_decode(const store_result *row, arch_scene *sc, arch_result *res,
                                arch_error *err);

/* A row's created is milliseconds since the epoch from 2020-01-01 (STORE_CREATED_MIN) to a day
 * from now (clocks of cluster nodes differ; STORE_CREATED_AHEAD), or 0 for a row not stored yet
 * (store_result_put stamps it). A column that is not an integer reads as -1 (store_result_get).
 * store_result_decode refuses any other value ("created"). */
#define STORE_CREATED_MIN INT64_C(1577836800000)
#define STORE_CREATED_AHEAD INT64_C(86400000)
int store_created_valid(int64_t created);

/* store_result_decode of the whole row and its claims (above). ARCH_OK or ARCH_EINVAL /
 * ARCH_ENOMEM with err naming the field ("key", "params.S", "extra.status", "samples.Q"). */
arch_status store_result_check(const store_result *row, arch_error *err);

/* The terminal state of a job whose run ended with st, by the status's kind
 * (arch_status_kind_of): COMPLETE, NUMERICAL_ERROR, CANCELED, SYSTEM_ERROR for the rest (a
 * refused scene, a process failure, a status out of range). */
store_job_state store_job_state_of(arch_status st);

/* The lineage the cache key of a stored canonical scene text was made from
 * (codec_scene_lineage of the decoded scene) into out. ARCH_OK, ARCH_ENOMEM, or ARCH_EINVAL
 * when the text does not decode. The schema 6 -> 7 migration rewrites the bare "user" that
 * the daemon once stored with it. */
arch_status store_scene_lineage(const char *scene, char out[72]);

#endif
