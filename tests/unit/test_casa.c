/*
 * test_casa.c — the CASA kinematics (metrics.casa; docs/metrics.md section 3.1) on synthetic head
 * tracks whose answers are known in closed form. Every record beats with period T = 2 tau_d
 * (the phase signal kappa(0.5, t) = 4 sin(2 pi t / T), upward crossings at t = T, 2T, ...) and
 * runs 8.25 periods sampled every T/200, so the metrics average beats 5..7 and the CASA window
 * is [4.5 T, 7.5 T]. Units: l = 50 um, tau_d = 0.01 s (beat frequency 50 Hz).
 *
 * Expected outcomes (tolerances relative unless stated):
 *   - straight line at speed v, direction 0.7 rad, head axis along it: VCL = VAP = VSL = v T per
 *     beat, LIN = STR = WOB = 1 (1e-9), ALH = 0 (absolute 1e-12 L), BCF = 0, the same at
 *     200 frames/s; VCL = 0.04 x 50 x 50 = 100 um/s.
 *   - sinusoid y = -b sin(w t + pi/4) about x = v t (v = 0.02, b = 0.03): VSL = VAP = v T (1e-9);
 *     VCL = the curve's arclength per period (Simpson, 2e5 panels; 1e-4: the track is the
 *     polyline through the samples, shorter by O((w dt)^2)); ALH = 2 b (1e-9: the crests fall on
 *     samples and the running mean of the lateral wave over a period is exactly 0); BCF = 2 per
 *     beat = 100 Hz. At 200 frames/s (4 frames per beat, at +-b/sqrt 2): VCL = (2 (vT/4) + 2
 *     hypot(vT/4, sqrt 2 b)) per beat, ALH = sqrt 2 b, BCF = 2 per beat, 13 points (1e-9). At
 *     215 frames/s (4.3 per beat) the frames tile the window in 13 steps: 14 points, VSL = VAP =
 *     v T (1e-9), no end-phase error.
 *   - circle of radius R = 0.1 once per 10 beats: VCL = R W T (1e-6), average path a circle of
 *     radius R_p = R sin(W T/2)/(W T/2): VAP = R_p W T (3e-6: the sampled track's discretisation
 *     error is (W dt)^2/8 = 1.2e-6), ALH = 2 (R - R_p) (1e-4), VSL =
 *     the chord of 3 beats over 3 (1e-9), BCF = 0.
 *   - a joint going straight at v with the head yawing by 0.5 sin(w t + pi/4) rad: the centroid
 *     0.04 L behind it sways, ALH = 2 h sqrt(1 - 2 J0(A) cos A + J0(A)^2) (1e-9), BCF = 2; with
 *     head_offset 0 (the joint) ALH = 0 and VCL = v T.
 *   - the units: l = 30 um, tau_d = 0.02 s scale VCL to vcl x 30 x 25 um/s and ALH to alh x 30;
 *     the WHO category follows vap_um_s (rapid >= 25, slow >= 5, else non-progressive).
 *   - arch_scene_beat_opts takes the head centroid (head_a1) for an ellipsoid head, the joint
 *     without a head, and the scene's units.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "arch.h"
#include "check.h"

#define PI 3.14159265358979323846
enum { Q = 40, PER = 200 };
static const double T = 2.0;       /* beat period (tau_d) */
static const double PERIODS = 8.25;

typedef enum { TR_LINE, TR_SINE, TR_CIRCLE, TR_YAW } track_kind;

typedef struct {
    track_kind kind;
    double v, b, R;
} track;

static const double ALPHA = 0.7;          /* direction of the straight line */
static const double W_CIRCLE = 2.0 * PI / (10.0 * 2.0); /* one turn per 10 beats */

static void track_at(const track *p, double t, double *x, double *y, double *phi)
{
    double w = 2.0 * PI / T;
    switch (p->kind) {
    case TR_LINE:
        *x = 0.3 + p->v * t * cos(ALPHA);
        *y = -0.2 + p->v * t * sin(ALPHA);
        *phi = ALPHA;
        return;
    case TR_SINE:
        *x = p->v * t;
        *y = -p->b * sin(w * t + 0.25 * PI);
        *phi = 0.0;
        return;
    case TR_CIRCLE:
        *x = p->R * cos(W_CIRCLE * t);
        *y = p->R * sin(W_CIRCLE * t);
        *phi = 0.0;
        return;
    case TR_YAW: /* the joint goes straight, the head yaws by b rad */
        *x = p->v * t;
        *y = 0.0;
        *phi = p->b * sin(w * t + 0.25 * PI);
        return;
    }
}

