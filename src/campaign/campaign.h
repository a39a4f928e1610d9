/*
 * campaign.h — the parts of a campaign (docs/architecture.md, "Layers": a planned set of runs,
 * each an ordinary cached job, and a table made from their results) that the CLI (`archsim sweep`,
 * `archsim chain`) and the daemon (POST /v1/sweeps) share, so that a sweep planned by either is
 * the same set of scenes with the same keys and its table has the same columns:
 *
 *   campaign_axis   a field path with a list of values, "path=v1,a:step:b,...": one --grid axis
 *                   of a sweep (the daemon's "grid" members), the --step list of a chain
 *   campaign_grid_* the cartesian product of axes (the last axis varies fastest)
 *   campaign_row    one table row read from a result (its JSON: a result file, or a stored
 *                   result decoded strictly): how the run ended, its metrics and its CASA
 *                   kinematics
 *   campaign_table_* the sweep table's header and lines (`DIR/table.csv`, GET
 *                   /v1/sweeps/{id}/table.csv): the swept paths, the row's cells, status, key,
 *                   error — columns in docs/cli.md "sweep"
 *   campaign_step   how one continuation step ended (`archsim chain`, the cusp surface): its
 *                   key, its parent's key, whether it was found stored, its row
 *   campaign_sweep  a sweep: a base scene over the product of grid axes, each point's scene,
 *                   key and row, its table (`archsim sweep`, its Slurm tasks and merge job)
 *
 * The cusp surface, a campaign of continuation paths, has its own header (cusp.h).
 *
 * Pure functions of their arguments, reentrant, no I/O: text goes into a caller-owned codec_buf
 * (codec.h; its failure is sticky, check codec_buf_status once). Errors: arch_status with an
 * arch_error naming what was wrong (message, and field where there is one).
 */
#ifndef ARCHSIM_CAMPAIGN_H
#define ARCHSIM_CAMPAIGN_H

#include <stddef.h>

#include <jansson.h>

#include "arch.h"
#include "codec.h"
#include "store.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------------------------------------
 * Axes.
 * ------------------------------------------------------------------------------------------- */
#define CAMPAIGN_AXIS_MAX_VALUES 100000
/* A sweep's bounds, the same for `archsim sweep --grid` and POST /v1/sweeps: at most this many
 * grid axes, and this many points (tuples) in the grid or in a list of points. */
#define CAMPAIGN_SWEEP_MAX_AXES 8
#define CAMPAIGN_SWEEP_MAX_POINTS 100000

typedef struct {
    const char *path; /* borrowed from the spec text (the text before '='), path_len long */
    size_t path_len;
    char **values;    /* [n] owned: each value as text for codec_scene_override */
    size_t n;
} campaign_axis;

/* "path=v1,a:step:b,..." into ax (zeroed here; spec borrowed for ax's life): single values
 * (numbers or enum names, as text) and ranges a:step:b, b included when a whole number of steps
 * reaches it to 1e-9 of a step, each value rounded to 12 significant digits (1:0.1:2 gives 1.3,
 * not 1.3000000000000003), at most CAMPAIGN_AXIS_MAX_VALUES. Returns ARCH_OK, ARCH_EINVAL (err's
 * message says what is wrong with spec: no '=', an empty item, a trailing comma, a range that
 * does not reach b) or ARCH_ENOMEM. ax is campaign_axis_fini-able after any return. */
arch_status campaign_axis_parse(campaign_axis *ax, const char *spec, arch_error *err);
void campaign_axis_fini(campaign_axis *ax); /* accepts a zeroed axis, may be called twice */
/* Append "name=value" (name the last component of the path, value number i; a space before it
 * unless first) into buf (cap > 0). Returns the length written (truncated to cap - 1). */
size_t campaign_axis_label(const campaign_axis *ax, size_t i, int first, char *buf, size_t cap);
/* A finite number and nothing else: 0 and *out, or -1. */
int campaign_parse_real(const char *s, double *out);

/* The number of points of the product of axes[0..n_axes) into *n: ARCH_OK, or ARCH_EINVAL when
 * it exceeds max (*n is then the first partial product above max, or SIZE_MAX on overflow). */
arch_status campaign_grid_size(const campaign_axis *axes, size_t n_axes, size_t max, size_t *n);
/* Index into axes[a].values of point p (the last axis varies fastest). */
size_t campaign_grid_index(const campaign_axis *axes, size_t n_axes, size_t p, size_t a);

