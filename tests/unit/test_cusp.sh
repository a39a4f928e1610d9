#!/bin/sh
# test_cusp.sh ARCHSIM — archsim cusp end to end on a cheap scene (Q = 20, a 4-point head,
# t_end = 60; docs/cli.md "cusp", docs/cusp.md).
# Expected outcome: every check passes —
#   - one M, kappa_c 2.5 3 3.5 up and down with --refine 0.25: cusp.csv has the 3 up and 3
#     down coarse steps (the up path's first step a fresh start whose key is the fresh-start
#     key `archsim scene --key` gives, each later step's parent the step before it, the down
#     path's first step another fresh start) and the fine steps both ways at the same kappa_c;
#     folds.csv one row; cusp.svg a closed SVG with a map and one panel;
#   - repeated, nothing runs (0 steps run) and cusp.csv is the same; --no-run gives the same
#     table; --no-run into an empty directory gives not_run rows and exit 0;
#   - --fresh with a sweep table of the same scene adds fresh rows, the one at kappa_c 2.5 with
#     the up path's first key;
#   - usage errors (no --m, kappa_c not increasing, a bad --refine, a --fresh table without
#     the columns) are exit 2 naming the problem.
set -u
A=$1
NAME=cusp
. "$(dirname "$0")/cli_testlib.sh"
QUICK="--set numerics.Q=20 --set numerics.head_nf=2 --set numerics.head_nq=4 --set run.t_end=60"
D="$T/c"

expect 0 cusp --defaults $QUICK --m 1300 --kappa 2.5:0.5:3.5 --refine 0.25 --out "$D" --markdown
[ -s "$D/cusp.csv" ] && [ -s "$D/folds.csv" ] && [ -s "$D/cusp.svg" ] || fail "cusp: outputs missing: $(ls "$D")"
head -n 1 "$D/cusp.csv" | grep -q '^params.M,params.kappa_c,direction,pass,step,segment,start,status,stop_reason,period_tau_d,vsl_per_beat_L,wavenumber_per_L,yaw_rad,amplitude_L,beats_simulated,run_class,branch,class,wall_s,cached,key,parent,error$' ||
    fail "cusp: header $(head -n 1 "$D/cusp.csv")"
nu=$(grep -c '^1300,[0-9.]*,up,coarse,' "$D/cusp.csv")
nd=$(grep -c '^1300,[0-9.]*,down,coarse,' "$D/cusp.csv")
[ "$nu" -eq 3 ] && [ "$nd" -eq 3 ] || fail "cusp: $nu up and $nd down coarse rows, expected 3 and 3: $(cat "$D/cusp.csv")"
# Fine rows: the same kappa_c both ways.
fu=$(grep ',up,fine,' "$D/cusp.csv" | cut -d, -f2 | sort | tr '\n' ' ')
fd=$(grep ',down,fine,' "$D/cusp.csv" | cut -d, -f2 | sort | tr '\n' ' ')
[ -n "$fu" ] && [ "$fu" = "$fd" ] || fail "cusp: fine kappa_c up '$fu', down '$fd'"
# Lineage: key is column 21, parent 22.
row() { grep "^1300,$1,$2,coarse," "$D/cusp.csv" | cut -d, -f"$3"; }
k0=$(row 2.5 up 21); k1=$(row 3 up 21); p1=$(row 3 up 22); p0=$(row 2.5 up 22)
[ -z "$p0" ] && [ "$(row 2.5 up 7)" = fresh ] || fail "cusp: up step 0 is not a fresh start"
[ "$p1" = "$k0" ] || fail "cusp: up step 1's parent $p1 is not step 0's key $k0"
want=$("$A" scene --defaults $QUICK --set params.M=1300 --set params.kappa_c=2.5 --key)
[ "$k0" = "$want" ] || fail "cusp: up step 0 key $k0, archsim scene --key $want"
[ -z "$(row 3.5 down 22)" ] && [ "$(row 3 down 22)" = "$(row 3.5 down 21)" ] || fail "cusp: down path lineage"
[ "$(row 2.5 down 21)" != "$k0" ] || fail "cusp: kappa_c 2.5 up and down have one key"
for k in $(tail -n +2 "$D/cusp.csv" | cut -d, -f21); do
    [ -s "$D/steps/$k.json" ] || fail "cusp: no steps/$k.json"
