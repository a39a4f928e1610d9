/*
 * model.c — the ARCH elastohydrodynamic system: one right-hand side of the ODE and its
 * structured Jacobian (model.md 2, 5, 7.3).
 *
 * DESIGN. The system is assembled in the head's body frame (origin at the joint X0, e1 along the
 * tangent at s = 0), where the head's points, its NEAREST self-interaction block S_hh, the
 * counts and the levers are constant: S_hh is built and LU-factorised once in arch_model_init.
 * At every RHS the head strengths are eliminated by a Schur complement (model.md 7.3 item 3),
 *     g = GK [U, thetadot_1] - W f,   GK = S_hh^{-1} K_h (constant),  W = S_hh^{-1} D_hf,
 * with S_hh^{-1} formed once, so that the coupling is two matrix products per RHS:
 * [-C; S_fh] S_hh^{-1} (C = the force and moment rows, constant) and that times D_hf, whose rows
 * are the reduced system's rows R2, R3, R4 in order,
 * leaving a dense (3Q + 2)-square system in u = [U_x, U_y, thetadot_1..Q, f_1x, f_1y, ...]:
 *     rows 0..Q-2   (R1) moment balance about joints 2..Q, divided by S^4,
 *     rows Q-1, Q   (R2) total force,  row Q+1 (R3) total z-moment about X0,
 *     rows Q+2..    (R4) no-slip at segment midpoints (x, y interleaved).
 * Only the right-hand side b (rows R1) depends on m and on curvature, affinely; the Jacobian
 * freezes the geometry of A and differentiates b exactly (the repulsion's term: repulsion.c).
 * No function called per RHS allocates.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arch_int.h"

#define COL(A, ld, r, c) (A)[(size_t)(r) + (size_t)(c) * (ld)]

static double now_seconds(void)
{
    return arch_wall_clock();
}

double arch_stiffness_at(const arch_scene *sc, double s)
{
    if (sc->effects.stiffness == ARCH_STIFFNESS_UNIFORM)
        return 1.0;
    const double d = sc->params.d;
    if (s > d)
        return 1.0;
    const double x = (s - d) / d;
    return (sc->params.rho - 1.0) * x * x + 1.0;
}

static double sgn(double x)
{
    return (x > 0.0) - (x < 0.0);
}

double arch_law_rate(double m, double kappa, double kappa_c)
{
    const double s = sgn(m);
    const double H = (kappa_c - s * kappa) > 0.0 ? 1.0 : 0.0;
    return -(m - 2.0 * s) * H - s;
}

void arch_model_fini(arch_model *mo)
{
    if (!mo)
        return;
    arch_head_geom_fini(&mo->head);
    arch_repulsion_fini(mo);
    double *bufs[] = {mo->E,   mo->wI,  mo->H,    mo->GK,   mo->crow, mo->jx,    mo->jy,
                      mo->mx,  mo->my,  mo->alpha, mo->xmid3, mo->Dhf, mo->Sfh,  mo->SG,
                      mo->SH,  mo->A,   mo->u,    mo->frep, mo->brep, mo->brep2, mo->Bj,
                      mo->gvec, mo->zfact, mo->work, mo->ca, mo->sa, mo->hacc};
    for (size_t i = 0; i < sizeof bufs / sizeof bufs[0]; ++i)
        free(bufs[i]);
    free(mo->Hpiv);
    free(mo->piv);
    free(mo->iwork);
    memset(mo, 0, sizeof *mo);
}

static double *zalloc(size_t n, int *ok)
{
    double *p = calloc(n ? n : 1, sizeof(double));
    if (!p)
        *ok = 0;
    return p;
}

/* Constant head operators in the body frame: S_hh and its LU, GK, the force/moment rows. */
static arch_status build_head(arch_model *mo, const arch_scene *sc, arch_error *err)
{
    const double axes[3] = {sc->params.head_a1, sc->params.head_a2, sc->params.head_a3};
    const double centre[3] = {-sc->params.head_a1, 0.0, 0.0}; /* joint at the long-axis pole */
    arch_status rc = arch_head_geom_build(&mo->head, sc->numerics.head_nf, sc->numerics.head_nq,
                                          axes, centre);
    if (rc != ARCH_OK)
        return rc;
    if (sc->numerics.head_symmetry) {
        rc = arch_head_geom_mirror(&mo->head, err);
        if (rc != ARCH_OK)
            return rc;
    }
    const size_t nf = mo->head.nf, nu = mo->head.nu_f, nh = 3 * nu;
    mo->nh = nh;
    mo->head_centre[0] = centre[0];
    mo->head_centre[1] = 0.0;
    mo->head_reach = fmax(axes[0], fmax(axes[1], axes[2]));
    mo->head_a1 = axes[0];
    mo->head_a2 = axes[1];
    arch_repulsion_head_weights(mo, sc);
    int ok = 1;
    mo->H = zalloc(nh * nh, &ok);
    mo->GK = zalloc(nh * 3, &ok);
    mo->crow = zalloc(3 * nh, &ok);
    mo->Hpiv = malloc(nh * sizeof(int));
    if (!ok || !mo->Hpiv)
        return ARCH_ENOMEM;
    arch_nearest_operator(&mo->head, mo->eps_h, mo->head.xu, nu, 3, mo->H, nh);
    for (size_t a = 0; a < nu; ++a) {
        const double *x = mo->head.xu + 3 * a;
        /* K_h: rigid velocity U + thetadot_1 e3 x (x - X0) at collocation point a (X0 = 0). */
        COL(mo->GK, nh, 3 * a + 0, 0) = 1.0;
        COL(mo->GK, nh, 3 * a + 1, 1) = 1.0;
        COL(mo->GK, nh, 3 * a + 0, 2) = -x[1];
        COL(mo->GK, nh, 3 * a + 1, 2) = x[0];
    }
    /* Total force sum_n c_n g_n and z-moment sum_n lever_n x g_n over all force points, each
     * through its unknown block (an image carries the same in-plane components). */
    for (size_t p = 0; p < nf; ++p) {
        const size_t b = mo->head.col[p];
        COL(mo->crow, 3, 0, 3 * b + 0) += mo->head.count[p];
        COL(mo->crow, 3, 1, 3 * b + 1) += mo->head.count[p];
        COL(mo->crow, 3, 2, 3 * b + 0) -= mo->head.lever[2 * p + 1];
        COL(mo->crow, 3, 2, 3 * b + 1) += mo->head.lever[2 * p];
    }
    rc = arch_head_geom_plane(&mo->head);
    if (rc != ARCH_OK)
        return rc;
    rc = arch_lu_factor(mo->H, nh, nh, mo->Hpiv, err);
    if (rc != ARCH_OK) {
        if (err)
            snprintf(err->field, sizeof err->field, "numerics.head_nf");
        return rc;
    }
    arch_lu_apply(mo->H, nh, nh, mo->Hpiv, mo->GK, 3, nh);
    arch_gemm(0, 0, 3, 3, nh, 1.0, mo->crow, 3, mo->GK, nh, 0.0, mo->CG, 3);
    /* S_hh^{-1} explicitly (its LU applied to the identity), in place of the LU. */
    double *Hinv = zalloc(nh * nh, &ok);
    const size_t ls = 3 + 2 * mo->Q;
    mo->SH = zalloc(ls * nh, &ok);
    if (!ok) {
        free(Hinv);
        return ARCH_ENOMEM;
    }
    for (size_t i = 0; i < nh; ++i)
        COL(Hinv, nh, i, i) = 1.0;
    arch_lu_apply(mo->H, nh, nh, mo->Hpiv, Hinv, nh, nh);
    free(mo->H);
    mo->H = Hinv;
    /* the constant rows of SH: -C S_hh^{-1} */
    arch_gemm(0, 0, 3, nh, nh, -1.0, mo->crow, 3, mo->H, nh, 0.0, mo->SH, ls);
    return ARCH_OK;
}