static void samples_free(arch_samples *S)
{
    free(S->t);
    free(S->x0);
    free(S->y0);
    free(S->phi);
    free(S->theta);
    free(S->kappa);
    memset(S, 0, sizeof *S);
}

/* theta_k = phi for k < 20 and phi + 0.1 sin(w t) beyond: kappa is 0 except at joint 21
 * (s = 0.5), where it is 0.1 Q sin(w t); X0 and phi from the track. */
static void samples_make(arch_samples *S, const track *p)
{
    size_t n = (size_t)(PERIODS * PER) + 1;
    double dt = T / PER, ds = 1.0 / Q, w = 2.0 * PI / T;
    memset(S, 0, sizeof *S);
    S->n = S->cap = n;
    S->Q = Q;
    S->n_m = Q - 1;
    S->t = malloc(n * sizeof(double));
    S->x0 = malloc(n * sizeof(double));
    S->y0 = malloc(n * sizeof(double));
    S->phi = malloc(n * sizeof(double));
    S->theta = malloc(n * Q * sizeof(double));
    S->kappa = malloc(n * (Q - 1) * sizeof(double));
    for (size_t i = 0; i < n; ++i) {
        double t = (double)i * dt;
        S->t[i] = t;
        track_at(p, t, &S->x0[i], &S->y0[i], &S->phi[i]);
        double bend = 0.1 * sin(w * t);
        for (size_t k = 0; k < Q; ++k)
            S->theta[i * Q + k] = S->phi[i] + (k >= 20 ? bend : 0.0);
        for (size_t j = 0; j + 1 < Q; ++j)
            S->kappa[i * (Q - 1) + j] = (S->theta[i * Q + j + 1] - S->theta[i * Q + j]) / ds;
    }
}

static void compute(const track *p, const arch_beat_opts *o, arch_metrics *m)
{
    arch_samples S;
    samples_make(&S, p);
    CHECK_INT_EQ(arch_metrics_compute(&S, o, ARCH_STOP_PERIODIC, m, NULL), ARCH_OK);
    CHECK_INT_EQ(m->beating, 1);
    CHECK_INT_EQ(m->beats_averaged, 3);
    CHECK_REL(m->period, T, 1e-12);
    CHECK_NEAR(m->casa.t_begin, 4.5 * T, 1e-9);
    samples_free(&S);
}

/* Arclength of (v t, b sin(w t)) over one period, composite Simpson. */
static double sine_arclength(double v, double b)
{
    const int panels = 200000;
    double w = 2.0 * PI / T, h = T / panels, acc = 0.0;
    for (int i = 0; i <= panels; ++i) {
        double c = b * w * cos(w * (double)i * h);
        double f = sqrt(v * v + c * c);
        acc += f * (i == 0 || i == panels ? 1.0 : (i % 2 ? 4.0 : 2.0));
    }
    return acc * h / 3.0;
}

static void test_line(void)
{
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    arch_metrics m;
    arch_metrics_init(&m);
    track p = {TR_LINE, 0.02, 0.0, 0.0};
    for (int frames = 0; frames < 2; ++frames) {
        o.frame_rate = frames ? 200.0 : 0.0;
        compute(&p, &o, &m);
        const arch_casa *c = &m.casa;
        CHECK_REL(c->vcl, p.v * T, 1e-9);
        CHECK_REL(c->vap, p.v * T, 1e-9);
        CHECK_REL(c->vsl, p.v * T, 1e-9);
        CHECK_REL(c->lin, 1.0, 1e-9);
        CHECK_REL(c->str, 1.0, 1e-9);
        CHECK_REL(c->wob, 1.0, 1e-9);
        CHECK_NEAR(c->alh, 0.0, 1e-12);
        CHECK_NEAR(c->bcf, 0.0, 0.0);
        CHECK_REL(c->beat_frequency_hz, 50.0, 1e-9);
        CHECK_REL(c->vcl_um_s, 100.0, 1e-9);
        CHECK_INT_EQ(c->points, frames ? 13 : 3 * PER + 1);
    }
    arch_metrics_fini(&m);
}

