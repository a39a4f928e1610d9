/*
 * test_cusp.c — the branches and folds of continuation paths (src/campaign/cusp.h, docs/cusp.md)
 * on constructed tables, and the class by branch (arch_beat_class_on_branch).
 * Expected outcome: every check passes —
 *   - one coexisting kappa (3.5) on a 0.5 path: the up fold in (3.5, 4), the down fold in
 *     (3, 3.5), up steps <= 3.5 lower and above upper, down steps >= 3.5 upper and below lower;
 *     fresh starts matching a sheet get it, one matching neither is "other";
 *   - a finer second pass (3.25 ... 3.75 both ways) supersedes the coarse steps: two beats at
 *     3.25 ... 3.75, the folds in (3.75, 4) and (3, 3.25), a superseded coarse step takes the
 *     sheet of the fine step it equals;
 *   - paths that jump at the same place (no kappa with two beats): no fold, no branch;
 *   - the up beat faster than the down beat: reversed, no branch; two loops (two beats at 3 and
 *     at 4, one at 3.5): the loop with the larger period ratio is the cusp's, whatever the
 *     velocity ratios, the other is listed, both beats of the other loop are on the side of
 *     the cusp's loop it lies on;
 *   - a down path restarted fresh after failed steps at the top is the down path from its
 *     restart: its two beats and its fold count;
 *   - periods closer than the tolerance are one beat, NaN periods are never two; a run that
 *     stopped still drifting (period_change 0.12) is one beat with a period 8 % away;
 *   - the largest jump is the largest |log T ratio| over consecutive finite periods;
 *   - none and hyperactivated keep their class on any branch, lower is penetrative, upper
 *     activated, unknown keeps the class.
 */
#include <math.h>
#include <stddef.h>

#include "check.h"
#include "cusp.h"

#define TOL 0.02

static cusp_point pt(double k, int dir, int pass, double T, double v)
{
    return (cusp_point){
        .kappa = k, .dir = dir, .pass = pass, .ok = 1, .period = T, .vsl = v};
}

/* The coarse paths of docs/hysteresis.md's M = 900 (periods and velocities rounded). */
static size_t coarse(cusp_point *p)
{
    size_t n = 0;
    p[n++] = pt(2.5, CUSP_UP, 0, 13.7, 0.033);
    p[n++] = pt(3.0, CUSP_UP, 0, 14.7, 0.035);
    p[n++] = pt(3.5, CUSP_UP, 0, 16.3, 0.037);
    p[n++] = pt(4.0, CUSP_UP, 0, 29.2, 0.090);
    p[n++] = pt(4.5, CUSP_UP, 0, 31.5, 0.099);
    p[n++] = pt(4.5, CUSP_DOWN, 0, 31.5, 0.099);
    p[n++] = pt(4.0, CUSP_DOWN, 0, 29.2, 0.089);
    p[n++] = pt(3.5, CUSP_DOWN, 0, 26.4, 0.076);
    p[n++] = pt(3.0, CUSP_DOWN, 0, 14.7, 0.035);
    p[n++] = pt(2.5, CUSP_DOWN, 0, 13.7, 0.033);
    return n;
}

static void test_coarse(void)
{
    cusp_point p[16];
    size_t n = coarse(p);
    p[n++] = pt(3.5, CUSP_FRESH, 0, 26.2, 0.076); /* the upper beat */
    p[n++] = pt(3.0, CUSP_FRESH, 0, 40.0, 0.1);   /* neither */
    p[n++] = pt(4.0, CUSP_FRESH, 0, 29.3, 0.09);  /* the one beat there */
    cusp_folds f;
    cusp_analyse(p, n, TOL, &f);
    CHECK_INT_EQ(f.n_two, 1);
    CHECK_NEAR(f.two_lo, 3.5, 0);
    CHECK_NEAR(f.two_hi, 3.5, 0);
    CHECK_INT_EQ(f.loops, 1);
    CHECK_INT_EQ(f.n_other, 0);
    CHECK_INT_EQ(f.reversed, 0);
    CHECK_NEAR(f.up_from, 3.5, 0);
    CHECK_NEAR(f.up_to, 4.0, 0);
    CHECK_NEAR(f.down_from, 3.5, 0);
    CHECK_NEAR(f.down_to, 3.0, 0);
    const int want[] = {ARCH_BRANCH_LOWER, ARCH_BRANCH_LOWER, ARCH_BRANCH_LOWER, ARCH_BRANCH_UPPER,
                        ARCH_BRANCH_UPPER, ARCH_BRANCH_UPPER, ARCH_BRANCH_UPPER, ARCH_BRANCH_UPPER,
                        ARCH_BRANCH_LOWER, ARCH_BRANCH_LOWER, ARCH_BRANCH_UPPER, CUSP_BRANCH_OTHER,
                        ARCH_BRANCH_UPPER};
    for (size_t i = 0; i < n; ++i) {
        if (p[i].branch != want[i])
            fprintf(stderr, "point %zu (kappa %g, dir %d): branch %s, expected %s\n", i, p[i].kappa,
                    p[i].dir, cusp_branch_name(p[i].branch), cusp_branch_name(want[i]));
        CHECK_INT_EQ(p[i].branch, want[i]);
    }
}