arch_status arch_model_init(arch_model *mo, const arch_scene *sc, arch_cost *cost, arch_error *err)
{
    memset(mo, 0, sizeof *mo);
    mo->cost = cost;
    mo->err = err;
    const size_t Q = sc->numerics.Q;
    mo->Q = Q;
    mo->P = arch_scene_n_m(sc);
    mo->J_ell = arch_scene_j_ell(sc);
    mo->nz = 2 + Q + mo->P;
    mo->n = 3 * Q + 2;
    mo->ds = 1.0 / (double)Q;
    mo->S4 = pow(sc->params.S, 4.0);
    mo->M = sc->effects.active == ARCH_ACTIVE_PASSIVE ? 0.0 : sc->params.M;
    mo->kappa_c = sc->params.kappa_c;
    mo->eps_f = sc->numerics.eps_flag;
    mo->eps_h = sc->numerics.eps_head;
    mo->active = sc->effects.active;
    mo->kappa_c_neg = sc->effects.active == ARCH_ACTIVE_ARCH_ASYMMETRIC ? sc->params.kappa_c_neg
                                                                         : sc->params.kappa_c;
    mo->has_head = sc->effects.head == ARCH_HEAD_ELLIPSOID;
    mo->local = sc->effects.hydrodynamics == ARCH_HYDRO_LOCAL;
    mo->clamped = sc->effects.anchor == ARCH_ANCHOR_CLAMPED;
    {
        /* Gray-Hancock coefficients with ln(2q/a), a = eps_flag (docs/effects.md). */
        const double L = log(2.0 * sc->numerics.rft_q / sc->numerics.eps_flag);
        mo->xi_perp = 4.0 * ARCH_PI / (L + 0.5);
        mo->xi_par = 2.0 * ARCH_PI / (L - 0.5);
    }
    mo->diag.min_dist_flag = mo->diag.min_dist_head = INFINITY;
    if (mo->clamped) /* the clamp's reaction balances the swimmer: no balance to report */
        mo->diag.max_force_imbalance = mo->diag.max_moment_imbalance =
            mo->diag.acc_force_imbalance = mo->diag.acc_moment_imbalance = NAN;

    int ok = arch_repulsion_init(mo, sc) == ARCH_OK;
    const size_t n = mo->n, P = mo->P;
    mo->E = zalloc(Q + 1, &ok);
    mo->wI = zalloc((Q - 1) * (P ? P : 1), &ok);
    mo->jx = zalloc(Q + 1, &ok);
    mo->jy = zalloc(Q + 1, &ok);
    mo->mx = zalloc(Q, &ok);
    mo->my = zalloc(Q, &ok);
    mo->alpha = zalloc(Q, &ok);
    mo->ca = zalloc(Q, &ok);
    mo->sa = zalloc(Q, &ok);
    mo->xmid3 = zalloc(3 * Q, &ok);
    mo->A = zalloc(n * n, &ok);
    mo->u = zalloc(n, &ok);
    mo->frep = zalloc(2 * Q, &ok);
    mo->brep = zalloc(Q, &ok);
    mo->brep2 = zalloc(Q, &ok);
    mo->Bj = zalloc(n * (Q + P), &ok);
    mo->zfact = zalloc(mo->nz, &ok);
    mo->work = zalloc(4 * n, &ok);
    mo->piv = malloc(n * sizeof(int));
    mo->iwork = malloc(n * sizeof(int));
    if (!ok || !mo->piv || !mo->iwork)
        goto nomem;

    for (size_t j = 1; j <= Q + 1; ++j)
        mo->E[j - 1] = arch_stiffness_at(sc, (double)(j - 1) * mo->ds);
    /* Trapezoid weights of I_j = int_{s_j}^{s_Jell} m ds over the nodes j..J_ell (model.md 2.6);
     * node p of the state sits at joint p + 2. */
    for (size_t j = 2; j <= Q; ++j) {
        if (j >= mo->J_ell || P == 0)
            continue;
        for (size_t i = j; i <= mo->J_ell; ++i) {
            const double w = (i == j || i == mo->J_ell) ? 0.5 * mo->ds : mo->ds;
            COL(mo->wI, Q - 1, j - 2, i - 2) = w;
        }
    }
    if (mo->has_head && mo->local) {
        /* Only the point set (repulsion, contact) and the exact resistance are needed. */
        const double axes[3] = {sc->params.head_a1, sc->params.head_a2, sc->params.head_a3};
        const double centre[3] = {-sc->params.head_a1, 0.0, 0.0};
        if (arch_head_geom_build(&mo->head, sc->numerics.head_nf, sc->numerics.head_nq, axes,
                                 centre) != ARCH_OK)
            goto nomem;
        double Rt[3], Rr[3];
        arch_ellipsoid_resistance(axes, Rt, Rr);
        mo->head_R[0] = Rt[0];
        mo->head_R[1] = Rt[1];
        mo->head_R[2] = Rr[2];
        mo->head_centre[0] = centre[0];
        mo->head_reach = fmax(axes[0], fmax(axes[1], axes[2]));
        mo->head_a1 = axes[0];
        mo->head_a2 = axes[1];
        arch_repulsion_head_weights(mo, sc);
    } else if (mo->has_head) {
        arch_status rc = build_head(mo, sc, err);
        if (rc != ARCH_OK) {
            arch_model_fini(mo);
            return rc;
        }
        const size_t nh = mo->nh;
        mo->Dhf = zalloc(nh * 2 * Q, &ok);
        mo->Sfh = zalloc(2 * Q * nh, &ok);
        mo->SG = zalloc(2 * Q * 3, &ok);
        mo->gvec = zalloc(nh, &ok);
        mo->hacc = zalloc(5 * Q, &ok);
        if (!ok)
            goto nomem;
    }
    return ARCH_OK;
nomem:
    arch_model_fini(mo);
    if (err) {
        err->code = ARCH_ENOMEM;
        snprintf(err->message, sizeof err->message, "cannot allocate the model workspaces (Q = %zu)", Q);
    }
    return ARCH_ENOMEM;
}