/* The scene of one point: a copy of base (a scene object, borrowed) with "path=value" applied
 * for each i < n with values[i] != NULL (paths[i] lens[i] bytes long; values as text for
 * codec_scene_override), then extra_set when not NULL ("run.wall_budget=S"), decoded and
 * validated into *sc (initialised here, the caller's on ARCH_OK): exactly what `archsim run
 * SCENE --set ...` would simulate. ARCH_EINVAL names the field in err (an unknown path, or the
 * decoded scene's field), ARCH_ENOMEM. */
arch_status campaign_point_scene(const json_t *base, const char *const *paths, const size_t *lens,
                                 const char *const *values, size_t n, const char *extra_set,
                                 arch_scene *sc, arch_error *err);

/* ---------------------------------------------------------------------------------------------
 * Table rows.
 * ------------------------------------------------------------------------------------------- */
/* One table row of a result: how it ended, its headline metrics and the CASA kinematics of its
 * head track with the WHO category (docs/metrics.md 3.1, 4), named as in metrics.csv. Text
 * cells are "" when unknown, numbers NaN. */
typedef struct {
    char status[24]; /* arch status slug, or the table's own (invalid, io, crashed, ...) */
    char stop_reason[24];
    char beat_class[24]; /* "hyperactivated": the CASA hyperactivation test passed */
    double period, frequency, vsl, vap, yaw, amplitude, wavenumber, beats;
    /* metrics.casa: per beat and per L, then in Hz, um/s and um through the scene's units */
    double vcl, casa_vap, casa_vsl, lin, str, wob, alh, bcf;
    double beat_frequency_hz, vcl_um_s, vap_um_s, vsl_um_s, alh_um, bcf_hz;
    char motility[24]; /* WHO category slug */
    double wall;
    char error[520]; /* field (128) + ": " + message (384) */
} campaign_row;

/* The columns campaign_row_csv writes, comma-separated (units in docs/metrics.md). */
#define CAMPAIGN_ROW_HEADER                                                                       \
    "stop_reason,beat_class,period_tau_d,frequency_per_tau_d,vsl_per_beat_L,vap_per_beat_L,"      \
    "yaw_rad,amplitude_L,wavenumber_per_L,beats_simulated,casa_vcl_per_beat_L,"                   \
    "casa_vap_per_beat_L,casa_vsl_per_beat_L,casa_lin,casa_str,casa_wob,casa_alh_L,"              \
    "casa_bcf_per_beat,beat_frequency_hz,casa_vcl_um_per_s,casa_vap_um_per_s,casa_vsl_um_per_s,"  \
    "casa_alh_um,casa_bcf_hz,motility,wall_s"
/* Its number of cells. */
#define CAMPAIGN_ROW_CELLS 26

void campaign_row_init(campaign_row *row); /* every cell unknown */
/* Fill row from a result as JSON (codec_result_to_json or codec_result_summary_json: status,
 * stop_reason, metrics with metrics.casa, cost, error; root borrowed). Members that are absent
 * stay unknown (a result written before metrics.casa existed has empty CASA cells). */
void campaign_row_from_json(const json_t *root, campaign_row *row);
/* Fill row from a stored result (r borrowed, read with or without its waveform), decoded as
 * strictly as everything the store serves (store_result_decode, then campaign_row_from_json of
 * its summary): ARCH_OK; ARCH_EINVAL, the row "unreadable" with error "field: message", when a
 * column does not decode; ARCH_ENOMEM. The daemon's sweep table and `archsim sweep --slurm`'s
 * reading of the lab database both come through here. */
arch_status campaign_row_from_store(const store_result *r, campaign_row *row);
/* A scene that did not decode: status "invalid", error "field: message". */
void campaign_row_invalid(campaign_row *row, const arch_error *err);
/* The CAMPAIGN_ROW_HEADER cells of row (no leading or trailing comma). */
void campaign_row_csv(codec_buf *b, const campaign_row *row);
/* One CSV cell: quoted when it holds a comma, quote or line end (a line end becomes a space). */
void campaign_csv_text(codec_buf *b, const char *s);
/* A number in shortest round-trip form; nothing for a non-finite value. */
void campaign_csv_real(codec_buf *b, double v);

