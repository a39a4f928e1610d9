/*
 * plotout.h — pictures and tables of a run on disk, for `archsim plot`, `archsim export` and
 * `archsim run --plot DIR --csv DIR`.
 *
 * The engine writes SVG and CSV into memory (arch.h, "Analysis"); these helpers analyse a result
 * and put the files into a directory, each one atomically (cli_output). Messages go to stderr.
 * Single-threaded, like the rest of the CLI.
 *
 * Files: waveform.svg, track.svg, limit_cycle.svg, kymograph.svg (cli_write_plots) and
 * waveform.csv, curvature.csv, metrics.csv (cli_write_tables).
 */
#ifndef ARCHSIM_PLOTOUT_H
#define ARCHSIM_PLOTOUT_H

#include "arch.h"

/* Metrics of a finished run. Replays the beat tracker over res->samples (opts, NULL = defaults)
 * to find the state the run stopped in, maps it with res->status to the stop reason, then calls
 * arch_metrics_compute. m must be arch_metrics_init'ed; the caller fini's it. Returns
 * CLI_EXIT_OK, or CLI_EXIT_FAILURE (no samples, bad options) / CLI_EXIT_INTERNAL with a message
 * printed. */
int cli_analyse(const arch_scene *sc, arch_result *res);

/* Create dir if needed (one level) and write the four SVGs. Returns CLI_EXIT_OK, CLI_EXIT_IO or
 * CLI_EXIT_INTERNAL (message printed). A picture the samples cannot make (no m samples for
 * limit_cycle.svg) is skipped with a message, not an error. */
int cli_write_plots(const char *dir, const arch_samples *s, const arch_metrics *m);

/* Create dir if needed and write the three CSVs. Same returns. */
int cli_write_tables(const char *dir, const arch_samples *s, const arch_metrics *m);

#endif
