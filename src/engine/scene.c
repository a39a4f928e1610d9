/*
 * scene.c — the scene's defaults, its field table and its validation.
 *
 * DESIGN. One static table lists every scalar field with its JSON path, offset, default, range,
 * unit and a sentence of documentation. arch_scene_init fills defaults from it, the codec decodes
 * JSON through it, validation checks ranges from it, and docs/scene.md is written from it. Rules
 * that involve more than one field (Q a multiple of 1/(1-ell)...) are checked after the table.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arch.h"
#include "arch_int.h"

static const char *const names_hydro[] = {"nonlocal", "local", NULL};
static const char *const names_head[] = {"ellipsoid", "none", NULL};
static const char *const names_anchor[] = {"free", "clamped", NULL};
static const char *const names_repulsion[] = {"on", "off", "auto", NULL};
static const char *const names_active[] = {"arch", "passive", "constant", "arch_asymmetric", NULL};
static const char *const names_stiffness[] = {"tapered", "uniform", NULL};
static const char *const names_rep_head[] = {"per_point", "area", NULL};
static const char *const names_rep_distance[] = {"quadrature", "midpoint", "segment", NULL};
static const char *const names_initial[] = {"parabola", "parabola_section", "user", NULL};
static const char *const names_jacobian[] = {"structured", "fd", NULL};
static const char *const names_phase[] = {"kappa", "m", NULL};
static const char *const names_accuracy[] = {"default", "fast", "accurate", "custom", NULL};

/* The accuracy presets, chosen from the measured accuracy study of the Fig. 1 scene
 * (docs/accuracy.md): the cheapest measured combination whose frequency and vsl_per_beat errors
 * against the converged values (Richardson in Q, compared over the same beats) meet the target.
 * Index = arch_accuracy.
 *   fast     (<= 5 %):   measured 1.166 %, 0.785 % (rtol 1e-3: +-0.3 % integration noise)
 *   default  (<= 1 %):   measured 0.648 %, 0.284 %
 *   accurate (<= 0.1 %): measured 0.055 %, 0.005 % (test_presets; preset_reference.h) */
typedef struct {
#define PRESET_MEMBER(name, type) type name;
    ARCH_PRESET_FIELDS(PRESET_MEMBER)
#undef PRESET_MEMBER
} accuracy_preset;
/* m_scale: 1 at the rtol-1e-3 presets; 0 at accurate, where the absolute weight raised the vsl
 * error from 0.005 % to 0.074 % of its 0.1 % target (docs/accuracy.md). */
static const accuracy_preset presets[3] = {
    [ARCH_ACCURACY_DEFAULT] = {60, 2, 6, 1e-3, 1e-5, 1.0},
    [ARCH_ACCURACY_FAST] = {40, 2, 6, 1e-3, 1e-5, 1.0},
    [ARCH_ACCURACY_ACCURATE] = {160, 4, 10, 1e-5, 1e-7, 0.0},
};
static const char *const preset_paths[] = {
#define PRESET_PATH(name, type) "numerics." #name,
    ARCH_PRESET_FIELDS(PRESET_PATH)
#undef PRESET_PATH
    NULL};

#define OFF(member) offsetof(arch_scene, member)
#define REAL(path, member, def, lo, hi, open, unit, doc)                                          \
    {path, ARCH_FIELD_REAL, OFF(member), def, lo, hi, open, NULL, unit, doc}
#define COUNT(path, member, def, lo, hi, unit, doc)                                               \
    {path, ARCH_FIELD_COUNT, OFF(member), def, lo, hi, 0, NULL, unit, doc}
#define ENUM(path, member, names, doc)                                                            \
    {path, ARCH_FIELD_ENUM, OFF(member), 0, 0, 0, 0, names, "", doc}
#define BOOL(path, member, def, doc) {path, ARCH_FIELD_BOOL, OFF(member), def, 0, 1, 0, NULL, "", doc}