/* Body-frame geometry from the state: angles alpha_k = theta_k - theta_1, joints, midpoints. */
static void geometry(arch_model *mo, const double *z)
{
    const size_t Q = mo->Q;
    const double ds = mo->ds, th1 = z[2];
    mo->jx[0] = mo->jy[0] = 0.0;
    for (size_t k = 0; k < Q; ++k) {
        const double a = z[2 + k] - th1, c = cos(a), s = sin(a);
        mo->alpha[k] = a;
        mo->ca[k] = c;
        mo->sa[k] = s;
        mo->mx[k] = mo->jx[k] + 0.5 * ds * c;
        mo->my[k] = mo->jy[k] + 0.5 * ds * s;
        mo->jx[k + 1] = mo->jx[k] + ds * c;
        mo->jy[k + 1] = mo->jy[k] + ds * s;
        mo->xmid3[3 * k] = mo->mx[k];
        mo->xmid3[3 * k + 1] = mo->my[k];
        mo->xmid3[3 * k + 2] = 0.0;
    }
}

/* Local hydrodynamics (effects.hydrodynamics = local): resistive-force theory for the segments,
 * (R4) Xdot^m_k = (t t / xi_par + n n / xi_perp) f_k, and the ellipsoid's exact resistance for
 * the head at its centre c = -a1 e1, entering only the total force and moment (R2, R3):
 *     F_h = diag(R_t1, R_t2) (U + thetadot_1 e3 x c),  M_h = R_r3 thetadot_1 + (c x F_h)_z. */
static void assemble_local(arch_model *mo)
{
    const size_t Q = mo->Q, n = mo->n;
    const size_t cU = 0, cT = 2, cF = Q + 2, r2 = Q - 1, r3 = Q + 1, r4 = Q + 2;
    double *A = mo->A;
    const double ip = 1.0 / mo->xi_par, in = 1.0 / mo->xi_perp;
    for (size_t k = 0; k < Q; ++k) {
        const double c = cos(mo->alpha[k]), s = sin(mo->alpha[k]);
        const size_t rx = r4 + 2 * k;
        COL(A, n, rx, cF + 2 * k) -= ip * c * c + in * s * s;
        COL(A, n, rx, cF + 2 * k + 1) -= (ip - in) * c * s;
        COL(A, n, rx + 1, cF + 2 * k) -= (ip - in) * c * s;
        COL(A, n, rx + 1, cF + 2 * k + 1) -= ip * s * s + in * c * c;
    }
    if (!mo->has_head)
        return;
    const double a1 = mo->head_a1, Rt1 = mo->head_R[0], Rt2 = mo->head_R[1], Rr3 = mo->head_R[2];
    COL(A, n, r2, cU) += Rt1;
    COL(A, n, r2 + 1, cU + 1) += Rt2;
    COL(A, n, r2 + 1, cT) += -a1 * Rt2;
    COL(A, n, r3, cU + 1) += -a1 * Rt2;
    COL(A, n, r3, cT) += Rr3 + a1 * a1 * Rt2;
}

