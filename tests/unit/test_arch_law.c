/*
 * test_arch_law.c — the ARCH rate law on its own (model.md 1, 2.6): the point conventions
 * (sgn 0 = 0, H(0) = 0), and the trajectory at fixed curvature against its closed form, through
 * the switch of sign of m, integrated with small-step RK4 (error O(h) from the switch); and
 * CVODE's error weights for the law's state m (arch_error_weights): expected, with m_scale > 0,
 * the absolute weight 1/(rtol m_scale + atol) for every m, also where m = 0 (the relative
 * weight there would be 1/atol), the relative weights of X0 and theta unchanged; with
 * m_scale = 0 the relative weight for every component (model.md 0 D6).
 */
#include "arch_int.h"
#include "check.h"

static double integrate(double m, double kappa, double kc, double T, double h)
{
    const size_t n = (size_t)(T / h + 0.5);
    for (size_t i = 0; i < n; ++i) {
        const double k1 = arch_law_rate(m, kappa, kc);
        const double k2 = arch_law_rate(m + 0.5 * h * k1, kappa, kc);
        const double k3 = arch_law_rate(m + 0.5 * h * k2, kappa, kc);
        const double k4 = arch_law_rate(m + h * k3, kappa, kc);
        m += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0;
    }
    return m;
}

int main(void)
{
    const double kc = 1.5, h = 1e-5;
    /* Point values. */
    CHECK_NEAR(arch_law_rate(0.0, 0.7, kc), 0.0, 0.0);         /* m = 0 is a fixed point */
    CHECK_NEAR(arch_law_rate(0.37, 0.2, kc), 1.0 - 0.37, 1e-15); /* relax towards +1 */
    CHECK_NEAR(arch_law_rate(0.37, kc, kc), -1.0, 0.0);          /* H(0) = 0: ramp at threshold */
    CHECK_NEAR(arch_law_rate(0.37, 2.9, kc), -1.0, 0.0);         /* above threshold: ramp down */
    CHECK_NEAR(arch_law_rate(-0.61, -0.3, kc), -(-0.61) - 1.0, 1e-15); /* relax towards -1 */
    CHECK_NEAR(arch_law_rate(-0.61, -2.2, kc), 1.0, 0.0);        /* below -kc: ramp up */
    CHECK_NEAR(arch_law_rate(2.4, 0.0, kc), 1.0 - 2.4, 1e-15);   /* above +1: decays to +1 */

    /* m0 = 0.3 below threshold: m = 1 - 0.7 e^{-t}. */
    for (double T = 0.5; T < 4.0; T += 1.1)
        CHECK_NEAR(integrate(0.3, 0.5, kc, T, h), 1.0 - 0.7 * exp(-T), 1e-10);
    /* m0 = 0.8 above threshold: ramp to 0 at t = 0.8, then relax to -1: m = -1 + e^{-(t-0.8)}. */
    CHECK_NEAR(integrate(0.8, 2.0, kc, 0.5, h), 0.3, 1e-10);
    for (double T = 1.0; T < 5.0; T += 0.9)
        CHECK_NEAR(integrate(0.8, 2.0, kc, T, h), -1.0 + exp(-(T - 0.8)), 3 * h);
    /* m0 = -0.4 with kappa = -3 below -kc: ramp up to 0 at t = 0.4, then m = 1 - e^{-(t-0.4)}. */
    CHECK_NEAR(integrate(-0.4, -3.0, kc, 0.25, h), -0.15, 1e-10);
    for (double T = 0.7; T < 5.0; T += 0.8)
        CHECK_NEAR(integrate(-0.4, -3.0, kc, T, h), 1.0 - exp(-(T - 0.4)), 3 * h);
    /* Mirror symmetry of the law: rate(-m, -kappa) = -rate(m, kappa). */
    const double ms[5] = {-1.7, -0.2, 0.05, 0.9, 1.3}, ks[5] = {-4.1, -1.5, 0.3, 1.49, 2.6};
    for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j)
            CHECK_NEAR(arch_law_rate(-ms[i], -ks[j], kc), -arch_law_rate(ms[i], ks[j], kc), 0.0);

    /* Error weights: Q = 3 (X0, theta_1..3), then three m; rtol 1e-3, atol 1e-5. */
    arch_numerics nu = {.rtol = 1e-3, .atol = 1e-5, .m_scale = 1.0};
    const double y[8] = {5.0, -0.02, 0.0, 0.5, -2.0, 0.0, -0.4, 1.7};
    double w[8];
    arch_error_weights(&nu, 3, 8, y, w);
    const double rel[5] = {1.0 / (1e-3 + 1e-5), 1.0 / (2e-5 + 1e-5), 1.0 / 1e-5,
                           1.0 / (5e-4 + 1e-5), 1.0 / (1e-3 + 1e-5)};
    for (int i = 0; i < 5; ++i)
        CHECK_NEAR(w[i], rel[i], 1e-9 * rel[i]);
    for (int i = 5; i < 8; ++i)
        CHECK_NEAR(w[i], 1.0 / (1e-3 + 1e-5), 1e-9 * w[i]);
    nu.m_scale = 0.5;
    arch_error_weights(&nu, 3, 8, y, w);
    CHECK_NEAR(w[5], 1.0 / (5e-4 + 1e-5), 1e-6);
    nu.m_scale = 0.0; /* relative, like theta: 1/atol at m = 0 */
    arch_error_weights(&nu, 3, 8, y, w);
    CHECK_NEAR(w[5], 1.0 / 1e-5, 1e-9 / 1e-5);
    CHECK_NEAR(w[6], 1.0 / (4e-4 + 1e-5), 1e-9 * w[6]);
    CHECK_NEAR(w[7], 1.0 / (1e-3 + 1e-5), 1e-9 * w[7]);
    return check_exit();
}
