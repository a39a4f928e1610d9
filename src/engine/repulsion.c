/*
 * repulsion.c — the repulsion of model.md 5: the flagellum against itself and against the head,
 * as moments about the joints 2..Q that enter the right-hand side of the moment rows (§0 D4),
 * and their derivative in theta for the structured Jacobian (§0 D5).
 *
 * DESIGN. params.rep_distance = quadrature (the default) integrates the paper's integrals
 *     F(s) = int_{|s'-s|>delta} phi(d) d^ ds' + rho_H int_dH phi(D) D^ dY,
 *     phi(r) = A e^{-Br}/(1 - e^{-Br}) - phi(c) - (r - c) phi'(c)  (r < c = cut-off, else 0),
 * so that the discrete force converges to them as Q grows. The shift makes phi and phi' vanish at
 * the cut-off (the paper's abrupt cut leaves a jump of A e^{-16} there), so the force is C1 in the
 * state. For each pair of segments k < l whose closest points are nearer than c, the outer
 * integral over segment k is a fixed Gauss-Legendre rule (numerics.rep_nodes per decay length
 * 1/B, at least 2 per segment); at each outer node X the inner integral over segment l is done in
 * the variable w of tau - tau0 = h sinh w (tau0 the foot of X on the line, h its distance), in
 * which the near-singular 1/r of phi becomes a bounded, smooth integrand: split at the foot,
 * 8-point Gauss panels no wider than 1 in w. The window |s - s'| > delta is exact (it clips the
 * inner interval at a fixed arclength). Each pair is evaluated once and its reaction applied to
 * the other segment, so pair forces are equal and opposite; the forces are central, so the
 * pair's moment about any point cancels too. The head term uses the local analytic form: the
 * surface near the nearest point of the head to X (which lies on the head's outline in the beat
 * plane) replaced by the sphere of the same mean curvature, over which the integral reduces to
 * one dimension, done with the analytic primitive of phi and a Gauss rule for the rest; it
 * resolves the decay at every distance. rho_H = rep_head_points / A_H (per_point) or 1 (area).
 * The Jacobian differentiates these integrals under the integral sign (the clipped ends carry
 * no term: phi and phi' vanish at the cut-off, the window ends are fixed in arclength).
 * rep_distance = midpoint / segment keep the point-sampled forms of model.md 0 D4 (differenced
 * Jacobian in model.c).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "arch_int.h"

#define COL(A, ld, r, c) (A)[(size_t)(r) + (size_t)(c) * (ld)]
#define REP_WPANEL 1.0 /* widest inner panel in w */

static double rep_magnitude(const arch_model *mo, double d)
{
    const double e = exp(-mo->rep_B * d);
    return mo->rep_A * e / (1.0 - e);
}

/* Closest points of segments P0 + s u and Q0 + t v (s, t in [0, 1]): parameters into *s, *t. */
void arch_segment_closest(double px, double py, double ux, double uy, double qx, double qy,
                            double vx, double vy, double *s_out, double *t_out)
{
    const double wx = px - qx, wy = py - qy;
    const double a = ux * ux + uy * uy, b = ux * vx + uy * vy, c = vx * vx + vy * vy;
    const double d = ux * wx + uy * wy, e = vx * wx + vy * wy;
    const double den = a * c - b * b;
    double s = den > 1e-14 * a * c ? (b * e - c * d) / den : 0.0;
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    double t = (b * s + e) / c;
    if (t < 0.0 || t > 1.0) {
        t = t < 0.0 ? 0.0 : 1.0;
        s = (b * t - d) / a;
        s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    }
    *s_out = s;
    *t_out = t;
}

/* Segment-distance self-repulsion (params.rep_distance = segment): for each pair of segments
 * k < l outside the window, the closest points P_k, P_l at distance d < cut get equal and
 * opposite forces A e^{-Bd}/(1 - e^{-Bd}) ds along P_k - P_l, applied at those points; their
 * moments about the joints go straight into brep. Returns 1 if any pair acted. */
