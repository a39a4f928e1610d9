/*
 * analysis_int.h — helpers private to the engine's analysis (analysis.c). Nothing outside
 * src/engine and tests/ includes it.
 */
#ifndef ANALYSIS_INT_H
#define ANALYSIS_INT_H

#include "arch.h"

/* CASA kinematics (casa.c): *out set to NaN (undetermined motility), then filled from the head
 * track over the N beats between the crossings cross[0..N] (docs/metrics.md section 3.1); the
 * motility category is left to the caller. ARCH_OK or ARCH_ENOMEM. */
void arch_an_casa_init(arch_casa *c);
arch_status arch_an_casa(const arch_samples *s, const arch_beat_opts *o, const double *cross,
                         size_t N, arch_casa *out, arch_error *err);

/* Progression of the track over the N beats between the crossings cross[0..N] (track.c,
 * docs/metrics.md section 3.2): *out set to NaN, then filled. ARCH_OK, or ARCH_EINVAL for missing
 * samples. */
void arch_an_progression_init(arch_progression *p);
arch_status arch_an_progression(const arch_samples *s, const double *cross, size_t N,
                                arch_progression *out, arch_error *err);

#endif
