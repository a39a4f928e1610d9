/*
 * purity_bad.c — an archive that breaks every rule engine_purity_check.cmake enforces (a
 * fortified fprintf on stderr, write, a writable global and a function-local static), so the
 * check's self-test (engine_purity_selftest, WILL_FAIL) proves the check can fail.
 */
#include <stdio.h>
#include <unistd.h>

double purity_bad_table[2] = {1.0, 2.0};

int purity_bad(const char *s)
{
    static int calls;
    fprintf(stderr, "%s %d\n", s, ++calls);
    purity_bad_table[0] += 1.0;
    return (int)write(1, "x", 1);
}