done
n=$(wc -l <"$D/folds.csv")
[ "$n" -eq 2 ] || fail "cusp: folds.csv has $n lines: $(cat "$D/folds.csv")"
tail -n 1 "$D/cusp.svg" | grep -q '^</svg>$' || fail "cusp: SVG not closed"
grep -q 'M = 1300' "$D/cusp.svg" || fail "cusp: no panel for M = 1300"
grep -q '^| 1300 |' "$T/out" || fail "cusp --markdown: $(cat "$T/out")"
cp "$D/cusp.csv" "$T/first.csv"

# Repeated: nothing runs; --no-run reads the same table.
expect 0 cusp --defaults $QUICK --m 1300 --kappa 2.5:0.5:3.5 --refine 0.25 --out "$D"
grep -q 'M=1300 done (1 of 1), 0 steps run' "$T/err" || fail "cusp repeated: $(cat "$T/err")"
expect 0 cusp --defaults $QUICK --m 1300 --kappa 2.5:0.5:3.5 --refine 0.25 --out "$D" --no-run --quiet
cut -d, -f1-18,21- "$T/first.csv" >"$T/a"
cut -d, -f1-18,21- "$D/cusp.csv" >"$T/b"
cmp -s "$T/a" "$T/b" || fail "cusp --no-run: another table: $(diff "$T/a" "$T/b" | head -5)"
expect 0 cusp --defaults $QUICK --m 1300 --kappa 2.5:0.5:3.5 --out "$T/empty" --no-run --quiet
n=$(grep -c ',not_run,' "$T/empty/cusp.csv")
[ "$n" -eq 6 ] || fail "cusp --no-run, nothing stored: $n not_run rows, expected 6"

# Fresh starts from a sweep of the same scene.
expect 0 sweep --defaults $QUICK --grid params.M=1300 --grid params.kappa_c=2.5,3 --out "$T/sw" --quiet
expect 0 cusp --defaults $QUICK --m 1300 --kappa 2.5:0.5:3.5 --refine 0.25 --out "$D" \
    --fresh "$T/sw/table.csv" --quiet
n=$(grep -c '^1300,[0-9.]*,fresh,' "$D/cusp.csv")
[ "$n" -eq 2 ] || fail "cusp --fresh: $n fresh rows, expected 2"
[ "$(grep '^1300,2.5,fresh,' "$D/cusp.csv" | cut -d, -f21)" = "$k0" ] ||
    fail "cusp --fresh: the fresh cell at 2.5 is not the up path's first step"

# Usage errors.
expect 2 cusp --defaults $QUICK --out "$T/u"
grep -q 'needs --m' "$T/err" || fail "cusp without --m: $(cat "$T/err")"
expect 2 cusp --defaults $QUICK --m 900 --kappa 3,2.5 --out "$T/u"
grep -q 'must increase' "$T/err" || fail "cusp decreasing kappa: $(cat "$T/err")"
expect 2 cusp --defaults $QUICK --m 900 --refine 0 --out "$T/u"
expect 2 cusp --defaults $QUICK --m 1300 --kappa 2.5:0.5:3.5 --out "$D" --fresh "$D/folds.csv" --quiet
grep -q 'needs the columns' "$T/err" || fail "cusp --fresh bad table: $(cat "$T/err")"
expect 0 help cusp
[ "$fails" -eq 0 ] || { echo "$fails failure(s)" >&2; exit 1; }
echo "test_cusp: all passed"