static const arch_field fields[] = {
    REAL("params.S", params.S, 18.0, 0.0, 100.0, 1, "dimensionless",
         "Swimming parameter L(mu/(E_d tau_d))^(1/4); S^4 multiplies the hydrodynamic moment."),
    REAL("params.rho", params.rho, 36.4, 1.0, 1000.0, 0, "dimensionless",
         "Stiffness ratio E_p/E_d between the flagellum base and the distal flagellum."),
    REAL("params.M", params.M, 900.0, 0.0, 1.0e5, 0, "dimensionless",
         "Active moment parameter L^2 m_c / E_d."),
    REAL("params.kappa_c", params.kappa_c, 1.5, 0.0, 1000.0, 1, "dimensionless (1/L)",
         "Critical curvature at which the active moment switches direction."),
    REAL("params.kappa_c_neg", params.kappa_c_neg, 1.5, 0.0, 1000.0, 1, "dimensionless (1/L)",
         "Critical curvature for negative bends (m < 0), used only with effects.active = "
         "arch_asymmetric (the extension proposed in the paper's Discussion)."),
    REAL("params.d", params.d, 0.78, 0.0, 1.0, 1, "flagellum lengths",
         "Taper length: E(s) falls quadratically from rho at s=0 to 1 at s=d (model.md 9.4)."),
    REAL("params.ell", params.ell, 0.95, 0.0, 1.0, 1, "flagellum lengths",
         "Start of the inactive end piece: no active moment on s > ell."),
    REAL("params.head_a1", params.head_a1, 0.04, 0.0, 0.5, 1, "flagellum lengths",
         "Head semi-axis along the flagellum tangent at the base."),
    REAL("params.head_a2", params.head_a2, 0.032, 0.0, 0.5, 1, "flagellum lengths",
         "Head semi-axis in the beat plane, normal to the tangent."),
    REAL("params.head_a3", params.head_a3, 0.02, 0.0, 0.5, 1, "flagellum lengths",
         "Head semi-axis normal to the beat plane."),
    REAL("params.rep_A", params.rep_A, 100.0, 0.0, 1.0e6, 0, "force per length (units of f)",
         "Repulsion strength A in A exp(-Bd)/(1-exp(-Bd)) (model.md 5)."),
    REAL("params.rep_B_eps", params.rep_B_eps, 4.0, 0.0, 100.0, 1, "dimensionless",
         "Repulsion decay: B = rep_B_eps / eps_flag."),
    REAL("params.rep_cutoff_eps", params.rep_cutoff_eps, 4.0, 0.0, 100.0, 1, "eps_flag",
         "Pairs farther apart than rep_cutoff_eps * eps_flag feel no repulsion."),
    REAL("params.rep_exclusion_eps", params.rep_exclusion_eps, 8.0, 0.0, 100.0, 1, "eps_flag",
         "Arclength window |s - s'| < delta inside which flagellum points do not repel (the "
         "point-sampled forms round it up to whole segments); must be at least rep_cutoff_eps."),
    ENUM("params.rep_head_weight", params.rep_head_weight, names_rep_head,
         "Weight of the head surface in the head repulsion: per_point, weight 1 per point of a "
         "rep_head_points-point set (with rep_distance = quadrature: rep_head_points / A_H per "
         "unit area, independent of numerics.head_nq; else 1 per head quadrature point), or "
         "area (1 per unit area, the paper's dY)."),
    REAL("params.rep_head_points", params.rep_head_points, 216.0, 0.0, 1.0e6, 0, "points",
         "Point count whose weight of 1 per point per_point spreads over the head surface with "
         "rep_distance = quadrature (216 = the default numerics.head_nq = 6)."),

    ENUM("params.rep_distance", params.rep_distance, names_rep_distance,
         "Discretisation of the repulsion: quadrature, the paper's integrals segment against "
         "segment to quadrature accuracy and the head by a local analytic form (converges in Q; "
         "docs/engine.md); midpoint, sampled at segment midpoints against the other segment "
         "(model.md 0 D4); segment, between the closest points of the two segments. The last two "
         "are under-resolved (kept for comparison)."),
    ENUM("effects.hydrodynamics", effects.hydrodynamics, names_hydro,
         "nonlocal: regularised stokeslets with a NEAREST head (the paper); local: resistive-force "
         "theory for the flagellum and the ellipsoid's exact resistance for the head."),
    ENUM("effects.head", effects.head, names_head,
         "ellipsoid: rigid head clamped to the flagellum base; none: a free flagellum."),
    ENUM("effects.anchor", effects.anchor, names_anchor,
         "free: force- and moment-free swimming; clamped: the head is held (tethered cell), "
         "its position and angle fixed."),
    ENUM("effects.repulsion", effects.repulsion, names_repulsion,
         "Short-range repulsion that prevents self-intersection (model.md 5); auto: the same "
         "forces, with pairs screened by a cheap distance check first."),
    ENUM("effects.active", effects.active, names_active,
         "arch: curvature-switched active moment; arch_asymmetric: separate thresholds kappa_c "
         "and kappa_c_neg; passive: no active moment (M = 0); constant: m frozen at m0."),
    ENUM("effects.stiffness", effects.stiffness, names_stiffness,
         "tapered: E(s) with rho and d; uniform: E = 1."),
    BOOL("effects.end_piece", effects.end_piece, 1,
         "Switch the active moment off on the distal end piece s > ell."),

    ENUM("numerics.accuracy", numerics.accuracy, names_accuracy,
         "Accuracy preset fixing Q, head_nf, head_nq, rtol, atol and m_scale, chosen from the measured "
         "accuracy study (docs/accuracy.md); custom: set them yourself. Giving one of those fields "
         "with a different value makes the scene custom, or is an error next to a named preset."),
    COUNT("numerics.Q", numerics.Q, 60, 4, 400, "segments",
          "Number of flagellum segments; with the end piece on, ell*Q must be an integer."),
    COUNT("numerics.head_nf", numerics.head_nf, 2, 1, 12, "per cube face",
          "Head force points: 6 n^2 cube-sphere points; use an even n."),
    COUNT("numerics.head_nq", numerics.head_nq, 6, 1, 48, "per cube face",
          "Head quadrature points: 6 n^2 cube-sphere points; use an even n."),
    REAL("numerics.eps_flag", numerics.eps_flag, 0.01, 0.0, 0.1, 1, "flagellum lengths",
         "Regularisation length of the flagellum segments and of the repulsion."),
    REAL("numerics.eps_head", numerics.eps_head, 0.01, 0.0, 0.1, 1, "flagellum lengths",
         "Regularisation length of the head stokeslets."),
    REAL("numerics.rtol", numerics.rtol, 1.0e-3, 1.0e-12, 0.1, 0, "dimensionless",
         "CVODE relative tolerance."),
    REAL("numerics.atol", numerics.atol, 1.0e-5, 1.0e-14, 0.1, 0, "state units",
         "CVODE absolute tolerance on X0, theta and m."),
    REAL("numerics.m_scale", numerics.m_scale, 1.0, 0.0, 100.0, 0, "active-moment units",
         "Scale of the active moments m in CVODE's error test: their tolerance is rtol * m_scale "
         "+ atol, absolute (|m| <= 2); 0: relative like theta, rtol * min(|m|, 1) + atol, which "
         "shrinks to atol wherever m crosses zero (docs/accuracy.md)."),
    ENUM("numerics.jacobian", numerics.jacobian, names_jacobian,
         "structured: frozen-geometry Jacobian (model.md 7.3); fd: finite differences of the RHS."),
    COUNT("numerics.max_order", numerics.max_order, 5, 1, 5, "", "Maximum BDF order."),
    BOOL("numerics.head_symmetry", numerics.head_symmetry, 1,
         "Use the head's mirror symmetry about the beat plane to halve its unknowns "
         "(model.md 3.5); changes results only at round-off."),
    COUNT("numerics.max_err_test_fails", numerics.max_err_test_fails, 50, 1, 1000, "",
          "CVODE error-test failures tolerated within one step (the ARCH law is discontinuous, "
          "model.md 7.3 item 7)."),
    COUNT("numerics.max_conv_fails", numerics.max_conv_fails, 50, 1, 1000, "",
          "CVODE nonlinear-solver convergence failures tolerated within one step."),
    BOOL("numerics.switch_events", numerics.switch_events, 0,
         "Locate every switch of the ARCH law (m = 0, kappa = +-kappa_c) with CVODE's root "
         "finding and restart the BDF history there (docs/engine.md)."),
    REAL("numerics.rep_nodes", numerics.rep_nodes, 2.0, 0.0, 100.0, 1, "per decay length",
         "Repulsion quadrature (rep_distance = quadrature): outer Gauss-Legendre nodes per "
         "decay length 1/B on each segment (at least 2 per segment)."),
    REAL("numerics.rft_q", numerics.rft_q, 0.5, 0.0, 100.0, 1, "flagellum lengths",
         "Length q of the resistive-force coefficients 4 pi/(ln(2q/a) + 1/2), 2 pi/(ln(2q/a) - "
         "1/2) with a = eps_flag (effects.hydrodynamics = local); 0.5 matches a straight "
         "regularised-stokeslet line of unit length at leading order."),

    REAL("run.t_end", run.t_end, 300.0, 0.0, 1.0e5, 1, "tau_d",
         "Simulated time at which the run stops at the latest."),
    REAL("run.output_dt", run.output_dt, 0.1, 0.0, 1.0e5, 1, "tau_d", "Spacing of the stored samples."),
    REAL("run.wall_budget", run.wall_budget, 0.0, 0.0, 1.0e7, 0, "s",
         "Wall-clock budget; 0 means none."),
    COUNT("run.max_steps", run.max_steps, 0, 0, 1.0e9, "steps", "CVODE step budget; 0 means none."),
    ENUM("run.initial", run.initial, names_initial,
         "parabola: y = a x^2 on -1 <= x <= 1 at equal arclength, rescaled to unit length "
         "(model.md 0 D9, the paper's default); parabola_section: the unit-arclength section of y = a x^2 centred on the "
         "vertex, not rescaled (model.md 0 D9, option B); user: "
         "initial.theta."),
    REAL("run.parabola_a", run.parabola_a, 0.1, 0.0, 10.0, 1, "dimensionless",
         "Coefficient a of the initial parabola y = a x^2."),
    REAL("run.m0", run.m0, 1.0, -10.0, 10.0, 0, "dimensionless",
         "Initial active moment at every node; must be non-zero (m = 0 never moves)."),
    BOOL("run.stop_when_periodic", run.stop_when_periodic, 1,
         "End the run as soon as the beat is a limit cycle to the tolerances below (or the "
         "swimmer is at rest, or max_beats is reached)."),
    BOOL("run.stop_on_contact", run.stop_on_contact, 1,
         "End the run (status self_contact) when two flagellum segments cross or the flagellum "
         "enters the head, checked after every step."),
    COUNT("run.stable_beats", run.stable_beats, 3, 2, 16, "beats",
          "Consecutive beats that must repeat; the metrics average over them."),
    REAL("run.period_tol", run.period_tol, 1e-2, 0.0, 1.0, 1, "dimensionless",
         "Largest relative change of the period between consecutive stable beats."),
    REAL("run.periodicity_tol", run.periodicity_tol, 0.05, 0.0, 10.0, 1, "rad",
         "Largest body-frame shape difference (theta - theta_1) between consecutive beats at "
         "equal phase."),
    REAL("run.amplitude_tol", run.amplitude_tol, 1e-2, 0.0, 1.0, 1, "dimensionless",
         "Largest relative change of the phase signal's RMS between consecutive beats."),
    COUNT("run.max_beats", run.max_beats, 100, 0, 10000, "beats",
          "Stop after this many beats without a stable one; 0 means no cap."),
    ENUM("run.phase_signal", run.phase_signal, names_phase,
         "Signal whose upward zero crossings mark the beats: curvature or active moment."),
    REAL("run.phase_s", run.phase_s, 0.5, 0.0, 1.0, 1, "flagellum lengths",
         "Arclength at which the phase signal is read."),
    REAL("run.still_window", run.still_window, 5.0, 0.0, 1.0e4, 1, "tau_d",
         "Window Delta of the no-beat rule (model.md 4.2)."),
    REAL("run.still_psi_tol", run.still_psi_tol, 1e-4, 0.0, 1.0, 1, "rad",
         "No beat: body-frame shape change over one window below this."),
    REAL("run.still_m_tol", run.still_m_tol, 1e-3, 0.0, 1.0, 1, "dimensionless",
         "No beat: active-moment change over one window below this."),
    REAL("run.still_x0_tol", run.still_x0_tol, 1e-4, 0.0, 1.0, 1, "flagellum lengths",
         "No beat: joint displacement over one window below this."),
    REAL("units.length_um", units.length_um, 50.0, 30.0, 60.0, 0, "um",
         "Flagellum length l that turns L into micrometres for the CASA kinematics and the class "
         "criteria (the paper's fitted range; model.md 2.2 takes 50); the dynamics do not read it."),
    REAL("units.tau_d", units.tau_d, 0.01, 1e-4, 10.0, 0, "s",
         "Switching time tau_d in seconds for the CASA kinematics (not measurable directly: to "
         "match a measured beat frequency f set it to metrics.frequency / f); the dynamics do not "
         "read it."),
    REAL("units.frame_rate", units.frame_rate, 60.0, 0.0, 1.0e5, 0, "Hz",
         "Frame rate at which the CASA kinematics read the head track, as a camera would (the "
         "hyperactivation criteria are for 60 Hz); 0 reads every stored sample."),
};

