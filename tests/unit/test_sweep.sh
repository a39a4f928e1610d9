#!/bin/sh
# test_sweep.sh ARCHSIM — `archsim run --plot/--csv`, `archsim sweep` and `archsim phase` on
# cheap scenes (Q = 20, a 4-point head, t_end = 2): the files written, one table row per grid
# point with its grid values, resumability (a second sweep runs nothing and leaves every stored
# result untouched), per-point failures recorded in the table without stopping the sweep, the
# a:step:b range syntax, and the phase map drawn from the table.
set -u
A=$1
NAME=sweep
. "$(dirname "$0")/cli_testlib.sh"
QUICK="--set numerics.Q=20 --set numerics.head_nf=2 --set numerics.head_nq=4 --set run.t_end=2"

# run --plot DIR --csv DIR: the four pictures and three tables of the run itself.
expect 0 run --defaults --quiet $QUICK --plot "$T/pics" --csv "$T/csv" --out "$T/r.json"
for f in waveform track limit_cycle kymograph; do
    s="$T/pics/$f.svg"
    [ -s "$s" ] || { fail "run --plot: $f.svg missing"; continue; }
    tail -n 1 "$s" | grep -q '^</svg>$' || fail "run --plot: $f.svg does not end with </svg>"
done
for f in waveform curvature metrics; do
    [ -s "$T/csv/$f.csv" ] || fail "run --csv: $f.csv missing"
done
n=$(wc -l <"$T/csv/curvature.csv")
[ "$n" -eq 22 ] || fail "run --csv: curvature.csv has $n lines, expected 22 (Q + 1 rows + header)"
# The same tables as `archsim export` of the saved result.
expect 0 export "$T/r.json" "$T/csv2"
cmp -s "$T/csv/metrics.csv" "$T/csv2/metrics.csv" || fail "run --csv metrics.csv differs from export"
expect 2 run --defaults --plot

# A 2 x 2 sweep on two workers.
S="$T/sw"
expect 0 sweep --defaults $QUICK --grid params.M=123.5,870 --grid params.kappa_c=1.25:0.75:2 \
    --jobs 2 --out "$S"
[ "$(ls "$S/points" | wc -l)" -eq 4 ] || fail "sweep: $(ls "$S/points" | wc -l) point files, expected 4"
n=$(wc -l <"$S/table.csv")
[ "$n" -eq 5 ] || fail "sweep: table.csv has $n lines, expected 5"
head -n 1 "$S/table.csv" | grep -q '^params.M,params.kappa_c,stop_reason,beat_class,period_tau_d,frequency_per_tau_d,vsl_per_beat_L,vap_per_beat_L,yaw_rad,amplitude_L,wavenumber_per_L,beats_simulated,wall_s,status,key,error$' ||
    fail "sweep: header $(head -n 1 "$S/table.csv")"
