/*
 * check.h — assertion macros for the test programs. Each failing check prints both operands,
 * the expression and file:line, counts the failure and lets the test go on; a test program
 * returns check_exit() (non-zero if any check failed).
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

static inline int check_exit(void)
{
    fprintf(stderr, "%d checks, %d failed\n", check_count_, check_failures_);
    return check_failures_ ? 1 : 0;
}

#endif