/* ---------------------------------------------------------------------------------------------
 * A continuation step: each step of a path starts from the previous step's final state, so its
 * key carries its parent's (the lineage result:<parent key>).
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    char key[65];    /* its cache key ("" before the scene was made) */
    char parent[65]; /* the parent's key, "" for a fresh start */
    int cached;      /* 1: found stored, not run */
    int run;         /* reached: computed, found or refused (0: not_run) */
    campaign_row row;
    double period_change; /* its metrics' period_change (NaN unknown) */
} campaign_step;

void campaign_step_init(campaign_step *s); /* nothing known: every cell unknown */

/* ---------------------------------------------------------------------------------------------
 * The sweep table: one column per swept path, CAMPAIGN_ROW_HEADER, status, key, error.
 * ------------------------------------------------------------------------------------------- */
/* The header line: paths[0..n) (each paths[i], lens[i] bytes long), then the row's columns. */
void campaign_table_head(codec_buf *b, const char *const *paths, const size_t *lens, size_t n);
/* One line: values[0..n) (NULL: an empty cell), the row's cells, status ("" while the point is
 * pending), key ("" when the scene did not decode) and the row's error. */
void campaign_table_line(codec_buf *b, const char *const *values, size_t n,
                         const campaign_row *row, const char *status, const char *key);

/* ---------------------------------------------------------------------------------------------
 * A sweep (campaign_sweep.c): a base scene over the cartesian product of grid axes (the last
 * axis varies fastest), every point the base with one "path=value" per axis, then the
 * wall-budget override, so a point's scene and key are the ones `archsim run --set ...` and
 * `archsim scene --key` give. Whoever runs the points (forked workers, Slurm array tasks) keeps
 * each point's state, key and row here; the table is written from them.
 * ------------------------------------------------------------------------------------------- */
/* ELSEWHERE: another run over the same points holds the point's claim; looked at again later. */
typedef enum {
    CAMPAIGN_POINT_PENDING = 0,
    CAMPAIGN_POINT_RUNNING,
    CAMPAIGN_POINT_DONE,
    CAMPAIGN_POINT_ELSEWHERE
} campaign_point_state;

/* One grid point and its table row. Text cells are "" when unknown, numbers NaN. */
typedef struct {
    campaign_point_state state;
    char key[65];     /* "" for a scene that does not decode */
    double started;   /* when it started running (the runner's monotonic seconds) */
    int skipped;      /* its result was found stored, not run */
    campaign_row row; /* status: also invalid / crashed / killed / io / canceled / missing */
} campaign_sweep_point;

typedef struct {
    campaign_axis axes[CAMPAIGN_SWEEP_MAX_AXES];
    size_t n_axes;
    size_t n_points;
    campaign_sweep_point *points; /* [n_points] */
    json_t *base;        /* the base scene object, overrides applied (a reference owned) */
    char budget_set[64]; /* "run.wall_budget=S" or "" */
} campaign_sweep;

/* Index into axes[a].values of point p. */
size_t campaign_sweep_index(const campaign_sweep *g, size_t p, size_t a);
/* The scene of point p into *sc (initialised here, the caller's on ARCH_OK): ARCH_EINVAL
 * naming the field, ARCH_ENOMEM (campaign_point_scene). */
arch_status campaign_sweep_scene(const campaign_sweep *g, size_t p, arch_scene *sc,
                                 arch_error *err);
/* Point p reset, then its key, or its row `invalid` (state DONE) when its scene does not decode:
 * ARCH_OK, or ARCH_ENOMEM. */
arch_status campaign_sweep_decode(campaign_sweep *g, size_t p);
/* "M=900 kappa_c=1.5" (campaign_axis_label of every axis) into buf (cap > 0). */
void campaign_sweep_label(const campaign_sweep *g, size_t p, char *buf, size_t cap);
/* The sweep table (campaign_table_head, then one line a point; a pending point's status is
 * empty): the header, and point p's line. */
void campaign_sweep_table_head(const campaign_sweep *g, codec_buf *b);
void campaign_sweep_table_line(const campaign_sweep *g, size_t p, codec_buf *b);
/* Releases the axes, the points and the base; accepts a zeroed sweep. */
void campaign_sweep_fini(campaign_sweep *g);

#ifdef __cplusplus
}
#endif
#endif /* ARCHSIM_CAMPAIGN_H */