/* effects.anchor = clamped: the head is held, so U = 0 and thetadot_1 = 0 replace the total
 * force and moment balances (the clamp supplies the reaction). */
static void apply_anchor(arch_model *mo)
{
    if (!mo->clamped)
        return;
    const size_t Q = mo->Q, n = mo->n, r2 = Q - 1;
    for (size_t r = r2; r < r2 + 3; ++r)
        for (size_t c = 0; c < n; ++c)
            COL(mo->A, n, r, c) = 0.0;
    COL(mo->A, n, r2, 0) = 1.0;
    COL(mo->A, n, r2 + 1, 1) = 1.0;
    COL(mo->A, n, r2 + 2, 2) = 1.0;
}

/* Assemble the reduced matrix A at the current geometry (geometry() already called). */
static void assemble(arch_model *mo)
{
    mo->t_mark = now_seconds();
    const size_t Q = mo->Q, n = mo->n, nh = mo->nh;
    const double ds = mo->ds, h = 0.5 * ds;
    double *A = mo->A;
    memset(A, 0, n * n * sizeof(double));
    const size_t cU = 0, cT = 2, cF = Q + 2;       /* column offsets */
    const size_t r2 = Q - 1, r3 = Q + 1, r4 = Q + 2; /* row offsets */

    /* (R1) moment about joint j of the hydrodynamic force on segments k >= j. */
    for (size_t j = 2; j <= Q; ++j) {
        const double xj = mo->jx[j - 1], yj = mo->jy[j - 1];
        for (size_t k = j - 1; k < Q; ++k) {
            COL(A, n, j - 2, cF + 2 * k) = -ds * (mo->my[k] - yj);
            COL(A, n, j - 2, cF + 2 * k + 1) = ds * (mo->mx[k] - xj);
        }
    }
    /* (R2), (R3): flagellum part of the total force and z-moment about X0 (= origin). */
    for (size_t k = 0; k < Q; ++k) {
        COL(A, n, r2, cF + 2 * k) = ds;
        COL(A, n, r2 + 1, cF + 2 * k + 1) = ds;
        COL(A, n, r3, cF + 2 * k) = -ds * mo->my[k];
        COL(A, n, r3, cF + 2 * k + 1) = ds * mo->mx[k];
    }
    /* (R4) kinematics: Xdot^m_k = U + sum_{i<k} ds thetadot_i n_i + (ds/2) thetadot_k n_k. */
    for (size_t k = 0; k < Q; ++k) {
        const size_t rx = r4 + 2 * k, ry = rx + 1;
        COL(A, n, rx, cU) = 1.0;
        COL(A, n, ry, cU + 1) = 1.0;
        for (size_t i = 0; i <= k; ++i) {
            const double w = i < k ? ds : h;
            COL(A, n, rx, cT + i) = -w * mo->sa[i];
            COL(A, n, ry, cT + i) = w * mo->ca[i];
        }
    }
    const double t_kin = now_seconds();
    if (mo->cost)
        mo->cost->wall_elastic += t_kin - mo->t_mark;
    if (mo->local) {
        assemble_local(mo);
        if (mo->cost)
            mo->cost->wall_flagellum_hydro += now_seconds() - t_kin;
        apply_anchor(mo);
        return;
    }
    /* (R4) minus the flagellum's own flow: analytic segment integrals at the midpoints. */
    for (size_t l = 0; l < Q; ++l)
        arch_segment_plane_sub(mo->mx[l], mo->my[l], mo->ca[l], mo->sa[l], h, mo->eps_f, mo->mx,
                               mo->my, Q, &COL(A, n, r4, cF + 2 * l), &COL(A, n, r4, cF + 2 * l + 1));
    const double t_ff = now_seconds();
    if (mo->cost)
        mo->cost->wall_flagellum_hydro += t_ff - t_kin;
    if (!mo->has_head) {
        apply_anchor(mo);
        return;
    }

    /* Head: D_hf (flagellum segments seen at the head collocation points). */
    const size_t nu = mo->head.nu_f;
    for (size_t l = 0; l < Q; ++l)
        arch_segment_cols(mo->mx[l], mo->my[l], mo->ca[l], mo->sa[l], h, mo->eps_f, mo->head.xu, nu,
                          &COL(mo->Dhf, nh, 0, 2 * l), &COL(mo->Dhf, nh, 0, 2 * l + 1));
    /* S_fh: head strengths seen at the midpoints (in-plane rows); SH = [-C; S_fh] S_hh^{-1}. */
    arch_nearest_plane(&mo->head, mo->eps_h, mo->mx, mo->my, Q, mo->Sfh, 2 * Q, mo->hacc);
    arch_gemm(0, 0, 2 * Q, 3, nh, 1.0, mo->Sfh, 2 * Q, mo->GK, nh, 0.0, mo->SG, 2 * Q);
    const size_t ls = 3 + 2 * Q;
    arch_gemm(0, 0, 2 * Q, nh, nh, 1.0, mo->Sfh, 2 * Q, mo->H, nh, 0.0, mo->SH + 3, ls);
    /* (R2), (R3): + C g = ... - (C W) f; (R4): - S_fh g = ... + (S_fh W) f: rows r2.. of A. */
    arch_gemm(0, 0, ls, 2 * Q, nh, 1.0, mo->SH, ls, mo->Dhf, nh, 1.0, &COL(A, n, r2, cF), n);
    /* (R4): - SG [U, thetadot_1]. */
    for (size_t r = 0; r < 2 * Q; ++r) {
        COL(A, n, r4 + r, cU) -= COL(mo->SG, 2 * Q, r, 0);
        COL(A, n, r4 + r, cU + 1) -= COL(mo->SG, 2 * Q, r, 1);
        COL(A, n, r4 + r, cT) -= COL(mo->SG, 2 * Q, r, 2);
    }
    /* (R2), (R3): + crow g = + CG [U, thetadot_1] - ... */
    for (size_t i = 0; i < 3; ++i) {
        const size_t r = i < 2 ? r2 + i : r3;
        COL(A, n, r, cU) += COL(mo->CG, 3, i, 0);
        COL(A, n, r, cU + 1) += COL(mo->CG, 3, i, 1);
        COL(A, n, r, cT) += COL(mo->CG, 3, i, 2);
    }
    if (mo->cost)
        mo->cost->wall_head_hydro += now_seconds() - t_ff;
    apply_anchor(mo);
}

