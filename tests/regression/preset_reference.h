/*
 * preset_reference.h — the stored reference for the preset checks (test_presets,
 * test_presets_accurate), the presets' error targets, and each preset's measured error with its
 * drift band. Provenance: docs/accuracy.md, "Presets".
 *
 * The converged values below are produced by this engine (Richardson extrapolation of its own
 * runs): they are self-convergence values, not an independent oracle. They show that each preset
 * is within its target of what the engine converges to; they cannot show that the engine
 * converges to the right physics (the analytic and published checks do that: test_statics,
 * test_relax, test_kernels, model.md §3/§6).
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
 * Head 6:16 -> 8:24 (at Q = 80) moves them by 0.0013 % and 0.0048 %; rtol 1e-5 -> 1e-6 (at Q = 80,
 * measured at model version 6) by -0.0013 % and +0.0121 %. */
#define PRESET_REF_FREQUENCY 0.0826800694
#define PRESET_REF_VSL 0.0293311516

/* A bound on the error of those values: the extrapolation with order 2 instead of the observed
 * one moves them by 0.006 % and 0.008 %; head and rtol add < 0.01 %.
 * The three inputs mix tolerances (Q = 80 at rtol 1e-5). With the Q = 80 input run again at
 * rtol 1e-6 (frequency 0.08286357855, vsl 0.02929466031) the fit gives orders 2.14 / 6.7 and limits
 * 0.0826793570 / 0.0293311800: -0.0009 % / +0.0001 % from the values above, inside the bound, so
 * they are kept (docs/accuracy.md, "The converged values", has the run). */
#define PRESET_REF_ERROR 0.0002

/* The measured errors (relative, |value / converged - 1|, over beats 7-9) and a drift band around
 * each: a run must stay within the band of its measured error as well as within its target, so a
 * regression far smaller than the target is caught. The bands are 1.5x the largest drift that
 * four perturbations of the run produced, in units of the relative error (docs/accuracy.md,
 * "Presets": run.output_dt 0.05 and 0.2, which change CVODE's first step, and run.parabola_a
 * 0.1 +- 1e-7): at model version 7 they moved fast by up to 0.14 % in frequency and 0.34 % in
 * vsl, default by up to 0.26 % and 0.17 % (the same perturbations at version 6: fast 0.19 % /
 * 0.17 %, default 0.21 % / 0.14 %). fast and default: measured at model version 7 (numerics.
 * m_scale 1); accurate: at model version 2 (re-run at model version 6: 0.055 % / 0.005 %, inside
 * its drift band; docs/accuracy.md), and it keeps m_scale 0, so version 7 does not change it. A change that alters the numerics on purpose (a model
 * version bump) re-measures these with `test_presets fast default` / `test_presets accurate` and
 * updates them here and in docs/accuracy.md. */
#define PRESET_MEASURED_FAST_FREQUENCY 0.01166
#define PRESET_MEASURED_FAST_VSL 0.00785
#define PRESET_DRIFT_FAST 0.0052
#define PRESET_MEASURED_DEFAULT_FREQUENCY 0.00648
#define PRESET_MEASURED_DEFAULT_VSL 0.00284
#define PRESET_DRIFT_DEFAULT 0.0039
#define PRESET_MEASURED_ACCURATE_FREQUENCY 0.00053
#define PRESET_MEASURED_ACCURATE_VSL 0.00004
#define PRESET_DRIFT_ACCURATE 0.0001

#endif
