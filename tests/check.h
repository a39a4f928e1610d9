/*
 * check.h — assertion macros for the test programs. A failing check prints file:line and the
 * expression; the typed checks (CHECK_INT_EQ, CHECK_NEAR, CHECK_REL, CHECK_STR_EQ) also print
 * both operands' values (plain CHECK(cond) has no operands to print: give the values in a
 * printf next to it where they matter). The failure is counted and the test goes on; a test
 * program returns check_exit() (non-zero if any check failed).
 *
 * Known failures: checks between mark = check_group_begin() and check_group_end(mark, mode, what)
 * form a group. mode CHECK_EXPECT_PASS counts their failures as usual; CHECK_EXPECT_FAIL
 * requires at least one of them to fail (then it is reported as a known finding and not
 * counted; if all pass, "known finding gone" is one failure, so the expectation is updated on
 * purpose); CHECK_MAY_FAIL reports a failure as a known finding and never counts it.
 */
#ifndef ARCHSIM_CHECK_H
#define ARCHSIM_CHECK_H

#include <math.h>
#include <stdio.h>
#include <string.h>

static int check_failures_ = 0;
static int check_count_ = 0;

#define CHECK(cond)                                                                               \
    do {                                                                                          \
        ++check_count_;                                                                           \
        if (!(cond)) {                                                                            \
            ++check_failures_;                                                                    \
            fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond);              \
        }                                                                                         \
    } while (0)

#define CHECK_INT_EQ(a, b)                                                                        \
    do {                                                                                          \
        long long a_ = (long long)(a), b_ = (long long)(b);                                       \
        ++check_count_;                                                                           \
        if (a_ != b_) {                                                                           \
            ++check_failures_;                                                                    \
            fprintf(stderr, "%s:%d: %s == %s failed: %lld vs %lld\n", __FILE__, __LINE__, #a, #b, \
                    a_, b_);                                                                      \
        }                                                                                         \
    } while (0)

/* |a - b| <= tol (absolute). NaN fails. */
#define CHECK_NEAR(a, b, tol)                                                                     \
    do {                                                                                          \
        double a_ = (double)(a), b_ = (double)(b), t_ = (double)(tol);                            \
        ++check_count_;                                                                           \
        if (!(fabs(a_ - b_) <= t_)) {                                                             \
            ++check_failures_;                                                                    \
            fprintf(stderr, "%s:%d: |%s - %s| <= %g failed: %.12g vs %.12g (diff %.3g)\n",        \
                    __FILE__, __LINE__, #a, #b, t_, a_, b_, fabs(a_ - b_));                       \
        }                                                                                         \
    } while (0)

/* |a - b| <= tol * |b| (relative to the reference b). NaN fails. */
#define CHECK_REL(a, b, tol)                                                                      \
    do {                                                                                          \
        double a_ = (double)(a), b_ = (double)(b), t_ = (double)(tol);                            \
        ++check_count_;                                                                           \
        if (!(fabs(a_ - b_) <= t_ * fabs(b_))) {                                                  \
            ++check_failures_;                                                                    \
            fprintf(stderr, "%s:%d: %s ~ %s (rel %g) failed: %.12g vs %.12g (rel diff %.3g)\n",   \
                    __FILE__, __LINE__, #a, #b, t_, a_, b_, fabs(a_ - b_) / fabs(b_));            \
        }                                                                                         \
    } while (0)

#define CHECK_STR_EQ(a, b)                                                                        \
    do {                                                                                          \
        const char *a_ = (a), *b_ = (b);                                                          \
        ++check_count_;                                                                           \
        if (!a_ || !b_ || strcmp(a_, b_) != 0) {                                                  \
            ++check_failures_;                                                                    \
            fprintf(stderr, "%s:%d: %s == %s failed: \"%s\" vs \"%s\"\n", __FILE__, __LINE__, #a, \
                    #b, a_ ? a_ : "(null)", b_ ? b_ : "(null)");                                  \
        }                                                                                         \
    } while (0)

enum { CHECK_EXPECT_PASS, CHECK_EXPECT_FAIL, CHECK_MAY_FAIL };

static inline int check_group_begin(void)
{
    return check_failures_;
}

static inline void check_group_end(int mark, int mode, const char *what)
{
    const int failed = check_failures_ - mark;
    if (mode == CHECK_EXPECT_PASS)
        return;
    check_failures_ = mark;
    if (failed > 0) {
        fprintf(stderr, "known finding reproduced (%d check(s) above, not counted): %s\n", failed,
                what);
    } else if (mode == CHECK_EXPECT_FAIL) {
        ++check_failures_;
        fprintf(stderr, "known finding gone (its checks now pass; update the expectation): %s\n",
                what);
    }
}

static inline int check_exit(void)
{
    fprintf(stderr, "%d checks, %d failed\n", check_count_, check_failures_);
    return check_failures_ ? 1 : 0;
}

#endif