# Rows in grid order, the last axis fastest, each ok and stopped at t_end with its key's file.
i=0
for mk in 123.5,1.25 123.5,2 870,1.25 870,2; do
    i=$((i + 1))
    row=$(sed -n "$((i + 1))p" "$S/table.csv")
    case "$row" in
    "$mk,t_end,none,"*",ok,"*) ;;
    *) fail "sweep: row $i is '$row', expected $mk ... t_end none ... ok" ;;
    esac
    key=$(echo "$row" | awk -F, '{print $(NF-1)}')
    [ -s "$S/points/$key.json" ] || fail "sweep: row $i: no points/$key.json"
    # The key is the one `archsim scene --key` gives for the same overrides.
    m=${mk%,*}; k=${mk#*,}
    want=$("$A" scene --defaults $QUICK --set params.M=$m --set params.kappa_c=$k --key)
    [ "$key" = "$want" ] || fail "sweep: row $i key $key, archsim scene --key $want"
done
grep -q '4 to run' "$T/err" || fail "sweep: no start line on stderr: $(cat "$T/err")"
grep -q 'sweep 4/4' "$T/err" || fail "sweep: no progress line 4/4 on stderr: $(cat "$T/err")"

# Resumable: the second sweep runs nothing and leaves the stored results alone.
cp "$S/table.csv" "$T/table1.csv"
ls -l --time-style=full-iso "$S/points" >"$T/ls1"
expect 0 sweep --defaults $QUICK --grid params.M=123.5,870 --grid params.kappa_c=1.25:0.75:2 \
    --jobs 2 --out "$S"
grep -q '4 stored already, 0 invalid, 0 to run' "$T/err" || fail "resume: $(cat "$T/err")"
ls -l --time-style=full-iso "$S/points" >"$T/ls2"
cmp -s "$T/ls1" "$T/ls2" || fail "resume: stored results were rewritten"
cmp -s "$T/table1.csv" "$S/table.csv" || fail "resume: table differs: $(diff "$T/table1.csv" "$S/table.csv")"
# An overlapping grid runs only the new points.
expect 0 sweep --defaults $QUICK --grid params.M=123.5,870,1300 --grid params.kappa_c=1.25:0.75:2 \
    --jobs 2 --out "$S" --quiet
[ "$(ls "$S/points" | wc -l)" -eq 6 ] || fail "overlap: $(ls "$S/points" | wc -l) point files, expected 6"
[ -s "$T/err" ] && fail "sweep --quiet wrote to stderr: $(cat "$T/err")"

# Failures stay in their rows: a bad value (invalid, no run), a CVODE failure, a wall budget.
F="$T/fail"
expect 0 sweep --defaults $QUICK --set run.t_end=20 --grid params.kappa_c=-2,1.5 \
    --grid numerics.max_err_test_fails=1,10 --out "$F" --quiet
grep -q '^-2,1,,,.*,invalid,,"params.kappa_c must be' "$F/table.csv" || fail "invalid row: $(cat "$F/table.csv")"
grep -q '^1.5,1,numerical_failure,.*,cvode,[0-9a-f]*,.*CV_ERR_FAILURE' "$F/table.csv" ||
    fail "cvode row: $(cat "$F/table.csv")"
grep -q '^1.5,10,t_end,.*,ok,' "$F/table.csv" || fail "ok row: $(cat "$F/table.csv")"
# The wall-budget row: a run that cannot end by itself (no periodic stop, no beat cap, a far t_end), so
# the 0.5 s budget ends it however fast the engine is.
W="$T/wall"
expect 0 sweep --defaults $QUICK --set run.t_end=100000 --set run.stop_when_periodic=false --set run.max_beats=0 \
    --grid params.M=500 --wall-budget 0.5 \
    --out "$W" --quiet
grep -q '^500,wall_budget,.*,wall_budget,' "$W/table.csv" || fail "wall row: $(cat "$W/table.csv")"

# Usage errors.
expect 2 sweep --defaults $QUICK --out "$T/none"
expect 2 sweep --defaults --grid params.M --out "$T/none"
expect 2 sweep --defaults --grid params.M=1:-1:5 --out "$T/none"
expect 2 sweep --defaults --grid params.M=1, --out "$T/none"
expect 2 sweep --defaults --grid params.M=1 --jobs 0 --out "$T/none"
expect 2 sweep - --grid params.M=1 --out "$T/none"
expect 2 sweep --defaults --set params.S=-1 --grid params.M=1 --out "$T/none"
expect 0 help sweep

# The phase map of the 2 x 3 table: one cell per point, a valid SVG.
expect 0 phase "$S/table.csv" "$T/map.svg"
n=$(grep -c '<rect x=.*stroke="#333"' "$T/map.svg")
[ "$n" -eq $((6 + 4)) ] || fail "phase: $n outlined rects, expected 6 cells + 4 legend keys"
tail -n 1 "$T/map.svg" | grep -q '^</svg>$' || fail "phase: SVG not closed"
grep -q '>1300<' "$T/map.svg" || fail "phase: no M = 1300 label"
expect 0 phase "$S/table.csv" "$T/map4.svg" --markdown
head -n 1 "$T/out" | grep -qF '| M \ kappa_c | 1.25 | 2 |' || fail "phase --markdown header: $(head -n 1 "$T/out")"
[ "$(wc -l <"$T/out")" -eq 5 ] || fail "phase --markdown: $(wc -l <"$T/out") lines, expected 2 + 3 rows"
sed -n 3p "$T/out" | grep -q '^| \*\*1300\*\* | none — (t_end) | none — (t_end) |$' ||
    fail "phase --markdown first row (largest M): $(sed -n 3p "$T/out")"
cmp -s "$T/map.svg" "$T/map4.svg" || fail "phase --markdown changed the SVG"
expect 0 phase "$F/table.csv" "$T/map2.svg" --x numerics.max_err_test_fails --y params.kappa_c
expect 2 phase "$S/table.csv" "$T/map3.svg" --x params.S
expect 2 phase "$S/table.csv"
expect 3 phase "$T/missing.csv" "$T/map3.svg"

[ "$fails" -eq 0 ] || { echo "$fails failure(s)" >&2; exit 1; }
echo "test_sweep: all passed"