static void test_fine(void)
{
    cusp_point p[24];
    size_t n = coarse(p);
    p[n++] = pt(3.25, CUSP_UP, 1, 15.2, 0.036);
    p[n++] = pt(3.5, CUSP_UP, 1, 16.3, 0.037);
    p[n++] = pt(3.75, CUSP_UP, 1, 16.9, 0.039);
    p[n++] = pt(3.75, CUSP_DOWN, 1, 27.1, 0.080);
    p[n++] = pt(3.5, CUSP_DOWN, 1, 26.4, 0.076);
    p[n++] = pt(3.25, CUSP_DOWN, 1, 23.8, 0.064);
    cusp_folds f;
    cusp_analyse(p, n, TOL, &f);
    CHECK_INT_EQ(f.n_two, 3);
    CHECK_NEAR(f.two_lo, 3.25, 0);
    CHECK_NEAR(f.two_hi, 3.75, 0);
    CHECK_NEAR(f.up_from, 3.75, 0);
    CHECK_NEAR(f.up_to, 4.0, 0);
    CHECK_NEAR(f.down_from, 3.25, 0);
    CHECK_NEAR(f.down_to, 3.0, 0);
    CHECK_INT_EQ(p[2].branch, ARCH_BRANCH_LOWER);  /* coarse up 3.5, superseded */
    CHECK_INT_EQ(p[7].branch, ARCH_BRANCH_UPPER);  /* coarse down 3.5, superseded */
    CHECK_INT_EQ(p[12].branch, ARCH_BRANCH_LOWER); /* fine up 3.75 */
    CHECK_INT_EQ(p[13].branch, ARCH_BRANCH_UPPER); /* fine down 3.75 */
    CHECK_INT_EQ(p[15].branch, ARCH_BRANCH_UPPER); /* fine down 3.25 */
    CHECK_INT_EQ(p[8].branch, ARCH_BRANCH_LOWER);  /* coarse down 3.0 */
}

static void test_no_fold(void)
{
    cusp_point p[16];
    size_t n = coarse(p);
    p[7].period = 16.4; /* down at 3.5 on the slow beat too: one jump, at the same place */
    p[7].vsl = 0.037;
    cusp_folds f;
    cusp_analyse(p, n, TOL, &f);
    CHECK_INT_EQ(f.n_two, 0);
    CHECK(isnan(f.two_lo) && isnan(f.up_from) && isnan(f.down_from));
    for (size_t i = 0; i < n; ++i)
        CHECK_INT_EQ(p[i].branch, ARCH_BRANCH_UNKNOWN);
}

