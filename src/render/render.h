/*
 * render.h — every picture and table of a run, once (docs/architecture.md, "Layers"): the four
 * SVG pictures, the CSV tables and the one waveform CSV format, used by `archsim plot` /
 * `export` / `run --plot --csv`, by archsimd's plot and waveform endpoints and by the campaigns.
 *
 * Output goes into a caller-owned codec_buf (codec.h): kept in memory (sink NULL) or handed to a
 * sink every CODEC_BUF_FLUSH bytes, so that a table of 10^6 rows never needs to exist in memory
 * at once. The waveform CSV can also be produced a chunk at a time by a cursor
 * (render_csv_waveform_next), for a reader that pulls (an HTTP body written by a callback).
 * The SVG element writer shared by these pictures, the study's work-precision plot and the
 * sweep's phase map is render_svg.h.
 *
 * Contract: pure functions of their arguments; reentrant; no I/O of their own (a sink may write).
 * Inputs are borrowed. Each writer returns ARCH_OK, ARCH_EINVAL (nothing to draw or tabulate,
 * with a message in err) or the buffer's failure (ARCH_ENOMEM, or ARCH_EINTERNAL when the sink
 * refused); after a failure the text in the buffer is incomplete and must be discarded. Units
 * are the engine's (flagellum lengths L, switching times tau_d, radians).
 *
 * Tables (each column with its unit in docs/metrics.md, "Pictures and tables"): a header row of
 * plain identifiers whose suffix names the unit, commas, '\n' line ends, numbers in %.10g, an
 * empty cell where a value is not defined (pandas and MATLAB read it as NaN), text values as
 * bare lower-case words.
 */
#ifndef ARCHSIM_RENDER_H
#define ARCHSIM_RENDER_H

#include <stddef.h>

#include "arch.h"
#include "codec.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------------------------------------
 * Pictures: standalone SVG 1.1. m must come from arch_metrics_compute on the same s (NULL: no
 * beat known, the last shape is drawn).
 *   waveform:    body-frame shapes over the final beat (paper Fig. 1b)
 *   track:       path of X0 with the final flagellum (Fig. 1d)
 *   limit_cycle: m against kappa over the final beat at s = 0.1 ... 0.9 (Fig. 1c); needs m
 *   kymograph:   kappa(s, t), diverging colours, over the final six periods or the whole record
 * ------------------------------------------------------------------------------------------- */
typedef arch_status (*render_plot_fn)(const arch_samples *s, const arch_metrics *m, codec_buf *out,
                                      arch_error *err);

arch_status render_svg_waveform(const arch_samples *s, const arch_metrics *m, codec_buf *out,
                                arch_error *err);
arch_status render_svg_track(const arch_samples *s, const arch_metrics *m, codec_buf *out,
                             arch_error *err);
arch_status render_svg_limit_cycle(const arch_samples *s, const arch_metrics *m, codec_buf *out,
                                   arch_error *err);
arch_status render_svg_kymograph(const arch_samples *s, const arch_metrics *m, codec_buf *out,
                                 arch_error *err);

/* The pictures by name, in this order: waveform, track, limit_cycle, kymograph. */
typedef struct {
    const char *name; /* "waveform"; the CLI writes name.svg, the server serves plots/name.svg */
    render_plot_fn draw;
} render_plot;

#define RENDER_PLOT_COUNT 4
extern const render_plot render_plots[RENDER_PLOT_COUNT];
/* The picture called name, or NULL. */
const render_plot *render_plot_find(const char *name);
/* "waveform, track, limit_cycle, kymograph" (for messages). */
const char *render_plot_names(void);

/* ---------------------------------------------------------------------------------------------
 * Fit pictures (docs/fit.md): a tracked cell against its best simulated match, in um.
 *   fit_profile:   the mean |kappa| profiles, tracked (red) and simulated (blue, the simulated
 *                  profile scaled by l over its whole length, dashed beyond the tracked part)
 *   fit_waveforms: body-frame shapes, the simulation's over its final beat scaled by l (blue)
 *                  and up to 12 tracked frames spread over the record (red), each tracked frame
 *                  moved to start at 0 and turned so that its chord over the first
 *                  RENDER_FIT_AXIS_UM points along +x (the tracked head axis is not known)
 * ------------------------------------------------------------------------------------------- */