/* Geometry, assembly and LU of A at z; cached on z. Returns 0 or >0 if singular. */
static int factor_at(arch_model *mo, const double *z)
{
    if (mo->fact_valid && memcmp(mo->zfact, z, mo->nz * sizeof(double)) == 0)
        return 0;
    const double t0 = now_seconds();
    geometry(mo, z);
    assemble(mo);
    const double t1 = now_seconds();
    arch_error tmp;
    arch_error_clear(&tmp);
    arch_status rc = arch_lu_factor(mo->A, mo->n, mo->n, mo->piv, &tmp);
    const double t2 = now_seconds();
    if (mo->cost) {
        mo->cost->wall_assembly += t1 - t0;
        mo->cost->wall_solve += t2 - t1;
        mo->cost->factorizations++;
    }
    mo->fact_valid = 0;
    if (rc != ARCH_OK) {
        if (mo->err) {
            *mo->err = tmp;
        }
        return 1;
    }
    memcpy(mo->zfact, z, mo->nz * sizeof(double));
    mo->fact_valid = 1;
    return 0;
}

/* The 1-norm of A is needed only here, so it is not computed at every factorisation: the
 * system at the factorised state is assembled again, measured and factorised again (the same
 * operations on the same state, so the same LU). */
double arch_model_rcond(arch_model *mo)
{
    if (!mo->fact_valid)
        return NAN;
    geometry(mo, mo->zfact);
    assemble(mo);
    const double anorm = arch_norm1(mo->A, mo->n, mo->n, mo->n);
    mo->diag.anorm = anorm;
    if (arch_lu_factor(mo->A, mo->n, mo->n, mo->piv, NULL) != ARCH_OK) {
        mo->fact_valid = 0;
        return 0.0;
    }
    return arch_lu_rcond(mo->A, mo->n, mo->n, anorm, mo->work, mo->iwork);
}

/* b (rows R1) into u: (-E_j kappa_j + M I_j)/S^4 + repulsion moments. */
static void fill_b(arch_model *mo, const double *z, const double *brep)
{
    const size_t Q = mo->Q, n = mo->n, P = mo->P;
    const double ds = mo->ds;
    memset(mo->u, 0, n * sizeof(double));
    const double *m = z + 2 + Q;
    for (size_t j = 2; j <= Q; ++j) {
        const double kap = (z[2 + j - 1] - z[2 + j - 2]) / ds;
        double I = 0.0;
        if (P && j < mo->J_ell)
            for (size_t i = j; i <= mo->J_ell; ++i)
                I += COL(mo->wI, Q - 1, j - 2, i - 2) * m[i - 2];
        mo->u[j - 2] = (-mo->E[j - 1] * kap + mo->M * I) / mo->S4 + (brep ? brep[j - 2] : 0.0);
    }
}

/* Track force/moment balance of the solved system: the hydrodynamic total must vanish. */
static void balance_diag(arch_model *mo)
{
    const size_t Q = mo->Q, nh = mo->nh;
    const double ds = mo->ds;
    const double *f = mo->u + Q + 2;
    double Fx = 0.0, Fy = 0.0, Mz = 0.0;
    for (size_t k = 0; k < Q; ++k) {
        Fx += ds * f[2 * k];
        Fy += ds * f[2 * k + 1];
        Mz += ds * (mo->mx[k] * f[2 * k + 1] - mo->my[k] * f[2 * k]);
    }
    if (mo->clamped)
        return;
    if (mo->has_head && mo->local) {
        const double Fhx = mo->head_R[0] * mo->u[0];
        const double Fhy = mo->head_R[1] * (mo->u[1] - mo->head_a1 * mo->u[2]);
        Fx += Fhx;
        Fy += Fhy;
        Mz += mo->head_R[2] * mo->u[2] - mo->head_a1 * Fhy;
    } else if (mo->has_head) {
        /* C g = CG [U, thetadot_1] - C S_hh^{-1} D_hf f, the last through SH's first rows. */
        const double u3[3] = {mo->u[0], mo->u[1], mo->u[2]};
        arch_gemm(0, 0, nh, 1, 2 * Q, 1.0, mo->Dhf, nh, f, 2 * Q, 0.0, mo->gvec, nh);
        double hc[3];
        arch_gemm(0, 0, 3, 1, 3, 1.0, mo->CG, 3, u3, 3, 0.0, hc, 3);
        arch_gemm(0, 0, 3, 1, nh, 1.0, mo->SH, 3 + 2 * Q, mo->gvec, nh, 1.0, hc, 3);
        Fx += hc[0];
        Fy += hc[1];
        Mz += hc[2];
    }
    const double Fm = hypot(Fx, Fy), Mm = fabs(Mz);
    mo->diag.last_force_imbalance = Fm;
    mo->diag.last_moment_imbalance = Mm;
    if (Fm > mo->diag.max_force_imbalance)
        mo->diag.max_force_imbalance = Fm;
    if (Mm > mo->diag.max_moment_imbalance)
        mo->diag.max_moment_imbalance = Mm;
}