static void test_reversed_and_gaps(void)
{
    cusp_point p[16];
    size_t n = coarse(p);
    p[2].vsl = 0.2; /* the up beat at 3.5 faster than the down beat */
    cusp_folds f;
    cusp_analyse(p, n, TOL, &f);
    CHECK_INT_EQ(f.reversed, 1);
    for (size_t i = 0; i < n; ++i)
        CHECK_INT_EQ(p[i].branch, ARCH_BRANCH_UNKNOWN);
    /* Two loops: two beats at 3 (periods 14.7, 20.0: ratio 1.36; velocities 0.035, 0.1: 2.9)
     * and at 4 (18.0, 29.2: 1.62; velocities 0.04, 0.089: 2.2), one beat at 3.5 between them.
     * The cusp's loop is the one at 4, by its period ratio, though the loop at 3 has the larger
     * velocity ratio (as the unconverged slow beats at kappa_c 9-10 do, docs/cusp.md). */
    n = coarse(p);
    p[7].period = 16.3;
    p[8].period = 20.0;
    p[8].vsl = 0.1;
    p[3].period = 18.0; /* up 4.0 still on the slow beat */
    p[3].vsl = 0.04;
    cusp_analyse(p, n, TOL, &f);
    CHECK_INT_EQ(f.n_two, 2);
    CHECK_INT_EQ(f.loops, 2);
    CHECK_INT_EQ(f.n_other, 1);
    CHECK_NEAR(f.other_lo[0], 3.0, 0);
    CHECK_NEAR(f.other_hi[0], 3.0, 0);
    CHECK_NEAR(f.two_lo, 4.0, 0);
    CHECK_NEAR(f.two_hi, 4.0, 0);
    CHECK_NEAR(f.up_to, 4.5, 0);
    CHECK_NEAR(f.down_to, 3.5, 0);
    CHECK_INT_EQ(p[2].branch, ARCH_BRANCH_LOWER); /* up 3.5 */
    CHECK_INT_EQ(p[7].branch, ARCH_BRANCH_LOWER); /* down 3.5: below the cusp's loop */
    CHECK_INT_EQ(p[3].branch, ARCH_BRANCH_LOWER); /* up 4 */
    CHECK_INT_EQ(p[6].branch, ARCH_BRANCH_UPPER); /* down 4 */
    CHECK_INT_EQ(p[8].branch, ARCH_BRANCH_LOWER); /* down 3: the other loop, below */
    /* The same with the period ratio of the loop at 3 larger (14.7, 30.0: 2.04): it becomes
     * the cusp's loop. */
    p[8].period = 30.0;
    cusp_analyse(p, n, TOL, &f);
    CHECK_NEAR(f.two_lo, 3.0, 0);
    CHECK_NEAR(f.other_lo[0], 4.0, 0);
    CHECK_INT_EQ(p[3].branch, ARCH_BRANCH_UPPER); /* up 4: above the cusp's loop */
}

/* M = 1500's paths (rounded): the up path's last steps and the down path's first end in
 * contact (not ok), so the down path restarts fresh at 4.0 and goes on down. Its
 * steps are the down path's: two beats at 3.5 and 4.0, the down fold in (3.0, 3.5). */
static void test_restart(void)
{
    cusp_point p[16];
    size_t n = 0;
    p[n++] = pt(3.0, CUSP_UP, 0, 10.5, 0.020);
    p[n++] = pt(3.5, CUSP_UP, 0, 11.0, 0.019);
    p[n++] = pt(4.0, CUSP_UP, 0, 11.5, 0.019);
    p[n++] = pt(4.5, CUSP_UP, 0, 21.9, 0.085);
    p[n] = pt(5.0, CUSP_UP, 0, NAN, NAN);
    p[n++].ok = 0;
    p[n] = pt(5.0, CUSP_DOWN, 0, NAN, NAN);
    p[n++].ok = 0;
    p[n] = pt(4.5, CUSP_DOWN, 0, NAN, NAN);
    p[n++].ok = 0;
    size_t first = n;
    p[n++] = pt(4.0, CUSP_DOWN, 0, 21.1, 0.083);
    p[n++] = pt(3.5, CUSP_DOWN, 0, 20.1, 0.077);
    p[n++] = pt(3.0, CUSP_DOWN, 0, 10.6, 0.020);
    cusp_folds f;
    cusp_analyse(p, n, TOL, &f);
    CHECK_INT_EQ(f.n_two, 2);
    CHECK_INT_EQ(f.loops, 1);
    CHECK_NEAR(f.two_lo, 3.5, 0);
    CHECK_NEAR(f.two_hi, 4.0, 0);
    CHECK_NEAR(f.up_to, 4.5, 0);
    CHECK_NEAR(f.down_from, 3.5, 0);
    CHECK_NEAR(f.down_to, 3.0, 0);
    CHECK_INT_EQ(p[first].branch, ARCH_BRANCH_UPPER);     /* down 4.0, restarted */
    CHECK_INT_EQ(p[first + 2].branch, ARCH_BRANCH_LOWER); /* down 3.0 */
}