arch_status arch_accuracy_apply(arch_scene *sc, int preset)
{
    if (preset < 0 || preset >= ARCH_ACCURACY_CUSTOM)
        return ARCH_EINVAL;
    const accuracy_preset *p = &presets[preset];
    sc->numerics.accuracy = preset;
#define PRESET_SET(name, type) sc->numerics.name = p->name;
    ARCH_PRESET_FIELDS(PRESET_SET)
#undef PRESET_SET
    return ARCH_OK;
}

static int preset_matches(const arch_scene *sc, int a)
{
    const accuracy_preset *p = &presets[a];
    int same = 1;
#define PRESET_SAME(name, type) same &= sc->numerics.name == p->name;
    ARCH_PRESET_FIELDS(PRESET_SAME)
#undef PRESET_SAME
    return same;
}

int arch_accuracy_of(const arch_scene *sc)
{
    const int a = sc->numerics.accuracy;
    if (a >= 0 && a < ARCH_ACCURACY_CUSTOM && preset_matches(sc, a))
        return a;
    for (int k = 0; k < ARCH_ACCURACY_CUSTOM; ++k)
        if (preset_matches(sc, k))
            return k;
    return ARCH_ACCURACY_CUSTOM;
}

int arch_accuracy_controls(const char *path)
{
    for (size_t i = 0; preset_paths[i]; ++i)
        if (strcmp(preset_paths[i], path) == 0)
            return 1;
    return 0;
}

