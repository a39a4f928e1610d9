/*
 * plotout.h — pictures and tables of a run on disk, for `archsim plot`, `archsim export` and
 * `archsim run --plot DIR --csv DIR`.
 *
 * src/render writes SVG and CSV into memory (render.h); these helpers analyse a result and put
 * the files into a directory, each one atomically (cli_output). Messages go to stderr.
 * Single-threaded, like the rest of the CLI.
 *
 * Files: waveform.svg, track.svg, limit_cycle.svg, kymograph.svg (cli_write_plots) and
 * waveform.csv, curvature.csv, metrics.csv, beats.csv (cli_write_tables; beats.csv with the
 * scene's stop rules).
 */
#ifndef ARCHSIM_PLOTOUT_H
#define ARCHSIM_PLOTOUT_H

#include "arch.h"
#include "codec.h"

/* Recompute res->stop_reason and res->metrics of a saved result with its scene's stop rules
 * (arch_result_analyse). Returns CLI_EXIT_OK, or CLI_EXIT_FAILURE (no samples) /
 * CLI_EXIT_INTERNAL with a message printed. */
int cli_analyse(const arch_scene *sc, arch_result *res);

/* Create dir if needed (one level) and write the four SVGs. Returns CLI_EXIT_OK, CLI_EXIT_IO or
 * CLI_EXIT_INTERNAL (message printed). A picture the samples cannot make (no m samples for
 * limit_cycle.svg) is skipped with a message, not an error. */
int cli_write_plots(const char *dir, const arch_scene *sc, const arch_samples *s,
                    const arch_metrics *m);

/* Create dir if needed and write the three CSVs. Same returns. */
int cli_write_tables(const char *dir, const arch_scene *sc, const arch_samples *s,
                     const arch_metrics *m);

/* Write the text of buf to dir/name atomically (cli_output). Returns CLI_EXIT_OK, CLI_EXIT_IO or
 * CLI_EXIT_INTERNAL (message printed). */
int cli_write_buf(const char *dir, const char *name, const codec_buf *buf);

#endif