/* M = 700's second pass: the up step at 3.25 stopped at t_end still drifting (period_change
 * 0.12) at T 27.6 against the down step's periodic 30.0: one beat within its drift, so the
 * loop stays at 3.0 and the up fold at (3.0, 3.25). */
static void test_drift(void)
{
    cusp_point p[8];
    size_t n = 0;
    p[n++] = pt(2.75, CUSP_UP, 0, 17.06, 0.0377);
    p[n++] = pt(3.0, CUSP_UP, 0, 18.2, 0.0397);
    p[n++] = pt(3.25, CUSP_UP, 0, 27.59, 0.0601);
    p[n++] = pt(3.25, CUSP_DOWN, 0, 29.96, 0.0699);
    p[n++] = pt(3.0, CUSP_DOWN, 0, 27.26, 0.0612);
    p[n++] = pt(2.75, CUSP_DOWN, 0, 17.07, 0.0377);
    for (size_t i = 0; i < n; ++i)
        p[i].period_change = 0.002;
    p[2].period_change = 0.121;
    cusp_folds f;
    cusp_analyse(p, n, TOL, &f);
    CHECK_INT_EQ(f.n_two, 1);
    CHECK_NEAR(f.two_hi, 3.0, 0);
    CHECK_NEAR(f.up_to, 3.25, 0);
    CHECK_INT_EQ(p[2].branch, ARCH_BRANCH_UPPER);
    p[2].period_change = 0.01; /* as sure as a periodic run: two beats at 3.25 */
    cusp_analyse(p, n, TOL, &f);
    CHECK_NEAR(f.two_hi, 3.25, 0);
}

static void test_helpers(void)
{
    CHECK_INT_EQ(cusp_distinct(10.0, 10.19, TOL), 0);
    CHECK_INT_EQ(cusp_distinct(10.0, 10.21, TOL), 1);
    CHECK_INT_EQ(cusp_distinct(10.21, 10.0, TOL), 1);
    CHECK_INT_EQ(cusp_distinct(NAN, 10.0, TOL), 0);
    const double T[] = {14.0, 14.7, 16.3, 29.2, 31.5};
    CHECK_INT_EQ(cusp_largest_jump(T, 5), 2);
    const double D[] = {31.5, 29.2, 26.4, 14.7, 13.7};
    CHECK_INT_EQ(cusp_largest_jump(D, 5), 2);
    const double G[] = {NAN, 1.0, NAN, 2.0};
    CHECK_INT_EQ(cusp_largest_jump(G, 4), 4);
    const double H[] = {10.0, NAN, 10.5, 30.0};
    CHECK_INT_EQ(cusp_largest_jump(H, 4), 2);
}

static void test_class_on_branch(void)
{
    CHECK_INT_EQ(arch_beat_class_on_branch(ARCH_CLASS_ACTIVATED, ARCH_BRANCH_LOWER),
                 ARCH_CLASS_PENETRATIVE);
    CHECK_INT_EQ(arch_beat_class_on_branch(ARCH_CLASS_PENETRATIVE, ARCH_BRANCH_UPPER),
                 ARCH_CLASS_ACTIVATED);
    CHECK_INT_EQ(arch_beat_class_on_branch(ARCH_CLASS_PENETRATIVE, ARCH_BRANCH_UNKNOWN),
                 ARCH_CLASS_PENETRATIVE);
    CHECK_INT_EQ(arch_beat_class_on_branch(ARCH_CLASS_HYPERACTIVATED, ARCH_BRANCH_LOWER),
                 ARCH_CLASS_HYPERACTIVATED);
    CHECK_INT_EQ(arch_beat_class_on_branch(ARCH_CLASS_NONE, ARCH_BRANCH_UPPER), ARCH_CLASS_NONE);
}

int main(void)
{
    test_coarse();
    test_fine();
    test_no_fold();
    test_reversed_and_gaps();
    test_drift();
    test_restart();
    test_helpers();
    test_class_on_branch();
    return check_exit();
}