const arch_field *arch_scene_fields(size_t *count)
{
    if (count)
        *count = sizeof fields / sizeof fields[0];
    return fields;
}

void arch_scene_init(arch_scene *sc)
{
    if (!sc)
        return;
    memset(sc, 0, sizeof *sc);
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; ++i) {
        const arch_field *f = &fields[i];
        char *p = (char *)sc + f->offset;
        switch (f->type) {
        case ARCH_FIELD_REAL:
            *(double *)p = f->def;
            break;
        case ARCH_FIELD_COUNT:
            *(size_t *)p = (size_t)f->def;
            break;
        case ARCH_FIELD_ENUM:
        case ARCH_FIELD_BOOL:
            *(int *)p = (int)f->def;
            break;
        }
    }
}

void arch_scene_fini(arch_scene *sc)
{
    if (!sc)
        return;
    free(sc->initial.theta);
    free(sc->initial.m);
    sc->initial.theta = NULL;
    sc->initial.m = NULL;
    sc->initial.n_theta = sc->initial.n_m = 0;
    sc->initial.parent[0] = '\0';
}

arch_status arch_scene_copy(arch_scene *dst, const arch_scene *src)
{
    *dst = *src;
    dst->initial.theta = NULL;
    dst->initial.m = NULL;
    if (src->initial.n_theta) {
        dst->initial.theta = malloc(src->initial.n_theta * sizeof(double));
        if (!dst->initial.theta)
            goto fail;
        memcpy(dst->initial.theta, src->initial.theta, src->initial.n_theta * sizeof(double));
    }
    if (src->initial.n_m) {
        dst->initial.m = malloc(src->initial.n_m * sizeof(double));
        if (!dst->initial.m)
            goto fail;
        memcpy(dst->initial.m, src->initial.m, src->initial.n_m * sizeof(double));
    }
    return ARCH_OK;
fail:
    arch_scene_fini(dst);
    return ARCH_ENOMEM;
}