static int all_finite(const double *v, size_t n)
{
    for (size_t i = 0; i < n; ++i)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

int arch_model_rhs(arch_model *mo, const double *z, double *zdot)
{
    const size_t Q = mo->Q, P = mo->P;
    if (mo->cost)
        mo->cost->rhs_evals++;
    if (!all_finite(z, mo->nz)) {
        mo->diag.last_fail = ARCH_ENONFINITE;
        return 1;
    }
    if (factor_at(mo, z) != 0) {
        mo->diag.last_fail = ARCH_ESINGULAR;
        return 1;
    }
    const double t0 = now_seconds();
    int contact = 0;
    if (mo->repulsion != ARCH_REPULSION_OFF)
        contact = arch_repulsion_moments(mo, mo->brep);
    mo->diag.contact = contact;
    const double tr = now_seconds();
    fill_b(mo, z, contact ? mo->brep : NULL);
    const double t1 = now_seconds();
    if (mo->cost) {
        mo->cost->wall_repulsion += tr - t0;
        mo->cost->wall_active += t1 - tr;
    }
    arch_lu_apply(mo->A, mo->n, mo->n, mo->piv, mo->u, 1, mo->n);
    const double t2 = now_seconds();
    if (mo->cost) {
        mo->cost->wall_assembly += t1 - t0;
        mo->cost->wall_solve += t2 - t1;
        mo->cost->lin_solves++;
    }
    balance_diag(mo);
    /* Rates: Xdot0 = R(theta_1) U_body; thetadot; the ARCH law at the m nodes. */
    const double c = cos(z[2]), s = sin(z[2]);
    zdot[0] = c * mo->u[0] - s * mo->u[1];
    zdot[1] = s * mo->u[0] + c * mo->u[1];
    for (size_t k = 0; k < Q; ++k)
        zdot[2 + k] = mo->u[2 + k];
    const int switching = mo->active == ARCH_ACTIVE_ARCH || mo->active == ARCH_ACTIVE_ARCH_ASYMMETRIC;
    for (size_t p = 0; p < P; ++p) {
        const size_t j = p + 2; /* joint */
        if (!switching) {
            zdot[2 + Q + p] = 0.0;
            continue;
        }
        const double m = z[2 + Q + p];
        const double kap = j <= Q ? (z[2 + j - 1] - z[2 + j - 2]) / mo->ds : 0.0;
        zdot[2 + Q + p] = arch_law_rate(m, kap, m < 0.0 ? mo->kappa_c_neg : mo->kappa_c);
    }
    if (!all_finite(zdot, mo->nz)) {
        mo->diag.last_fail = ARCH_ENONFINITE;
        return 1;
    }
    return 0;
}

int arch_model_jac(arch_model *mo, const double *z, double *J, size_t ldj)
{
    const size_t Q = mo->Q, P = mo->P, n = mo->n, nz = mo->nz;
    if (mo->cost)
        mo->cost->jac_evals++;
    if (factor_at(mo, z) != 0) {
        mo->diag.last_fail = ARCH_ESINGULAR;
        return 1;
    }
    const double t0 = now_seconds();
    const double ds = mo->ds, S4 = mo->S4;
    const size_t nc = Q + P;
    double *B = mo->Bj;
    memset(B, 0, n * nc * sizeof(double));
    /* d b_j / d theta: the elastic bidiagonal; d b_j / d m: M wI / S^4. */
    for (size_t j = 2; j <= Q; ++j) {
        const double e = mo->E[j - 1] / (ds * S4);
        COL(B, n, j - 2, j - 1) = -e; /* theta_j, column index j-1 (theta_1 is column 0) */
        COL(B, n, j - 2, j - 2) = e;  /* theta_{j-1} */
        for (size_t p = 0; p < P; ++p)
            COL(B, n, j - 2, Q + p) = mo->M * COL(mo->wI, Q - 1, j - 2, p) / S4;
    }
    /* Repulsion moments: analytic with the quadrature (repulsion.c), else by differences in each
     * theta_i when contact is active (model.md 0 D5). */
    if (mo->repulsion != ARCH_REPULSION_OFF && mo->rep_quad) {
        geometry(mo, z);
        arch_rep_quadrature(mo, mo->brep, B, n);
    } else if (mo->repulsion != ARCH_REPULSION_OFF) {
        geometry(mo, z);
        if (arch_repulsion_moments(mo, mo->brep)) {
            double *zp = mo->work; /* 4n >= nz scratch */
            memcpy(zp, z, nz * sizeof(double));
            for (size_t i = 0; i < Q; ++i) {
                const double hstep = 1e-7 * fmax(1.0, fabs(z[2 + i]));
                zp[2 + i] = z[2 + i] + hstep;
                geometry(mo, zp);
                arch_repulsion_moments(mo, mo->brep2);
                for (size_t j = 0; j + 1 < Q; ++j)
                    COL(B, n, j, i) += (mo->brep2[j] - mo->brep[j]) / hstep;
                zp[2 + i] = z[2 + i];
            }
        }
        geometry(mo, z); /* restore the factorised geometry's workspaces */
    }
    const double t1 = now_seconds();
    arch_lu_apply(mo->A, n, n, mo->piv, B, nc, n);
    const double t2 = now_seconds();
    if (mo->cost) {
        mo->cost->wall_jacobian += t1 - t0;
        mo->cost->wall_solve += t2 - t1;
        mo->cost->lin_solves += (long)nc;
    }
    /* U_body at z for the rotation term of Xdot0. */
    fill_b(mo, z, NULL);
    if (mo->repulsion != ARCH_REPULSION_OFF && arch_repulsion_moments(mo, mo->brep))
        fill_b(mo, z, mo->brep);
    arch_lu_apply(mo->A, n, n, mo->piv, mo->u, 1, n);
    const double c = cos(z[2]), s = sin(z[2]);
    for (size_t col = 0; col < nz; ++col)
        memset(J + col * ldj, 0, nz * sizeof(double));
    for (size_t i = 0; i < nc; ++i) {
        const size_t zc = 2 + i; /* theta_1..Q then m nodes */
        const double ux = COL(B, n, 0, i), uy = COL(B, n, 1, i);
        COL(J, ldj, 0, zc) = c * ux - s * uy;
        COL(J, ldj, 1, zc) = s * ux + c * uy;
        for (size_t k = 0; k < Q; ++k)
            COL(J, ldj, 2 + k, zc) = COL(B, n, 2 + k, i);
    }
    /* d(R(theta_1) U)/d theta_1 */
    COL(J, ldj, 0, 2) += -s * mo->u[0] - c * mo->u[1];
    COL(J, ldj, 1, 2) += c * mo->u[0] - s * mo->u[1];
    if (mo->active == ARCH_ACTIVE_ARCH || mo->active == ARCH_ACTIVE_ARCH_ASYMMETRIC) {
        for (size_t p = 0; p < P; ++p) {
            const size_t j = p + 2;
            const double m = z[2 + Q + p];
            const double kap = j <= Q ? (z[2 + j - 1] - z[2 + j - 2]) / ds : 0.0;
            const double kc = m < 0.0 ? mo->kappa_c_neg : mo->kappa_c;
            COL(J, ldj, 2 + Q + p, 2 + Q + p) = (kc - sgn(m) * kap) > 0.0 ? -1.0 : 0.0;
        }
    }
    return 0;
}

/* The square of a running minimum distance d, enlarged by a relative 1e-9: a candidate whose
 * computed squared distance exceeds it has a distance (hypot or sqrt, within an ulp; the square
 * within a few) certainly above d, so fmin would keep d and the candidate can be skipped without
 * its square root. Infinite d (nothing seen yet) skips nothing; NaN squares are never skipped. */
static double skip_above(double d)
{
    return d * d * (1.0 + 1e-9);
}

/* A running minimum distance d plus a reach r (a half-segment, the head's extent), squared and
 * enlarged by 1e-9 relative: a midpoint farther than that from a segment's midpoint or the
 * head's centre is farther than d from every point of it, by a margin far above rounding. */
static double skip_beyond(double d, double r)
{
    const double b = (d + r) * (1.0 + 1e-9);
    return b * b;
}

void arch_model_track_distances(arch_model *mo, const double *z, const double *x, const double *y)
{
    const size_t Q = mo->Q, ex = mo->rep_excl;
    const double ds = mo->ds;
    double *mxs = mo->work, *mys = mo->work + Q; /* the lab-frame midpoints (4n >= 2Q scratch) */
    for (size_t k = 0; k < Q; ++k) {
        mxs[k] = 0.5 * (x[k] + x[k + 1]);
        mys[k] = 0.5 * (y[k] + y[k + 1]);
    }
    double dmin = mo->diag.min_dist_flag, lim = skip_above(dmin), far = skip_beyond(dmin, 0.5 * ds);
    for (size_t k = 0; k < Q; ++k) {
        const double mx = mxs[k], my = mys[k];
        for (size_t l = 0; l < Q; ++l) {
            if ((k > l ? k - l : l - k) < ex)
                continue;
            const double gx = mx - mxs[l], gy = my - mys[l];
            if (gx * gx + gy * gy > far)
                continue;
            const double tx = x[l + 1] - x[l], ty = y[l + 1] - y[l];
            double p = ((mx - x[l]) * tx + (my - y[l]) * ty) / (ds * ds);
            p = p < 0.0 ? 0.0 : (p > 1.0 ? 1.0 : p);
            const double dx = mx - (x[l] + p * tx), dy = my - (y[l] + p * ty);
            if (dx * dx + dy * dy > lim)
                continue;
            dmin = fmin(dmin, hypot(dx, dy));
            lim = skip_above(dmin);
            far = skip_beyond(dmin, 0.5 * ds);
        }
    }
    mo->diag.min_dist_flag = dmin;
    if (!mo->has_head)
        return;
    const double c = cos(z[2]), s = sin(z[2]);
    double hmin = mo->diag.min_dist_head;
    lim = skip_above(hmin);
    far = skip_beyond(hmin, mo->head_reach);
    for (size_t k = ex; k < Q; ++k) {
        const double mx = mxs[k] - x[0], my = mys[k] - y[0];
        const double bx = c * mx + s * my, by = -s * mx + c * my; /* body frame */
        /* the head's points lie within head_reach of its centre */
        const double gx = bx - mo->head_centre[0], gy = by - mo->head_centre[1];
        if (gx * gx + gy * gy > far)
            continue;
        for (size_t q = 0; q < mo->head.nq; ++q) {
            const double *Y = mo->head.yq + 3 * q;
            const double dx = bx - Y[0], dy = by - Y[1], d2 = dx * dx + dy * dy + Y[2] * Y[2];
            if (d2 > lim)
                continue;
            hmin = fmin(hmin, sqrt(d2));
            lim = skip_above(hmin);
            far = skip_beyond(hmin, mo->head_reach);
        }
    }
    mo->diag.min_dist_head = hmin;
}

/* Orientation of c relative to the directed line a -> b: > 0 left, < 0 right. */
static double orient(double ax, double ay, double bx, double by, double cx, double cy)
{
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}

int arch_model_contact(const arch_model *mo, const double *z, const double *x, const double *y,
                       char *msg, size_t len)
{
    const size_t Q = mo->Q;
    for (size_t i = 0; i < Q; ++i) {
        for (size_t j = i + 2; j < Q; ++j) {
            /* segments i: (x_i, x_{i+1}) and j: (x_j, x_{j+1}) cross properly */
            const double o1 = orient(x[i], y[i], x[i + 1], y[i + 1], x[j], y[j]);
            const double o2 = orient(x[i], y[i], x[i + 1], y[i + 1], x[j + 1], y[j + 1]);
            const double o3 = orient(x[j], y[j], x[j + 1], y[j + 1], x[i], y[i]);
            const double o4 = orient(x[j], y[j], x[j + 1], y[j + 1], x[i + 1], y[i + 1]);
            if (o1 * o2 < 0.0 && o3 * o4 < 0.0) {
                snprintf(msg, len, "flagellum segments %zu and %zu cross (s = %.3f and %.3f)", i + 1,
                         j + 1, ((double)i + 0.5) / (double)Q, ((double)j + 0.5) / (double)Q);
                return 1;
            }
        }
    }
    if (mo->has_head) {
        const double c = cos(z[2]), s = sin(z[2]);
        /* segments beyond the window against the head's outline: the point of each segment
         * nearest the centre in coordinates scaled by the semi-axes, inside the unit circle */
        for (size_t k = mo->rep_excl; k < Q; ++k) {
            double p[2][2];
            for (int e = 0; e < 2; ++e) {
                const double dx = x[k + (size_t)e] - x[0], dy = y[k + (size_t)e] - y[0];
                p[e][0] = (c * dx + s * dy + mo->head_a1) / mo->head_a1;
                p[e][1] = (-s * dx + c * dy) / mo->head_a2;
            }
            const double ddx = p[1][0] - p[0][0], ddy = p[1][1] - p[0][1];
            double t = -(p[0][0] * ddx + p[0][1] * ddy) / (ddx * ddx + ddy * ddy);
            t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
            const double u = p[0][0] + t * ddx, v = p[0][1] + t * ddy;
            if (u * u + v * v < 1.0) {
                snprintf(msg, len, "the flagellum enters the head at s = %.3f",
                         ((double)k + t) / (double)Q);
                return 1;
            }
        }
    }
    return 0;
}

void arch_model_positions(const arch_model *mo, const double *z, double *x, double *y)
{
    x[0] = z[0];
    y[0] = z[1];
    for (size_t k = 0; k < mo->Q; ++k) {
        x[k + 1] = x[k] + mo->ds * cos(z[2 + k]);
        y[k + 1] = y[k] + mo->ds * sin(z[2 + k]);
    }
}

/* Arclength of y = a x^2 from 0 to x. */
static double parabola_arclength(double a, double x)
{
    const double u = 2.0 * a * x;
    return 0.5 * x * sqrt(1.0 + u * u) + asinh(u) / (4.0 * a);
}

/* x with S(x) = target, by Newton from x0 (S' = sqrt(1 + 4 a^2 x^2) >= 1: safe). */
static double parabola_invert(double a, double target, double x0)
{
    double x = x0;
    for (int it = 0; it < 100; ++it) {
        const double f = parabola_arclength(a, x) - target;
        const double fp = sqrt(1.0 + 4.0 * a * a * x * x);
        const double dx = f / fp;
        x -= dx;
        if (fabs(dx) < 1e-15 * (1.0 + fabs(x)))
            break;
    }
    return x;
}

arch_status arch_model_initial_state(const arch_model *mo, const arch_scene *sc, double *z0,
                                     arch_error *err)
{
    const size_t Q = mo->Q;
    const double a = sc->run.parabola_a;
    memset(z0, 0, mo->nz * sizeof(double));
    if (sc->run.initial == ARCH_INITIAL_USER) {
        z0[0] = sc->initial.x0[0];
        z0[1] = sc->initial.x0[1];
        memcpy(z0 + 2, sc->initial.theta, Q * sizeof(double));
    } else {
        /* model.md 0 D9: nodes at equal arclength on y = a x^2, x in [x_lo, x_hi]. */
        double xlo, Lp, scale;
        if (sc->run.initial == ARCH_INITIAL_PARABOLA) {
            xlo = -1.0;
            Lp = parabola_arclength(a, 1.0) - parabola_arclength(a, -1.0);
            scale = 1.0 / Lp;
        } else { /* unit-arclength section centred on the vertex */
            xlo = parabola_invert(a, -0.5, -0.5);
            Lp = 1.0;
            scale = 1.0;
        }
        const double Slo = parabola_arclength(a, xlo);
        double xp = xlo, yp = a * xlo * xlo;
        z0[0] = xp * scale;
        z0[1] = yp * scale;
        for (size_t i = 1; i <= Q; ++i) {
            const double guess = xlo + (double)i * (-2.0 * xlo) / (double)Q;
            const double xi = parabola_invert(a, Slo + (double)i * Lp / (double)Q, guess);
            const double yi = a * xi * xi;
            z0[2 + i - 1] = atan2(yi - yp, xi - xp);
            xp = xi;
            yp = yi;
        }
    }
    for (size_t p = 0; p < mo->P; ++p)
        z0[2 + Q + p] = sc->initial.m ? sc->initial.m[p] : sc->run.m0;
    for (size_t i = 0; i < mo->nz; ++i) {
        if (!isfinite(z0[i])) {
            if (err) {
                err->code = ARCH_ENONFINITE;
                snprintf(err->field, sizeof err->field, "run.initial");
                snprintf(err->message, sizeof err->message, "initial state component %zu is not finite", i);
            }
            return ARCH_ENONFINITE;
        }
    }
    return ARCH_OK;
}
