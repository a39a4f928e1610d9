#!/bin/sh
# test_fit_cli.sh — `archsim fit` and `archsim db import` on cheap scenes (issue 12 item 3).
#
# Expected outcomes:
#   - bad tracked tables are exit 2 with the line and column named: arclength going back
#     (line 4, s_um), a NaN cell, a simulation's curvature.csv in L (units), a shapes table whose
#     points are out of order; a missing file is exit 3; --l-min above --l-max is exit 2;
#   - an empty database: exit 1, "no stored result"; a database file that does not exist with
#     --refine 0 (read only): exit 3;
#   - two quick runs (M = 900 and 1300 at kappa_c = 1.5) imported with `db import` (a second
#     import keeps them); the first run's own mean |kappa| profile, converted to um at l = 45
#     and cut to its proximal 70 %, is ranked first with l = 45 (to 0.01 um) and R below 1e-6
#     by `fit --refine 0`, which writes ranking.json, ranking.csv, tracked.csv, profile.svg,
#     waveforms.svg and leaves the database as it was;
#   - the first run's shapes over its averaged beats (its waveform.csv in um) give a profile
#     whose best match is that run again, l within 2 um of 45;
#   - `fit --refine 2` runs two refinement runs (steps 200 in M: half the stored grid's gap),
#     stores them in the database (4 results) and records them in ranking.json; a second
#     identical fit sees them as grid points and bisects again (step_M 100): two new runs, 6
#     results (the runs it made are never repeated).
A=${1:?usage: test_fit_cli.sh ARCHSIM}
NAME=fit
. "$(dirname "$0")/cli_testlib.sh"
Q='{"numerics":{"Q":20,"head_nf":2,"head_nq":4},"run":{"t_end":80},"params":{"kappa_c":1.5}}'
printf '%s\n' "$Q" >"$T/q.json"

# --- refusals -------------------------------------------------------------------------------
printf 's_um,mean_abs_kappa_per_um\n0,0.1\n2,0.1\n1,0.1\n3,0.1\n' >"$T/back.csv"
expect 2 fit --profile "$T/back.csv" --db "$T/none.db"
grep -q 'line 4' "$T/err" && grep -q 's_um' "$T/err" || fail "non-monotone: $(cat "$T/err")"
printf 's_um,mean_abs_kappa_per_um\n0,0.1\n2,NaN\n3,0.1\n4,0.1\n' >"$T/nan.csv"
expect 2 fit --profile "$T/nan.csv" --db "$T/none.db"
grep -q 'line 3' "$T/err" && grep -q 'mean_abs_kappa_per_um' "$T/err" || fail "nan: $(cat "$T/err")"
printf 's_L,mean_abs_kappa_per_L\n0,1\n0.1,1\n0.2,1\n0.3,1\n' >"$T/units.csv"
expect 2 fit --profile "$T/units.csv" --db "$T/none.db"
grep -q 'um' "$T/err" || fail "units: $(cat "$T/err")"
printf 'frame,point,x_um,y_um\n0,0,0,0\n0,2,1,0\n0,1,2,0\n0,3,3,0\n' >"$T/order.csv"
expect 2 fit --shapes "$T/order.csv" --db "$T/none.db"
grep -q 'line 3' "$T/err" && grep -q 'point' "$T/err" || fail "order: $(cat "$T/err")"
expect 3 fit --profile "$T/missing.csv" --db "$T/none.db"
expect 2 fit --profile "$T/back.csv" --l-min 50 --l-max 40
expect 2 fit --profile "$T/back.csv" --shapes "$T/order.csv"
printf 's_um,mean_abs_kappa_per_um\n0,0.1\n2,0.1\n3,0.1\n4,0.1\n' >"$T/ok.csv"
expect 3 fit --profile "$T/ok.csv" --db "$T/none.db" --refine 0
[ ! -e "$T/none.db" ] || fail "a refused fit created the database"