/* J_ell: index (1-based) of the last joint carrying an active moment [model.md 0 D2]. */
size_t arch_scene_j_ell(const arch_scene *sc)
{
    size_t Q = sc->numerics.Q;
    if (!sc->effects.end_piece)
        return Q + 1; /* m on joints 2..Q+1: the active moment reaches the free end s = 1 */
    /* ell <= 1, so j <= Q + 1; ell = 1 is the same as no end piece */
    return (size_t)lround(sc->params.ell * (double)Q) + 1;
}

size_t arch_scene_n_m(const arch_scene *sc)
{
    if (sc->effects.active == ARCH_ACTIVE_PASSIVE)
        return 0;
    return arch_scene_j_ell(sc) - 1;
}

size_t arch_scene_n_state(const arch_scene *sc)
{
    return 2 + sc->numerics.Q + arch_scene_n_m(sc);
}

int arch_key_form_valid(const char *s)
{
    size_t n = 0;
    for (; s[n]; ++n)
        if (!((s[n] >= '0' && s[n] <= '9') || (s[n] >= 'a' && s[n] <= 'f')))
            return 0;
    return n == 64;
}

/* Fill err for field `path`. fmt starts with "%s", which stands for the path; the remaining
 * conversions take the variadic arguments. */
static arch_status fail_field(arch_error *err, const char *path, const char *fmt, ...)
{
    if (!err)
        return ARCH_EINVAL;
    char rest[sizeof err->message];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(rest, sizeof rest, strncmp(fmt, "%s", 2) == 0 ? fmt + 2 : fmt, ap);
    va_end(ap);
    return arch_error_set(err, ARCH_EINVAL, path, "%s%s", path, rest);
}