static void test_sine(void)
{
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    o.frame_rate = 0.0;
    arch_metrics m;
    arch_metrics_init(&m);
    track p = {TR_SINE, 0.02, 0.03, 0.0};
    compute(&p, &o, &m);
    const arch_casa *c = &m.casa;
    double vcl = sine_arclength(p.v, p.b);
    CHECK_REL(c->vsl, p.v * T, 1e-9);
    CHECK_REL(c->vap, p.v * T, 1e-9);
    CHECK_REL(c->vcl, vcl, 1e-4);
    CHECK(c->vcl <= vcl); /* a polyline through points of the curve */
    CHECK_REL(c->lin, p.v * T / vcl, 1e-4);
    CHECK_REL(c->str, 1.0, 1e-9);
    CHECK_REL(c->wob, p.v * T / vcl, 1e-4);
    CHECK_REL(c->alh, 2.0 * p.b, 1e-9);
    CHECK_REL(c->bcf, 2.0, 1e-12);
    CHECK_REL(c->bcf_hz, 100.0, 1e-9);
    CHECK_REL(c->alh_um, 2.0 * p.b * 50.0, 1e-9);
    CHECK_REL(c->vcl_um_s, c->vcl * 50.0 * 50.0, 1e-12);
    CHECK_REL(c->vap_um_s, 100.0, 1e-9);
    CHECK_INT_EQ(c->motility, ARCH_MOTILITY_RAPID_PROGRESSIVE);

    /* A camera at 200 frames/s sees 4 points per beat at +-b/sqrt 2 from the average path. */
    o.frame_rate = 200.0;
    compute(&p, &o, &m);
    double q = p.v * T / 4.0;
    CHECK_INT_EQ(c->points, 13);
    CHECK_REL(c->vcl, 2.0 * q + 2.0 * hypot(q, sqrt(2.0) * p.b), 1e-9);
    CHECK_REL(c->alh, sqrt(2.0) * p.b, 1e-9);
    CHECK_REL(c->bcf, 2.0, 1e-12);
    CHECK_REL(c->vsl, p.v * T, 1e-9);
    CHECK_REL(c->vap, p.v * T, 1e-9);

    /* 215 frames/s is 4.3 frames per beat: the spacing that tiles the 3 beats (13 intervals)
     * puts the first and last frames at the same phase, so VSL is still exactly v T. */
    o.frame_rate = 215.0;
    compute(&p, &o, &m);
    CHECK_INT_EQ(c->points, 14);
    CHECK_REL(c->vsl, p.v * T, 1e-9);
    CHECK_REL(c->vap, p.v * T, 1e-9);

    /* Units: l = 30 um, tau_d = 0.02 s: 25 Hz. The WHO category follows vap in um/s. */
    o.frame_rate = 0.0;
    o.length_um = 30.0;
    o.tau_d = 0.02;
    compute(&p, &o, &m);
    CHECK_REL(c->beat_frequency_hz, 25.0, 1e-9);
    CHECK_REL(c->vcl_um_s, c->vcl * 30.0 * 25.0, 1e-12);
    CHECK_REL(c->vsl_um_s, p.v * T * 30.0 * 25.0, 1e-9); /* 30 um/s */
    CHECK_REL(c->alh_um, 2.0 * p.b * 30.0, 1e-9);
    CHECK_REL(c->bcf_hz, 50.0, 1e-9);
    CHECK_INT_EQ(c->motility, ARCH_MOTILITY_RAPID_PROGRESSIVE);
    o.tau_d = 0.1; /* 5 Hz: vap 6 um/s */
    compute(&p, &o, &m);
    CHECK_REL(c->vap_um_s, 6.0, 1e-9);
    CHECK_INT_EQ(c->motility, ARCH_MOTILITY_SLOW_PROGRESSIVE);
    o.tau_d = 0.2; /* vap 3 um/s */
    compute(&p, &o, &m);
    CHECK_INT_EQ(c->motility, ARCH_MOTILITY_NON_PROGRESSIVE);
    arch_metrics_fini(&m);
}