#define RENDER_FIT_AXIS_UM 2.5

typedef struct {
    const double *s_um, *kappa_per_um;        /* tracked profile [n] */
    size_t n;
    const double *sim_s_L, *sim_kappa_per_L; /* simulated profile [n_sim] in L and 1/L */
    size_t n_sim;
    double l_um;                              /* flagellum length of the match */
    const char *label;                        /* legend of the simulation (plain text) */
} render_fit_profiles;

arch_status render_svg_fit_profile(const render_fit_profiles *f, codec_buf *out, arch_error *err);

typedef struct {
    const arch_samples *sim;          /* the match's samples (NULL: no simulated shapes) */
    const arch_metrics *sim_metrics;  /* its metrics (the final beat) */
    double l_um;
    size_t n_frames;                  /* tracked frames (0: none) */
    const size_t *start;              /* [n_frames + 1] */
    const double *x_um, *y_um;
} render_fit_waveforms;

arch_status render_svg_fit_waveforms(const render_fit_waveforms *w, codec_buf *out,
                                     arch_error *err);

/* ---------------------------------------------------------------------------------------------
 * Tables.
 *   waveform:  RENDER_WAVEFORM_CSV_HEADER; one row per sample i per joint j = 0..Q
 *              (n (Q + 1) rows, sample-major): t, s = j/Q, the joint's x and y, theta at the
 *              joint (the mean of its two segments' angles, one segment at the ends), kappa and m
 *              at the joint (model.md 0 D10 ends: the value of joint 2 at s = 0, 0 at s = 1;
 *              m empty when the samples have none)
 *   curvature: s_L,mean_abs_kappa_per_L; n_curvature rows
 *   metrics:   one row, one column per scalar metric (names in docs/metrics.md)
 *   beats:     beat,t_end_tau_d,beat_period_tau_d,window_beats,period_tau_d,
 *              frequency_per_tau_d,vsl_per_beat_L,amplitude_L,periodicity_residual_rad,
 *              period_change; one row per complete beat b, the metrics of the window ending
 *              with beat b (arch_metrics_at_beat with opts, NULL = defaults): how the
 *              metrics approach the limit cycle
 * ------------------------------------------------------------------------------------------- */
#define RENDER_WAVEFORM_CSV_HEADER                                                                \
    "t_tau_d,s_L,x_L,y_L,theta_rad,kappa_per_L,m_dimensionless\n"

arch_status render_csv_waveform(const arch_samples *s, codec_buf *out, arch_error *err);
arch_status render_csv_curvature(const arch_metrics *m, codec_buf *out, arch_error *err);
arch_status render_csv_metrics(const arch_metrics *m, codec_buf *out, arch_error *err);
arch_status render_csv_beats(const arch_samples *s, const arch_beat_opts *opts, codec_buf *out,
                             arch_error *err);

/* The waveform table a chunk at a time. begin checks s (ARCH_EINVAL as render_csv_waveform);
 * each next appends the header (first call) and whole rows until at least `bytes` bytes were
 * appended or the table is complete, and returns 1 while rows remain, 0 once the table is
 * complete, -1 when out failed (codec_buf_status). s is borrowed until the last call. */
typedef struct {
    const arch_samples *s;
    size_t i, j;  /* next sample and joint */
    int started;  /* header written */
} render_csv_cursor;

arch_status render_csv_waveform_begin(render_csv_cursor *c, const arch_samples *s,
                                      arch_error *err);
int render_csv_waveform_next(render_csv_cursor *c, codec_buf *out, size_t bytes);