static arch_status check_table_field(const arch_scene *sc, const arch_field *f, arch_error *err)
{
    const char *p = (const char *)sc + f->offset;
    switch (f->type) {
    case ARCH_FIELD_REAL: {
        double v = *(const double *)p;
        if (!isfinite(v) || v < f->min || v > f->max || (f->min_open && v == f->min))
            return fail_field(err, f->path,
                              f->min_open ? "%s must be a finite number in (%g, %g]"
                                          : "%s must be a finite number in [%g, %g]",
                              f->min, f->max);
        break;
    }
    case ARCH_FIELD_COUNT: {
        size_t v = *(const size_t *)p;
        if ((double)v < f->min || (double)v > f->max)
            return fail_field(err, f->path, "%s must be an integer in [%g, %g]", f->min, f->max);
        break;
    }
    case ARCH_FIELD_ENUM: {
        int v = *(const int *)p;
        int n = 0;
        while (f->names[n])
            ++n;
        if (v < 0 || v >= n)
            return fail_field(err, f->path, "%s: enumeration value out of range (0..%d)", n - 1);
        break;
    }
    case ARCH_FIELD_BOOL: {
        int v = *(const int *)p;
        if (v != 0 && v != 1)
            return fail_field(err, f->path, "%s must be true or false");
        break;
    }
    }
    return ARCH_OK;
}