static void test_circle(void)
{
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    o.frame_rate = 0.0;
    arch_metrics m;
    arch_metrics_init(&m);
    track p = {TR_CIRCLE, 0.0, 0.0, 0.1};
    compute(&p, &o, &m);
    const arch_casa *c = &m.casa;
    double h = 0.5 * W_CIRCLE * T, Rp = p.R * sin(h) / h;
    CHECK_REL(c->vcl, p.R * W_CIRCLE * T, 1e-6);
    /* the mean of the piecewise-linear track lies (W dt)^2/12 inside the exact one and the
     * polyline through it is (W dt)^2/24 short: 1.2e-6 in all */
    CHECK_REL(c->vap, Rp * W_CIRCLE * T, 3e-6);
    CHECK_REL(c->vsl, 2.0 * p.R * sin(1.5 * W_CIRCLE * T) / 3.0, 1e-9);
    CHECK_REL(c->alh, 2.0 * (p.R - Rp), 1e-4);
    CHECK_NEAR(c->bcf, 0.0, 0.0);
    CHECK_REL(c->lin, c->vsl / c->vcl, 1e-12);
    CHECK_REL(c->wob, Rp / p.R, 1e-6);
    arch_metrics_fini(&m);
}

/* The tracked point is the head centroid X0 - h (cos phi, sin phi): a joint going straight with
 * a yawing head sways the centroid. The running mean of cos(A sin wt) over a period is J0(A), of
 * sin(A sin wt) zero, so the largest riser, at the yaw's crest, is h sqrt(1 - 2 J0 cos A + J0^2). */
static void test_head_centroid(void)
{
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    o.frame_rate = 0.0;
    arch_metrics m;
    arch_metrics_init(&m);
    track p = {TR_YAW, 0.02, 0.5, 0.0};
    compute(&p, &o, &m);
    double h = o.head_offset, J = 0.0, term = 1.0; /* J0 by its power series */
    for (int k = 0; k < 30; ++k) {
        J += term;
        term *= -(0.5 * p.b) * (0.5 * p.b) / ((double)(k + 1) * (double)(k + 1));
    }
    CHECK_REL(m.casa.alh, 2.0 * h * sqrt(1.0 - 2.0 * J * cos(p.b) + J * J), 1e-9);
    CHECK_REL(m.casa.bcf, 2.0, 1e-12);
    CHECK_REL(m.casa.vsl, p.v * T, 1e-9);
    CHECK(m.casa.vcl > 1.5 * m.casa.vsl);
    o.head_offset = 0.0; /* the joint itself: a straight track */
    compute(&p, &o, &m);
    CHECK_NEAR(m.casa.alh, 0.0, 1e-12);
    CHECK_REL(m.casa.vcl, p.v * T, 1e-9);
    CHECK_NEAR(m.casa.bcf, 0.0, 0.0);
    arch_metrics_fini(&m);
}

static void test_scene_opts(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    arch_beat_opts o;
    arch_scene_beat_opts(&sc, &o);
    CHECK_NEAR(o.head_offset, sc.params.head_a1, 0.0);
    CHECK_NEAR(o.length_um, 50.0, 0.0);
    CHECK_NEAR(o.tau_d, 0.01, 0.0);
    CHECK_NEAR(o.frame_rate, 60.0, 0.0);
    sc.effects.head = ARCH_HEAD_NONE;
    sc.units.length_um = 42.0;
    sc.units.tau_d = 0.5;
    sc.units.frame_rate = 0.0;
    arch_scene_beat_opts(&sc, &o);
    CHECK_NEAR(o.head_offset, 0.0, 0.0);
    CHECK_NEAR(o.length_um, 42.0, 0.0);
    CHECK_NEAR(o.tau_d, 0.5, 0.0);
    CHECK_NEAR(o.frame_rate, 0.0, 0.0);
    arch_scene_fini(&sc);
}

int main(void)
{
    test_line();
    test_sine();
    test_circle();
    test_head_centroid();
    test_scene_opts();
    return check_exit();
}