static int repulsion_segments(arch_model *mo, double *brep)
{
    const size_t Q = mo->Q, ex = mo->rep_excl;
    const double ds = mo->ds, cut = mo->rep_cut;
    const int screen = mo->repulsion == ARCH_REPULSION_AUTO;
    const double pre2 = (cut + ds) * (cut + ds);
    int any = 0;
    for (size_t k = 0; k < Q; ++k) {
        for (size_t l = k + ex; l < Q; ++l) {
            if (screen) {
                const double mx = mo->mx[k] - mo->mx[l], my = mo->my[k] - mo->my[l];
                if (mx * mx + my * my >= pre2)
                    continue;
            }
            mo->diag.rep_pairs++;
            const double ux = mo->jx[k + 1] - mo->jx[k], uy = mo->jy[k + 1] - mo->jy[k];
            const double vx = mo->jx[l + 1] - mo->jx[l], vy = mo->jy[l + 1] - mo->jy[l];
            double s, t;
            arch_segment_closest(mo->jx[k], mo->jy[k], ux, uy, mo->jx[l], mo->jy[l], vx, vy, &s, &t);
            const double pkx = mo->jx[k] + s * ux, pky = mo->jy[k] + s * uy;
            const double plx = mo->jx[l] + t * vx, ply = mo->jy[l] + t * vy;
            const double dx = pkx - plx, dy = pky - ply, d = sqrt(dx * dx + dy * dy);
            if (d >= cut || d <= 0.0)
                continue;
            any = 1;
            const double f = rep_magnitude(mo, d) * ds / d, fx = f * dx, fy = f * dy;
            /* +F at P_k on segment k acts on the pieces distal of joints j <= k+1; -F at P_l
             * on those distal of joints j <= l+1 (joint j has index j-1; rows j = 2..Q). */
            for (size_t j = 2; j <= Q; ++j) {
                const double xj = mo->jx[j - 1], yj = mo->jy[j - 1];
                double m = 0.0;
                if (j - 1 <= k)
                    m += (pkx - xj) * fy - (pky - yj) * fx;
                if (j - 1 <= l)
                    m -= (plx - xj) * fy - (ply - yj) * fx;
                brep[j - 2] += m;
            }
        }
    }
    return any;
}

/* Repulsion force per length at the midpoints and its moments about joints 2..Q (model.md 5,
 * 0 D4), written to brep[j-2] = sum_{k>=j} ds [(X^m_k - X_j) x F_k]_z, in the units of b/S^4.
 * With repulsion "auto" a pair is examined only if its midpoints are closer than the cut-off
 * plus half a segment (the closest-point distance cannot then exceed the cut-off), and a
 * midpoint meets the head only inside the head's reach: the skipped pairs contribute exactly
 * zero, so "auto" equals "on" bit for bit. Returns 1 if any pair was within the cut-off. */
static int repulsion_points(arch_model *mo, double *brep)
{
    const size_t Q = mo->Q, ex = mo->rep_excl;
    const double ds = mo->ds, cut = mo->rep_cut;
    const int screen = mo->repulsion == ARCH_REPULSION_AUTO;
    const double pre2 = (cut + 0.5 * ds) * (cut + 0.5 * ds);
    int any = 0;
    memset(mo->frep, 0, 2 * Q * sizeof(double));
    for (size_t k = 0; k < Q && !mo->rep_segment; ++k) {
        for (size_t l = 0; l < Q; ++l) {
            if ((k > l ? k - l : l - k) < ex)
                continue;
            if (screen) {
                const double mx = mo->mx[k] - mo->mx[l], my = mo->my[k] - mo->my[l];
                if (mx * mx + my * my >= pre2)
                    continue;
            }
            mo->diag.rep_pairs++;
            /* closest point of segment l to midpoint k */
            const double ax = mo->jx[l], ay = mo->jy[l];
            const double tx = mo->jx[l + 1] - ax, ty = mo->jy[l + 1] - ay;
            double p = ((mo->mx[k] - ax) * tx + (mo->my[k] - ay) * ty) / (ds * ds);
            p = p < 0.0 ? 0.0 : (p > 1.0 ? 1.0 : p);
            const double dx = mo->mx[k] - (ax + p * tx), dy = mo->my[k] - (ay + p * ty);
            const double d = sqrt(dx * dx + dy * dy);
            if (d >= cut || d <= 0.0)
                continue;
            any = 1;
            const double f = rep_magnitude(mo, d) * ds / d;
            mo->frep[2 * k] += f * dx;
            mo->frep[2 * k + 1] += f * dy;
        }
    }
    if (mo->has_head) {
        for (size_t k = ex; k < Q; ++k) {
            const double cx = mo->mx[k] - mo->head_centre[0], cy = mo->my[k] - mo->head_centre[1];
            if (screen && sqrt(cx * cx + cy * cy) > mo->head_reach + cut)
                continue;
            for (size_t q = 0; q < mo->head.nq; ++q) {
                const double *Y = mo->head.yq + 3 * q;
                const double dx = mo->mx[k] - Y[0], dy = mo->my[k] - Y[1], dz = -Y[2];
                const double d = sqrt(dx * dx + dy * dy + dz * dz);
                mo->diag.rep_pairs++;
                if (d >= cut)
                    continue;
                any = 1;
                const double f = rep_magnitude(mo, d) * mo->rep_w / d;
                mo->frep[2 * k] += f * dx;
                mo->frep[2 * k + 1] += f * dy;
            }
        }
    }
    for (size_t j = 2; j <= Q; ++j) {
        double sm = 0.0;
        if (any) {
            const double xj = mo->jx[j - 1], yj = mo->jy[j - 1];
            for (size_t k = j - 1; k < Q; ++k)
                sm += ds * ((mo->mx[k] - xj) * mo->frep[2 * k + 1] - (mo->my[k] - yj) * mo->frep[2 * k]);
        }
        brep[j - 2] = sm;
    }
    if (mo->rep_segment)
        any |= repulsion_segments(mo, brep);
    return any;
}