arch_status arch_scene_validate(const arch_scene *sc, arch_error *err)
{
    if (!sc)
        return ARCH_EINVAL;
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; ++i) {
        arch_status rc = check_table_field(sc, &fields[i], err);
        if (rc != ARCH_OK)
            return rc;
    }
    const size_t Q = sc->numerics.Q;
    if (sc->effects.anchor == ARCH_ANCHOR_CLAMPED && sc->effects.head == ARCH_HEAD_NONE)
        return fail_field(err, "effects.anchor",
                          "%s: \"clamped\" holds the head, so it needs effects.head = \"ellipsoid\"");
    if (sc->effects.end_piece) {
        double lq = sc->params.ell * (double)Q;
        if (fabs(lq - round(lq)) > 1e-9)
            return fail_field(err, "numerics.Q",
                              "%s: ell*Q must be an integer with the end piece on (ell = %g, Q = %g); "
                              "with ell = 0.95 use a multiple of 20",
                              sc->params.ell, (double)Q);
        if (lround(lq) < 2)
            return fail_field(err, "numerics.Q", "%s: ell*Q = %g must be at least 2 (Q = %g)", lq,
                              (double)Q);
    }
    if (sc->params.rep_exclusion_eps < sc->params.rep_cutoff_eps)
        return fail_field(err, "params.rep_exclusion_eps",
                          "%s must be at least params.rep_cutoff_eps (%g < %g): a straight "
                          "filament must feel no repulsion",
                          sc->params.rep_exclusion_eps, sc->params.rep_cutoff_eps);
    if (sc->effects.head == ARCH_HEAD_ELLIPSOID) {
        if (sc->numerics.head_nf % 2 || sc->numerics.head_nq % 2)
            return fail_field(err, sc->numerics.head_nf % 2 ? "numerics.head_nf" : "numerics.head_nq",
                              "%s must be even so that no head point lies on the beat plane "
                              "(head_nf = %g, head_nq = %g)",
                              (double)sc->numerics.head_nf, (double)sc->numerics.head_nq);
        if (sc->numerics.head_nq < sc->numerics.head_nf)
            return fail_field(err, "numerics.head_nq",
                              "%s must be at least numerics.head_nf (%g < %g): quadrature is finer "
                              "than force",
                              (double)sc->numerics.head_nq, (double)sc->numerics.head_nf);
    }
    if (sc->run.output_dt > sc->run.t_end)
        return fail_field(err, "run.output_dt", "%s must not exceed run.t_end (%g > %g)",
                          sc->run.output_dt, sc->run.t_end);
    if (sc->run.t_end / sc->run.output_dt > 1.0e6)
        return fail_field(err, "run.output_dt",
                          "%s: at most 1e6 samples per run (t_end/output_dt = %g, limit %g)",
                          sc->run.t_end / sc->run.output_dt, 1.0e6);
    if (sc->effects.active != ARCH_ACTIVE_PASSIVE && sc->run.m0 == 0.0 && !sc->initial.m)
        return fail_field(err, "run.m0",
                          "%s must be non-zero: m = 0 is a fixed point of the ARCH law");
    if (sc->run.initial == ARCH_INITIAL_USER) {
        if (!sc->initial.theta || sc->initial.n_theta != Q)
            return fail_field(err, "initial.theta",
                              "%s must hold numerics.Q = %g tangent angles (got %g)", (double)Q,
                              (double)sc->initial.n_theta);
    } else if (sc->initial.theta) {
        return fail_field(err, "initial.theta",
                          "%s is given but run.initial is not \"user\"");
    }
    for (size_t k = 0; k < sc->initial.n_theta; ++k) {
        if (!isfinite(sc->initial.theta[k])) {
            char path[64];
            snprintf(path, sizeof path, "initial.theta[%zu]", k);
            return fail_field(err, path, "%s must be finite");
        }
    }
    if (sc->initial.m) {
        size_t P = arch_scene_n_m(sc);
        if (sc->initial.n_m != P)
            return fail_field(err, "initial.m", "%s must hold %g active moments (got %g)",
                              (double)P, (double)sc->initial.n_m);
        for (size_t k = 0; k < sc->initial.n_m; ++k) {
            if (!isfinite(sc->initial.m[k]) || sc->initial.m[k] == 0.0) {
                char path[64];
                snprintf(path, sizeof path, "initial.m[%zu]", k);
                return fail_field(err, path, "%s must be finite and non-zero");
            }
        }
    }
    for (int i = 0; i < 2; ++i)
        if (!isfinite(sc->initial.x0[i]))
            return fail_field(err, i ? "initial.x0[1]" : "initial.x0[0]", "%s must be finite");
    if (sc->initial.parent[0]) {
        if (!arch_key_form_valid(sc->initial.parent))
            return fail_field(err, "initial.parent",
                              "%s must be a cache key: 64 lower-case hex digits");
        if (sc->run.initial != ARCH_INITIAL_USER)
            return fail_field(err, "initial.parent", "%s is given but run.initial is not \"user\"");
    }
    return ARCH_OK;
}

