/*
 * preset_reference.h — the stored reference for the preset checks (test_presets,
 * test_presets_accurate) and the presets' error targets. Provenance: docs/accuracy.md, "Presets".
 */
#ifndef ARCHSIM_PRESET_REFERENCE_H
#define ARCHSIM_PRESET_REFERENCE_H

/* Error targets of the presets: relative error in frequency and in vsl_per_beat on the Fig. 1
 * scene, against the converged discretisation, over the same beats. */
#define PRESET_TARGET_FAST 0.05
#define PRESET_TARGET_DEFAULT 0.01
#define PRESET_TARGET_ACCURATE 0.001

/* Every run starts from the scene's parabola and is compared over the window of beats 7-9
 * (arch_metrics_at_beat with beat 9), so it runs to PRESET_REF_T_END whatever its stop rules
 * would say (beat 9 of every preset ends by t = 124). */
#define PRESET_REF_BEAT 9
#define PRESET_REF_T_END 130.0

/* The converged values over beats 7-9: Richardson extrapolation in Q of three runs at head 6:16,
 * with the observed order (frequency 2.17, vsl 6.97):
 *   Q =  80, rtol 1e-5: frequency 0.08286465297, vsl 0.02929112487
 *   Q = 120, rtol 1e-6: frequency 0.08275661792, vsl 0.02932878298
 *   Q = 160, rtol 1e-6: frequency 0.08272106353, vsl 0.02933083295
 * Head 6:16 -> 8:24 (at Q = 80) moves them by 0.0013 % and 0.0048 %; rtol 1e-5 -> 1e-6 by less
 * than 0.004 %. */
#define PRESET_REF_FREQUENCY 0.0826800694
#define PRESET_REF_VSL 0.0293311516

/* A bound on the error of those values: the extrapolation with order 2 instead of the observed
 * one moves them by 0.006 % and 0.008 %; head and rtol add < 0.01 %. */
#define PRESET_REF_ERROR 0.0002

#endif