/* Gauss-Legendre nodes x and weights w on [-1, 1] (Newton on P_n). */
static void gauss_legendre(size_t n, double *x, double *w)
{
    for (size_t i = 0; i < n; ++i) {
        double t = cos(ARCH_PI * ((double)i + 0.75) / ((double)n + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = t;
            for (size_t k = 2; k <= n; ++k) {
                const double p2 = ((double)(2 * k - 1) * t * p1 - (double)(k - 1) * p0) / (double)k;
                p0 = p1;
                p1 = p2;
            }
            if (n == 1)
                p0 = 1.0;
            dp = (double)n * (t * p1 - p0) / (t * t - 1.0);
            const double dt = p1 / dp;
            t -= dt;
            if (fabs(dt) < 1e-16)
                break;
        }
        x[i] = -t;
        w[i] = 2.0 / ((1.0 - t * t) * dp * dp);
    }
}

arch_status arch_repulsion_init(arch_model *mo, const arch_scene *sc)
{
    const size_t Q = mo->Q;
    mo->repulsion = sc->effects.repulsion;
    mo->rep_A = sc->params.rep_A;
    mo->rep_B = sc->params.rep_B_eps / mo->eps_f;
    mo->rep_cut = sc->params.rep_cutoff_eps * mo->eps_f;
    mo->rep_delta = sc->params.rep_exclusion_eps * mo->eps_f;
    mo->rep_quad = sc->params.rep_distance == ARCH_REP_DIST_QUADRATURE;
    mo->rep_segment = sc->params.rep_distance == ARCH_REP_DIST_SEGMENT;
    mo->rep_excl = (size_t)ceil(mo->rep_delta / mo->ds - 1e-9);
    mo->head_a3 = sc->params.head_a3;
    {
        const double E = expm1(mo->rep_B * mo->rep_cut);
        mo->rep_phic = mo->rep_A / E;
        mo->rep_dphic = -mo->rep_B * mo->rep_phic * (E + 1.0) / E;
    }
    gauss_legendre(8, mo->rep_g8x, mo->rep_g8w);
    size_t no = (size_t)ceil(sc->numerics.rep_nodes * mo->rep_B * mo->ds - 1e-9);
    mo->rep_no = no < 2 ? 2 : no;
    int ok = 1;
    mo->rep_xo = calloc(mo->rep_no, sizeof(double));
    mo->rep_wo = calloc(mo->rep_no, sizeof(double));
    mo->rep_fs = calloc(3 * Q, sizeof(double));
    mo->rep_dfs = calloc(3 * Q * Q + 3 * Q, sizeof(double));
    mo->rep_t = calloc(2 * Q, sizeof(double));
    if (!mo->rep_xo || !mo->rep_wo || !mo->rep_fs || !mo->rep_dfs || !mo->rep_t)
        ok = 0;
    if (!ok)
        return ARCH_ENOMEM;
    gauss_legendre(mo->rep_no, mo->rep_xo, mo->rep_wo);
    for (size_t a = 0; a < mo->rep_no; ++a) { /* onto [0, 1] */
        mo->rep_xo[a] = 0.5 * (mo->rep_xo[a] + 1.0);
        mo->rep_wo[a] *= 0.5;
    }
    return ARCH_OK;
}

void arch_repulsion_head_weights(arch_model *mo, const arch_scene *sc)
{
    const int area = sc->params.rep_head_weight == ARCH_REP_HEAD_AREA;
    mo->rep_w = area ? mo->head.area / (double)mo->head.nq : 1.0;
    mo->rep_rhoH = area ? 1.0 : sc->params.rep_head_points / mo->head.area;
}

void arch_repulsion_fini(arch_model *mo)
{
    free(mo->rep_xo);
    free(mo->rep_wo);
    free(mo->rep_fs);
    free(mo->rep_dfs);
    free(mo->rep_t);
}

/* The shifted kernel phi(r) and phi'(r) for 0 < r < cut. */
static void rep_phi(const arch_model *mo, double r, double *f, double *fp)
{
    const double E = expm1(mo->rep_B * r);
    const double p = mo->rep_A / E;
    *f = p - mo->rep_phic - (r - mo->rep_cut) * mo->rep_dphic;
    *fp = -mo->rep_B * p * (E + 1.0) / E - mo->rep_dphic;
}

/* int_h^r phi(r') dr' by its primitive: -(A/B) ln(1 - e^{-Br}) for the unshifted part. */
static double rep_phi_int(const arch_model *mo, double h, double r)
{
    const double Ah = -mo->rep_A / mo->rep_B * log(-expm1(-mo->rep_B * h));
    const double Ar = -mo->rep_A / mo->rep_B * log(-expm1(-mo->rep_B * r));
    const double c = mo->rep_cut;
    return Ah - Ar - mo->rep_phic * (r - h) - 0.5 * mo->rep_dphic * ((r - c) * (r - c) - (h - c) * (h - c));
}

typedef struct {
    double I[2];  /* int K dtau */
    double GX[4]; /* int grad K dtau (row-major d I_r / d X_c) */
    double GV[4]; /* int grad K (-tau) dtau: d I / d v */
    int hit;
} rep_line_out;

/* Force at X from the piece tau in [ta, tb] of the segment R + tau v (|v| = 1), p = X - R:
 * I = int K(p - tau v) dtau with K(r) = phi(|r|) r/|r|, and with grad its derivatives. */
void arch_rep_line(const arch_model *mo, double px, double py, double vx, double vy, double ta,
                   double tb, int grad, double I[2], double GX[4], double GV[4])
{
    rep_line_out o;
    memset(&o, 0, sizeof o);
    const double c = mo->rep_cut;
    const double t0 = px * vx + py * vy, hs0 = px * vy - py * vx;
    double h = fabs(hs0);
    if (h < c) {
        const double rc = sqrt(c * c - h * h);
        const double a = fmax(ta, t0 - rc), b = fmin(tb, t0 + rc);
        if (a < b) {
            if (h < 1e-12 * c)
                h = 1e-12 * c;
            const double hs = hs0 < 0.0 ? -h : h, mx = vy, my = -vx; /* p = t0 v + hs m */
            const double wa = asinh((a - t0) / h), wb = asinh((b - t0) / h);
            const double ends[3] = {wa, (wa < 0.0 && wb > 0.0) ? 0.0 : wb, wb};
            const int pieces = (wa < 0.0 && wb > 0.0) ? 2 : 1;
            for (int pc = 0; pc < pieces; ++pc) {
                const double w1 = ends[pc], w2 = ends[pc + 1];
                const size_t np = (size_t)ceil((w2 - w1) / REP_WPANEL - 1e-12);
                const double hw = (w2 - w1) / (2.0 * (double)(np ? np : 1));
                for (size_t p = 0; p < np; ++p) {
                    const double wc = w1 + (2.0 * (double)p + 1.0) * hw;
                    for (int i = 0; i < 8; ++i) {
                        const double w = wc + hw * mo->rep_g8x[i];
                        const double sh = sinh(w), ch = cosh(w), r = h * ch;
                        if (r >= c)
                            continue;
                        const double W = hw * mo->rep_g8w[i] * r; /* d tau = h cosh w dw */
                        const double rx = hs * mx - h * sh * vx, ry = hs * my - h * sh * vy;
                        double f, fp;
                        rep_phi(mo, r, &f, &fp);
                        const double psi = f / r;
                        o.I[0] += W * psi * rx;
                        o.I[1] += W * psi * ry;
                        o.hit = 1;
                        if (grad) {
                            const double q = (fp - psi) / (r * r), tau = t0 + h * sh;
                            const double g[4] = {psi + q * rx * rx, q * rx * ry, q * rx * ry,
                                                 psi + q * ry * ry};
                            for (int e = 0; e < 4; ++e) {
                                o.GX[e] += W * g[e];
                                o.GV[e] -= W * tau * g[e];
                            }
                        }
                    }
                }
            }
        }
    }
    memcpy(I, o.I, sizeof o.I);
    if (grad) {
        memcpy(GX, o.GX, sizeof o.GX);
        memcpy(GV, o.GV, sizeof o.GV);
    }
}

/* Head force per length at the body-frame point (x, y) of the beat plane, F = f(h, R) n, by the
 * local form (see DESIGN), and its gradient G (row-major dF_r/dX_c). Returns 0 beyond reach. */
int arch_rep_head(const arch_model *mo, double x, double y, double F[2], double G[4])
{
    F[0] = F[1] = 0.0;
    memset(G, 0, 4 * sizeof(double));
    const double a = mo->head_a1, b = mo->head_a2, c3 = mo->head_a3, cut = mo->rep_cut;
    const double u = x - mo->head_centre[0], v = y - mo->head_centre[1];
    /* beyond reach: a point on the outline scaled by rho0 about the centre is at least
     * (rho0 - 1) b from it (b the smaller in-plane semi-axis: the support function is >= b) */
    const double rho0 = sqrt((u / a) * (u / a) + (v / b) * (v / b));
    if ((rho0 - 1.0) * fmin(a, b) >= cut)
        return 0;
    /* nearest point Y(psi) = (a cos psi, b sin psi) of the outline: (X - Y).Y'(psi) = 0 */
    double psi = atan2(a * v, b * u);
    for (int it = 0; it < 50; ++it) {
        const double cs = cos(psi), sn = sin(psi);
        const double g = (a * a - b * b) * sn * cs - u * a * sn + v * b * cs;
        const double gp = (a * a - b * b) * (cs * cs - sn * sn) - u * a * cs - v * b * sn;
        if (gp == 0.0)
            break;
        double dp = g / gp;
        dp = dp > 0.5 ? 0.5 : (dp < -0.5 ? -0.5 : dp);
        psi -= dp;
        if (fabs(dp) < 1e-15)
            break;
    }
    const double cs = cos(psi), sn = sin(psi);
    const double N = sqrt(b * b * cs * cs + a * a * sn * sn);
    const double nx = b * cs / N, ny = a * sn / N;
    const double ex = u - a * cs, ey = v - b * sn;
    const double h = ex * nx + ey * ny;
    if (h >= cut)
        return 0;
    const double Hm = 0.5 * (a * b / (N * N * N) + a * b / (c3 * c3 * N)), R = 1.0 / Hm;
    const int inside = h <= 0.0;
    const double hh = inside ? 1e-14 * cut : h;
    /* J = int_h^rm phi(r) (r^2 + h^2 + 2 R h) dr over the sphere's distances, rm = min(c, 2R + h) */
    const int far = 2.0 * R + hh < cut;
    const double rm = far ? 2.0 * R + hh : cut;
    const double J0 = rep_phi_int(mo, hh, rm);
    double J2 = 0.0;
    {
        const size_t np = (size_t)ceil((rm - hh) * mo->rep_B / 2.0 - 1e-12);
        const double hw = (rm - hh) / (2.0 * (double)(np ? np : 1));
        for (size_t p = 0; p < np; ++p) {
            const double rc = hh + (2.0 * (double)p + 1.0) * hw;
            for (int i = 0; i < 8; ++i) {
                const double r = rc + hw * mo->rep_g8x[i];
                double f, fp;
                rep_phi(mo, r, &f, &fp);
                J2 += hw * mo->rep_g8w[i] * f * r * r;
            }
        }
    }
    const double g0 = hh * hh + 2.0 * R * hh, J = J2 + g0 * J0;
    double fh, fph, frm = 0.0, fprm;
    rep_phi(mo, hh, &fh, &fph);
    if (far)
        rep_phi(mo, rm, &frm, &fprm);
    const double grm = rm * rm + g0;
    const double dJh = -fh * (2.0 * hh * hh + 2.0 * R * hh) + (far ? frm * grm : 0.0) + (2.0 * hh + 2.0 * R) * J0;
    const double dJR = (far ? 2.0 * frm * grm : 0.0) + 2.0 * hh * J0;
    const double rhoH = mo->rep_rhoH, Rh = R + hh;
    const double f = rhoH * ARCH_PI * R / (Rh * Rh) * J;
    const double f_h = inside ? 0.0 : rhoH * ARCH_PI * R * (-2.0 * J / (Rh * Rh * Rh) + dJh / (Rh * Rh));
    const double f_R = rhoH * ARCH_PI * ((1.0 / (Rh * Rh) - 2.0 * R / (Rh * Rh * Rh)) * J + R / (Rh * Rh) * dJR);
    F[0] = f * nx;
    F[1] = f * ny;
    /* d psi / dX = Y' / (|Y'|^2 - (X - Y).Y''), Y' = (-a sn, b cs), Y'' = -(a cs, b sn) */
    const double ypx = -a * sn, ypy = b * cs;
    const double den = ypx * ypx + ypy * ypy + ex * a * cs + ey * b * sn;
    /* den > 0 outside the outline; inside it may vanish (the evolute): drop the psi terms */
    const double qx = den > 0.0 ? ypx / den : 0.0, qy = den > 0.0 ? ypy / den : 0.0;
    const double Np = (a * a - b * b) * sn * cs / N;
    const double npx = -b * sn / N - nx * Np / N, npy = a * cs / N - ny * Np / N;
    const double dH = 0.5 * a * b * (-3.0 * Np / (N * N * N * N) - Np / (c3 * c3 * N * N));
    const double Rp = -dH / (Hm * Hm);
    const double sx = f_h * nx + f_R * Rp * qx, sy = f_h * ny + f_R * Rp * qy;
    G[0] = nx * sx + f * npx * qx;
    G[1] = nx * sy + f * npx * qy;
    G[2] = ny * sx + f * npy * qx;
    G[3] = ny * sy + f * npy * qy;
    return f != 0.0;
}

/* Add one contribution (a force w I at the point X of segment k, or its reaction on segment l)
 * to the per-segment force and moment sums fs[3m..3m+2] = (F_x, F_y, (X x F)_z). */
static void rep_add(double *fs, size_t m, double sg, double w, double X0, double X1, const double I[2])
{
    fs[3 * m] += sg * w * I[0];
    fs[3 * m + 1] += sg * w * I[1];
    fs[3 * m + 2] += sg * w * (X0 * I[1] - X1 * I[0]);
}

/* The repulsion by quadrature: moments into brep[0..Q-2]; with B, also d brep / d theta added to
 * the rows 0..Q-2, columns 0..Q-1 of B (leading dimension ldb). Returns 1 if any force acted. */
int arch_rep_quadrature(arch_model *mo, double *brep, double *B, size_t ldb)
{
    const size_t Q = mo->Q, no = mo->rep_no;
    const double ds = mo->ds, cut = mo->rep_cut, delta = mo->rep_delta;
    const int screen = mo->repulsion == ARCH_REPULSION_AUTO, grad = B != NULL;
    double *fs = mo->rep_fs, *dfs = mo->rep_dfs; /* dfs[(3m + c) Q + i] = d fs[3m + c]/d alpha_i */
    memset(fs, 0, 3 * Q * sizeof(double));
    if (grad)
        memset(dfs, 0, (3 * Q * Q + 3 * Q) * sizeof(double));
    int any = 0;
    /* Whole-segment pre-screen, for "on" as for "auto": the parts of k and l that can interact
     * lie inside the segments, so midpoints farther apart than cut + ds (one half-length each)
     * leave them farther apart than cut. The relative margin 1e-9 (5e-11 in length, against
     * rounding errors of 1e-16) makes the skip certain in floating point, so a skipped pair is one
     * the closest-point test below would have dropped, and one the "auto" screen would have
     * skipped: the result is the same bit for bit, and the count of examined pairs too. */
    const double pre = (cut + ds) * (1.0 + 1e-9), pre2 = pre * pre;
    double *tc = mo->rep_t, *ts = mo->rep_t + Q; /* unit tangents, once per call */
    for (size_t k = 0; k < Q; ++k) {
        tc[k] = cos(mo->alpha[k]);
        ts[k] = sin(mo->alpha[k]);
    }
    for (size_t k = 0; k < Q; ++k) {
        const double tkx = tc[k], tky = ts[k];
        for (size_t l = k + 1; l < Q; ++l) {
            if ((double)(l - k + 1) * ds <= delta)
                continue; /* every point pair inside the window */
            const double pmx = mo->mx[k] - mo->mx[l], pmy = mo->my[k] - mo->my[l];
            if (pmx * pmx + pmy * pmy >= pre2) {
                mo->diag.rep_pairs += !screen;
                continue;
            }
            /* every contributing point pair lies on the parts sigma in [0, hk] of k and
             * tau in [tl, ds] of l (the window); nearer than cut, or nothing acts */
            const double tlx = tc[l], tly = ts[l];
            const double hk = fmin(ds, (double)(l - k + 1) * ds - delta);
            const double tl = fmax(0.0, delta - (double)(l - k) * ds);
            if (screen) { /* sub-segment midpoints: exact, cheaper than the closest points */
                const double dx = mo->jx[k] + 0.5 * hk * tkx - mo->jx[l] - 0.5 * (tl + ds) * tlx;
                const double dy = mo->jy[k] + 0.5 * hk * tky - mo->jy[l] - 0.5 * (tl + ds) * tly;
                const double reach = cut + 0.5 * hk + 0.5 * (ds - tl);
                if (dx * dx + dy * dy >= reach * reach)
                    continue;
            }
            mo->diag.rep_pairs++;
            double s, t;
            arch_segment_closest(mo->jx[k], mo->jy[k], hk * tkx, hk * tky, mo->jx[l] + tl * tlx,
                                 mo->jy[l] + tl * tly, (ds - tl) * tlx, (ds - tl) * tly, &s, &t);
            const double gx = mo->jx[k] + s * hk * tkx - mo->jx[l] - (tl + t * (ds - tl)) * tlx;
            const double gy = mo->jy[k] + s * hk * tky - mo->jy[l] - (tl + t * (ds - tl)) * tly;
            if (gx * gx + gy * gy >= cut * cut)
                continue;
            /* outer pieces of segment k: the window clips the inner interval for sigma > s1 and
             * empties it beyond s2; the Gauss rule runs on each piece (nodes fixed in s) */
            const double s1 = (double)(l - k) * ds - delta, s2 = s1 + ds;
            const double hi = fmin(ds, s2), mid = fmin(hi, fmax(0.0, s1));
            const double lo_p[2] = {0.0, mid}, hi_p[2] = {mid, hi};
            for (size_t a = 0; a < 2 * no; ++a) {
                const size_t pc = a / no, an = a % no;
                if (hi_p[pc] <= lo_p[pc])
                    continue;
                const double sig = lo_p[pc] + (hi_p[pc] - lo_p[pc]) * mo->rep_xo[an];
                const double w = (hi_p[pc] - lo_p[pc]) * mo->rep_wo[an];
                const double sa = (double)k * ds + sig;
                const double ta = fmax(0.0, sa + delta - (double)l * ds);
                if (ta >= ds)
                    continue;
                const double X0 = mo->jx[k] + sig * tkx, X1 = mo->jy[k] + sig * tky;
                double I[2], GX[4], GV[4];
                arch_rep_line(mo, X0 - mo->jx[l], X1 - mo->jy[l], tlx, tly, ta, ds, grad, I, GX, GV);
                if (I[0] == 0.0 && I[1] == 0.0)
                    continue;
                any = 1;
                rep_add(fs, k, 1.0, w, X0, X1, I);
                rep_add(fs, l, -1.0, w, X0, X1, I);
                if (!grad)
                    continue;
                for (size_t i = 0; i <= l; ++i) {
                    const double nx = -ts[i], ny = tc[i];
                    /* d(X - R)/d alpha_i and dX/d alpha_i */
                    double ex = 0.0, ey = 0.0, xx = 0.0, xy = 0.0;
                    if (i < k) {
                        xx = ds * nx;
                        xy = ds * ny;
                    } else if (i == k) {
                        ex = (sig - ds) * nx;
                        ey = (sig - ds) * ny;
                        xx = sig * nx;
                        xy = sig * ny;
                    } else if (i < l) {
                        ex = -ds * nx;
                        ey = -ds * ny;
                    }
                    double dI0 = GX[0] * ex + GX[1] * ey, dI1 = GX[2] * ex + GX[3] * ey;
                    if (i == l) {
                        dI0 += GV[0] * nx + GV[1] * ny;
                        dI1 += GV[2] * nx + GV[3] * ny;
                    }
                    const double dm = xx * I[1] - xy * I[0] + X0 * dI1 - X1 * dI0;
                    dfs[(3 * k) * Q + i] += w * dI0;
                    dfs[(3 * k + 1) * Q + i] += w * dI1;
                    dfs[(3 * k + 2) * Q + i] += w * dm;
                    dfs[(3 * l) * Q + i] -= w * dI0;
                    dfs[(3 * l + 1) * Q + i] -= w * dI1;
                    dfs[(3 * l + 2) * Q + i] -= w * dm;
                }
            }
        }
    }
    if (mo->has_head) {
        for (size_t k = 0; k < Q; ++k) {
            if ((double)(k + 1) * ds <= delta)
                continue;
            /* exact: beyond the head's reach plus the cut-off no point of the segment feels it */
            const double cx = mo->mx[k] - mo->head_centre[0], cy = mo->my[k] - mo->head_centre[1];
            const int far = sqrt(cx * cx + cy * cy) > mo->head_reach + cut + 0.5 * ds;
            if (screen && far)
                continue;
            mo->diag.rep_pairs++;
            if (far)
                continue;
            const double tkx = tc[k], tky = ts[k];
            const double lo = fmax(0.0, delta - (double)k * ds); /* the window ends at s = delta */
            for (size_t a = 0; a < no; ++a) {
                const double sig = lo + (ds - lo) * mo->rep_xo[a], w = (ds - lo) * mo->rep_wo[a];
                const double X0 = mo->jx[k] + sig * tkx, X1 = mo->jy[k] + sig * tky;
                double F[2], G[4];
                if (!arch_rep_head(mo, X0, X1, F, G))
                    continue;
                any = 1;
                rep_add(fs, k, 1.0, w, X0, X1, F);
                if (!grad)
                    continue;
                for (size_t i = 0; i <= k; ++i) {
                    const double nx = -ts[i], ny = tc[i];
                    const double L = i < k ? ds : sig, xx = L * nx, xy = L * ny;
                    const double dF0 = G[0] * xx + G[1] * xy, dF1 = G[2] * xx + G[3] * xy;
                    dfs[(3 * k) * Q + i] += w * dF0;
                    dfs[(3 * k + 1) * Q + i] += w * dF1;
                    dfs[(3 * k + 2) * Q + i] += w * (xx * F[1] - xy * F[0] + X0 * dF1 - X1 * dF0);
                }
            }
        }
    }
    /* brep_j = sum_{m >= j-1} [M_m - (X_j x F_m)_z], by suffix sums over the distal segments */
    double SF0 = 0.0, SF1 = 0.0, SM = 0.0;
    double *suf = dfs + 3 * Q * Q; /* [3Q] suffix sums of the derivatives, per alpha_i */
    for (size_t j = Q; j >= 2; --j) {
        const size_t m = j - 1;
        SF0 += fs[3 * m];
        SF1 += fs[3 * m + 1];
        SM += fs[3 * m + 2];
        const double xj = mo->jx[j - 1], yj = mo->jy[j - 1];
        brep[j - 2] = any ? SM - (xj * SF1 - yj * SF0) : 0.0;
        if (!grad || !any)
            continue;
        double col0 = 0.0;
        for (size_t i = 0; i < Q; ++i) {
            suf[3 * i] += dfs[(3 * m) * Q + i];
            suf[3 * i + 1] += dfs[(3 * m + 1) * Q + i];
            suf[3 * i + 2] += dfs[(3 * m + 2) * Q + i];
            double D = suf[3 * i + 2] - (xj * suf[3 * i + 1] - yj * suf[3 * i]);
            if (i < j - 1) /* dX_j/d alpha_i = ds n_i */
                D -= ds * (-ts[i] * SF1 - tc[i] * SF0);
            if (i >= 1) {
                COL(B, ldb, j - 2, i) += D;
                col0 -= D;
            }
        }
        /* theta_1 enters only through alpha_i = theta_i - theta_1 (i >= 2): the head is fixed in
         * the body frame, so its column is minus the sum of the others */
        COL(B, ldb, j - 2, 0) += col0;
    }
    return any;
}

int arch_repulsion_moments(arch_model *mo, double *brep)
{
    return mo->rep_quad ? arch_rep_quadrature(mo, brep, NULL, 0) : repulsion_points(mo, brep);
}