/* The first field whose difference between a and b changes the state's size, or NULL. */
static const char *state_size_field(const arch_scene *a, const arch_scene *b)
{
    if (a->numerics.Q != b->numerics.Q)
        return "numerics.Q";
    if ((a->effects.active == ARCH_ACTIVE_PASSIVE) != (b->effects.active == ARCH_ACTIVE_PASSIVE))
        return "effects.active";
    if (arch_scene_n_m(a) == arch_scene_n_m(b))
        return NULL;
    return a->effects.end_piece != b->effects.end_piece ? "effects.end_piece" : "params.ell";
}

arch_status arch_scene_continue(arch_scene *sc, const arch_scene *parent, const double *z,
                                size_t n, const char *parent_key, arch_error *err)
{
    if (!sc || !parent || (!z && n))
        return fail_field(err, "", "continuation: missing scene or state");
    const char *field = state_size_field(sc, parent);
    if (field) {
        char mine[64], theirs[64];
        const char *what = strcmp(field, "numerics.Q") == 0 ? "Q" : "active moments";
        snprintf(mine, sizeof mine, "%zu", strcmp(field, "numerics.Q") == 0 ? sc->numerics.Q
                                                                            : arch_scene_n_m(sc));
        snprintf(theirs, sizeof theirs, "%zu",
                 strcmp(field, "numerics.Q") == 0 ? parent->numerics.Q : arch_scene_n_m(parent));
        return fail_field(err, field,
                          "%s differs from the parent run's, so its final state does not fit "
                          "(%s %s here, %s in the parent): a continuation keeps the state's size",
                          what, mine, theirs);
    }
    const size_t Q = sc->numerics.Q, P = arch_scene_n_m(sc);
    if (n != 2 + Q + P)
        return fail_field(err, "z_final", "%s holds %g values; a state of this scene has %g",
                          (double)n, (double)(2 + Q + P));
    if (parent_key && parent_key[0] && !arch_key_form_valid(parent_key))
        return fail_field(err, "initial.parent",
                          "%s must be a cache key: 64 lower-case hex digits");
    double *theta = malloc(Q * sizeof *theta);
    double *m = P ? malloc(P * sizeof *m) : NULL;
    if (!theta || (P && !m)) {
        free(theta);
        free(m);
        if (err) {
            arch_error_clear(err);
            err->code = ARCH_ENOMEM;
            snprintf(err->message, sizeof err->message, "out of memory");
        }
        return ARCH_ENOMEM;
    }
    memcpy(theta, z + 2, Q * sizeof *theta);
    if (P)
        memcpy(m, z + 2 + Q, P * sizeof *m);
    free(sc->initial.theta);
    free(sc->initial.m);
    sc->initial.theta = theta;
    sc->initial.n_theta = Q;
    sc->initial.m = m;
    sc->initial.n_m = P;
    sc->initial.x0[0] = sc->initial.x0[1] = 0.0;
    snprintf(sc->initial.parent, sizeof sc->initial.parent, "%s", parent_key ? parent_key : "");
    sc->run.initial = ARCH_INITIAL_USER;
    return ARCH_OK;
}
