/*
 * preset_reference.h — the stored reference for the preset checks (test_presets,
 * test_presets_accurate) and the presets' error targets. Provenance and the measurement of the
 * reference's own error: docs/accuracy.md, "Presets".
 */
#ifndef ARCHSIM_PRESET_REFERENCE_H
#define ARCHSIM_PRESET_REFERENCE_H

/* Error targets of the presets: relative error in frequency and in vsl_per_beat on the Fig. 1
 * scene. */
#define PRESET_TARGET_FAST 0.05
#define PRESET_TARGET_DEFAULT 0.01
#define PRESET_TARGET_ACCURATE 0.001

/* Reference: the Fig. 1 scene (engine defaults) at Q = 120, head 6:16, rtol 1e-6, atol 1e-8,
 * from its parabola to its periodic stop after beat 9 (t = 123.24, 68 288 steps): frequency and
 * vsl_per_beat over the window of beats 7-9 (its reported metrics; beats.csv row 9). The preset
 * runs are compared over the same beats, so they run to PRESET_REF_T_END (beat 9 of the presets
 * ends by t = 123; their periods are within 1 % of the reference's). */
#define PRESET_REF_BEAT 9
#define PRESET_REF_T_END 130.0
#define PRESET_REF_FREQUENCY 0.08275661792300368
#define PRESET_REF_VSL 0.029328782980772596

/* A bound on the reference's own relative error in both metrics (docs/accuracy.md). */
#define PRESET_REF_ERROR 0.001

#endif