# --- a database of two quick runs ------------------------------------------------------------
"$A" run "$T/q.json" --set params.M=900 --out "$T/m900.json" --csv "$T/m900" --quiet ||
    fail "run M=900"
"$A" run "$T/q.json" --set params.M=1300 --out "$T/m1300.json" --quiet || fail "run M=1300"
expect 0 db --db "$T/empty.db" vacuum
expect 1 fit --profile "$T/ok.csv" --db "$T/empty.db" --refine 0 --out "$T/o0"
grep -q 'no stored result' "$T/err" || fail "empty db: $(cat "$T/err")"
expect 0 db --db "$T/t.db" import "$T/m900.json" "$T/m1300.json"
grep -q '2 stored' "$T/err" || fail "import: $(cat "$T/err")"
expect 0 db --db "$T/t.db" import "$T/m900.json"
grep -q '0 stored, 1 kept' "$T/err" || fail "import again: $(cat "$T/err")"

# the M=900 run's own profile at l = 45 um, proximal 70 %
awk -F, 'NR == 1 { print "s_um,mean_abs_kappa_per_um"; next }
         $1 <= 0.7 { printf "%.12g,%.12g\n", $1 * 45, $2 / 45 }' "$T/m900/curvature.csv" >"$T/own.csv"
expect 0 fit --profile "$T/own.csv" --db "$T/t.db" --refine 0 --out "$T/o1"
for f in ranking.json ranking.csv tracked.csv profile.svg waveforms.svg; do
    [ -s "$T/o1/$f" ] || fail "fit --refine 0 did not write $f"
done
best=$(sed -n 2p "$T/o1/ranking.csv")
echo "own profile, best: $best"
echo "$best" | awk -F, '{ exit !($4 == 900 && $6 > 44.99 && $6 < 45.01 && $8 < 1e-6) }' ||
    fail "own profile: best row $best"
expect 0 db --db "$T/t.db" stats
grep -q '"results": 2' "$T/out" || fail "fit --refine 0 changed the database: $(cat "$T/out")"

# its shapes over the averaged beats, in um
tb=$(awk -F, 'NR == 2 { print $16 }' "$T/m900/metrics.csv")
awk -F, -v tb="$tb" 'NR == 1 { print "frame,point,x_um,y_um"; next }
     $1 + 0 >= tb + 0 { if ($1 != last) { f++; p = 0; last = $1 }
                        printf "%d,%d,%.12g,%.12g\n", f, p++, $3 * 45, $4 * 45 }' \
    "$T/m900/waveform.csv" >"$T/shapes.csv"
expect 0 fit --shapes "$T/shapes.csv" --window 7 --db "$T/t.db" --refine 0 --out "$T/o2"
best=$(sed -n 2p "$T/o2/ranking.csv")
echo "own shapes, best: $best"
echo "$best" | awk -F, '{ exit !($4 == 900 && $6 > 43 && $6 < 47) }' || fail "shapes: best $best"
grep -q '"window_um": 7' "$T/o2/ranking.json" || fail "shapes: curvature method not recorded"

# refinement: two runs, stored, then cached
expect 0 fit --profile "$T/own.csv" --db "$T/t.db" --refine 2 --rounds 1 --out "$T/o3"
grep -q '"runs": 2' "$T/o3/ranking.json" || fail "refine 2: $(grep -A3 refinement "$T/o3/ranking.json")"
expect 0 db --db "$T/t.db" stats
grep -q '"results": 4' "$T/out" || fail "refinement runs not stored: $(cat "$T/out")"
expect 0 fit --profile "$T/own.csv" --db "$T/t.db" --refine 2 --rounds 1 --out "$T/o4"
grep -q '"step_M": 100' "$T/o4/ranking.json" ||
    fail "second fit did not bisect: $(grep -A12 refinement "$T/o4/ranking.json")"
expect 0 db --db "$T/t.db" stats
grep -q '"results": 6' "$T/out" || fail "second refinement: $(cat "$T/out")"

[ "$fails" -eq 0 ] && echo "test_fit_cli: all passed"
exit "$fails"
