#!/bin/sh
# test_study.sh ARCHSIM — `archsim study accuracy --quick` (issue 5): the cheap ladder (scene at
# Q = 20, head 2:6, t_end = 40; Q 20, 40; head 2:6; eps 0.02, 0.01; rtol 1e-3, 1e-4; reference
# Q = 60, head 4:10, rtol 1e-5) on two workers. Expected outcome, only what the numerics
# guarantee: the table has every rung; accuracy.csv has one row per rung and metric; the
# frequency and vsl_per_beat errors decrease from Q = 20 to Q = 40 (the discretisation error
# dominates: 0.18 -> 0.04 and 0.28 -> 0.005 when written) and the observed order in Q is positive;
# along the rtol ladder (both rungs at Q = 20) the error is the Q error, and which of the two is
# smaller is integration noise, so only this is asserted: the two rtol rungs' errors differ by
# less than the Q step changes them (0.016 against 0.14 in frequency, 0.002 against 0.27 in vsl
# when written); the diagram is a whole SVG; a second study runs nothing (every run cached) and
# prints the same table.
set -u
A=$1
NAME=study
. "$(dirname "$0")/../unit/cli_testlib.sh"

expect 0 study accuracy --quick --jobs 2 --out "$T/acc"
cp "$T/out" "$T/table1"
for r in "Q     20" "Q     40" "head  2:6" "eps   0.02" "eps   0.01" "rtol  0.001" "rtol  0.0001"; do
    grep -q "^$r " "$T/table1" || fail "table has no row '$r'"
done
n=$(wc -l <"$T/acc/accuracy.csv")
[ "$n" -eq 57 ] || fail "accuracy.csv has $n lines, expected 57 (7 rungs x 8 metrics + header)"
# err KNOB RUNG METRIC: the error column of accuracy.csv.
err() {
    awk -F, -v k="$1" -v r="$2" -v m="$3" '$1 == k && $2 == r && $4 == m { print $6 }' \
        "$T/acc/accuracy.csv"
}
for m in frequency vsl_per_beat; do
    a=$(err Q 20 $m); b=$(err Q 40 $m)
    awk -v a="$a" -v b="$b" 'BEGIN { exit !(a != "" && b != "" && b + 0 < a + 0) }' ||
        fail "$m error does not decrease from Q = 20 ($a) to Q = 40 ($b)"
    c=$(err rtol 0.001 $m); d=$(err rtol 0.0001 $m)
    awk -v a="$a" -v b="$b" -v c="$c" -v d="$d" 'function abs(x) { return x < 0 ? -x : x }
        BEGIN { exit !(c != "" && d != "" && abs(c - d) < abs(a - b)) }' ||
        fail "$m: the rtol rungs ($c, $d) differ by more than the Q step ($a, $b) changes the error"
    p=$(awk -F, -v m="$m" '$1 == "Q" && $3 == m { print $4 }' "$T/acc/orders.csv")
    awk -v p="$p" 'BEGIN { exit !(p != "" && p + 0 > 0) }' ||
        fail "order of $m in Q is '$p', expected positive"
done
tail -n 1 "$T/acc/work_precision.svg" | grep -q '^</svg>$' || fail "work_precision.svg is not whole"
grep -c '<polyline' "$T/acc/work_precision.svg" | grep -q '^16$' ||
    fail "work_precision.svg: expected 4 panels x 4 knob lines"
# Resume: everything cached, the same table.
expect 0 study accuracy --quick --out "$T/acc"
cmp -s "$T/out" "$T/table1" || fail "the resumed study printed a different table"
n=$(grep -c '(cached)' "$T/err")
[ "$n" -eq 5 ] || fail "resumed study: $n of 5 runs cached"
# Usage errors.
expect 2 study accuracy --quick --q 30 --out "$T/bad"
expect 2 study accuracy --head 3 --out "$T/bad"
expect 2 study nonsense
expect 0 study accuracy --help
[ "$fails" -eq 0 ] || exit 1
echo "test_study: ok"