/* ---------------------------------------------------------------------------------------------
 * Tables read back, and the pictures drawn from them.
 *   render_table: a CSV table the project wrote (a sweep's table.csv, a chain's chain.csv),
 *                 RFC 4180 quoting, parsed into cells; row 0 is the header
 *   phase map:    a sweep table as a grid of cells, x and y two of its columns (the paper's
 *                 Fig. 2b: x params.kappa_c, y params.M increasing upwards), each cell coloured
 *                 by beat_class with vsl_per_beat_L printed, then the class and what makes the
 *                 cell provisional (a status other than ok — dashed outline —, else a stop other
 *                 than periodic); a row without metrics is white, a pending one (empty status) an
 *                 empty outline. Two rows with the same (x, y) are ARCH_EINVAL (a third axis)
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    char **cells;   /* [n_cells] row-major, owned */
    size_t n_cells; /* n_rows * n_cols once parsed */
    size_t n_rows, n_cols;
} render_table;

/* ARCH_OK, ARCH_EINVAL (a ragged, empty or header-only table: err says which line) or
 * ARCH_ENOMEM. t is render_table_fini-able after any return. */
arch_status render_table_parse(const char *text, render_table *t, arch_error *err);
void render_table_fini(render_table *t);
/* Cell (row, col); "" for col < 0. Row 0 is the header. Borrowed from t. */
const char *render_table_cell(const render_table *t, size_t row, int col);
/* Index of the header cell name, or -1. */
int render_table_column(const render_table *t, const char *name);

/* The phase map of t into out (SVG); with md non-NULL also the same grid as a Markdown table
 * (one row per y value, largest first; each cell "class vsl" and the third line in
 * parentheses). ARCH_EINVAL names the missing column (err.field "x", "y" or the column) or the
 * two rows sharing a cell. */
arch_status render_svg_phase(const render_table *t, const char *xcol, const char *ycol,
                             const char *title, codec_buf *out, codec_buf *md, arch_error *err);

/* ---------------------------------------------------------------------------------------------
 * The hysteresis picture (`archsim hysteresis`, paper Fig. 3c): one quantity against a stepped
 * parameter, for each continuation path its up branch (solid line, filled markers) and its down
 * branch (dashed, open markers), arrows the way the path went. ARCH_EINVAL when there is no
 * point to draw.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    double x, y;
} render_hyst_point;

/* One path: its label ("M = 900") and its two branches, each in the order it was run. */
typedef struct {
    const char *label;
    const render_hyst_point *up;
    size_t n_up;
    const render_hyst_point *down;
    size_t n_down;
} render_hyst_series;

arch_status render_hysteresis_svg(const render_hyst_series *s, size_t n, const char *title,
                                  const char *xlabel, const char *ylabel, codec_buf *out,
                                  arch_error *err);

/* ---------------------------------------------------------------------------------------------
 * The cusp surface (`archsim cusp`, paper Fig. 3a/b): for each M the steps of the up and down
 * continuation paths in kappa_c (and fresh-start cells), drawn as a two-sheet map over
 * (kappa_c, M) — each coarse cell split into the up path's and the down path's velocity, the
 * cells with two beats outlined, the two fold lines across the rows — and below it one panel of
 * vsl against kappa_c per M (up solid, down dashed, fresh starts as crosses, the fold intervals
 * shaded). ARCH_EINVAL when there is nothing to draw or a point has no kappa or vsl.
 * ------------------------------------------------------------------------------------------- */
enum { RENDER_CUSP_UP = 0, RENDER_CUSP_DOWN, RENDER_CUSP_FRESH };

typedef struct {
    double m, kappa, vsl; /* the point's M, kappa_c and vsl per beat (L) */
    int dir;              /* RENDER_CUSP_UP, _DOWN or _FRESH */
    int pass;             /* 0 coarse, 1 the finer second pass (drawn in the panels only) */
    int segment;          /* points of one path and segment are joined */
    int two;              /* up point of pass 0 whose down point at the same kappa_c is another
                             beat: its map cell is outlined */
} render_cusp_point;

typedef struct {
    double m;                  /* one row of the map and one panel, in this order */
    double up_from, up_to;     /* the up path jumps between these kappa_c (NaN: unknown) */
    double down_from, down_to; /* the down path drops between these */
} render_cusp_fold;

arch_status render_cusp_svg(const render_cusp_point *p, size_t n, const render_cusp_fold *f,
                            size_t n_m, const char *title, codec_buf *out, arch_error *err);

#ifdef __cplusplus
}
#endif
#endif /* ARCHSIM_RENDER_H */
