/*
 * analysis_int.h — helpers shared by analysis.c (tracker, metrics), analysis_svg.c and
 * analysis_csv.c. Private to the engine; nothing outside src/engine and tests/ includes it.
 */
#ifndef ANALYSIS_INT_H
#define ANALYSIS_INT_H

#include <stdarg.h>

#include "arch.h"

/* Index i with t[i] <= tq < t[i+1], clamped to [0, n-2] (n >= 2; t strictly increasing). */
size_t arch_an_interval(const double *t, size_t n, double tq);

/* Profile value at joint position u = s Q in [0, Q] from an interior-joint row v[0..Q-2]
 * (v[j-2] at joint j, s_j = (j-1)/Q), with the model.md 0 D10 ends v(0) := v_2, v(Q) := 0, linear
 * in between. */
double arch_an_profile(const double *v, size_t Q, double u);

/* Append formatted text; ARCH_ENOMEM if the buffer cannot grow (the buffer keeps its old text). */
#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
arch_status
arch_buf_printf(arch_buf *b, const char *fmt, ...);
arch_status arch_buf_append(arch_buf *b, const char *text, size_t len);

/* Fill an arch_error (when non-NULL) with code and message; returns code. */
arch_status arch_an_fail(arch_error *err, arch_status code, const char *field, const char *msg);

/* CASA kinematics (casa.c): *out set to NaN (undetermined motility), then filled from the head
 * track over the N beats between the crossings cross[0..N] (docs/metrics.md section 3.1); the
 * motility category is left to the caller. ARCH_OK or ARCH_ENOMEM. */
void arch_an_casa_init(arch_casa *c);
arch_status arch_an_casa(const arch_samples *s, const arch_beat_opts *o, const double *cross,
                         size_t N, arch_casa *out, arch_error *err);

#endif
