#!/bin/sh
# test_sweep.sh ARCHSIM — `archsim run --plot/--csv`, `archsim sweep` and `archsim phase` on
# cheap scenes (Q = 20, a 4-point head, t_end = 2): the files written, one table row per grid
# point with its grid values, resumability (a second sweep runs nothing and leaves every stored
# result untouched), per-point failures recorded in the table without stopping the sweep, the
# a:step:b range syntax, two sweeps over one directory running each point once, the CASA columns (the values of the point's metrics.csv, the um columns
# scaling with units.length_um), and the phase map drawn from the table.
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
head -n 1 "$S/table.csv" | grep -q '^params.M,params.kappa_c,stop_reason,beat_class,period_tau_d,frequency_per_tau_d,vsl_per_beat_L,vap_per_beat_L,yaw_rad,amplitude_L,wavenumber_per_L,beats_simulated,casa_vcl_per_beat_L,casa_vap_per_beat_L,casa_vsl_per_beat_L,casa_lin,casa_str,casa_wob,casa_alh_L,casa_bcf_per_beat,beat_frequency_hz,casa_vcl_um_per_s,casa_vap_um_per_s,casa_vsl_um_per_s,casa_alh_um,casa_bcf_hz,motility,wall_s,status,key,error$' ||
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

# The CASA columns: a beating scene (3 beats by t = 50 at Q = 20) at two flagellum lengths. Every
# column the table shares with the point's metrics.csv (archsim export) holds the same value, and
# the um/s and um columns scale with units.length_um while the per-beat ones do not.
C="$T/casa"
expect 0 sweep --defaults $QUICK --set run.t_end=50 --set params.M=900 --set params.kappa_c=1.5 \
    --grid units.length_um=30,60 --out "$C" --quiet
# cell FILE ROW NAME: the cell of column NAME in data row ROW (1-based) of a CSV without quotes.
cell() { awk -F, -v r="$2" -v n="$3" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == n) c = i }
    NR == r + 1 && c { print $c }' "$1"; }
# same A B: two numbers equal to 1e-9 relative, both present.
same() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b;
    exit !(a != "" && b != "" && d <= 1e-9 * m) }'; }
for r in 1 2; do
    key=$(cell "$C/table.csv" $r key)
    expect 0 export "$C/points/$key.json" "$C/x$r"
    for col in period_tau_d vsl_per_beat_L casa_vcl_per_beat_L casa_vap_per_beat_L \
        casa_vsl_per_beat_L casa_lin casa_str casa_wob casa_alh_L casa_bcf_per_beat \
        beat_frequency_hz casa_vcl_um_per_s casa_vap_um_per_s casa_vsl_um_per_s casa_alh_um \
        casa_bcf_hz; do
        a=$(cell "$C/table.csv" $r $col); b=$(cell "$C/x$r/metrics.csv" 1 $col)
        same "$a" "$b" || fail "casa row $r: $col is '$a' in table.csv, '$b' in metrics.csv"
    done
    for col in beat_class motility; do
        a=$(cell "$C/table.csv" $r $col); b=$(cell "$C/x$r/metrics.csv" 1 $col)
        [ -n "$a" ] && [ "$a" = "$b" ] || fail "casa row $r: $col '$a' in table.csv, '$b' in metrics.csv"
    done
done
for col in casa_vcl_per_beat_L casa_alh_L beat_frequency_hz; do
    same "$(cell "$C/table.csv" 2 $col)" "$(cell "$C/table.csv" 1 $col)" ||
        fail "casa: $col depends on units.length_um: $(cell "$C/table.csv" 1 $col), $(cell "$C/table.csv" 2 $col)"
done
for col in casa_vcl_um_per_s casa_vsl_um_per_s casa_alh_um; do
    a=$(cell "$C/table.csv" 1 $col); b=$(cell "$C/table.csv" 2 $col)
    same "$(awk -v a="$a" 'BEGIN { printf "%.17g", 2 * a }')" "$b" ||
        fail "casa: $col at 60 um is $b, expected twice the 30 um value $a"
done

# Two sweeps over one DIR share the work: each point runs once (the claims), both end with
# every point, and no claim is left behind.
P="$T/par"
"$A" sweep --defaults $QUICK --grid params.M=300,700,1100 --grid params.kappa_c=1,2,3 --out "$P" \
    2>"$T/par1.err" &
"$A" sweep --defaults $QUICK --grid params.M=300,700,1100 --grid params.kappa_c=1,2,3 --out "$P" \
    2>"$T/par2.err"
wait $! || fail "parallel sweep 1 exit $?: $(cat "$T/par1.err")"
ran=0
for e in "$T/par1.err" "$T/par2.err"; do
    s=$(grep -o 'sweep 9/9 ([0-9]* skipped' "$e" | tail -n 1 | grep -o '[0-9]* skipped' | cut -d' ' -f1)
    [ -n "$s" ] || fail "parallel: no final progress line in $e: $(cat "$e")"
    ran=$((ran + 9 - ${s:-0}))
done
[ "$ran" -eq 9 ] || fail "parallel: the two sweeps ran $ran points between them, expected 9"
[ "$(ls "$P/points" | grep -c '\.json$')" -eq 9 ] || fail "parallel: $(ls "$P/points")"
ls "$P/points" | grep -q claim && fail "parallel: a claim left behind: $(ls "$P/points")"
[ "$(grep -c ',ok,' "$P/table.csv")" -eq 9 ] || fail "parallel: table $(cat "$P/table.csv")"
# A stale claim (its process is gone) is taken over.
key=$(sed -n 2p "$S/table.csv" | awk -F, '{print $(NF-1)}')
rm "$S/points/$key.json"
sh -c 'echo $$' >"$S/points/$key.claim"
expect 0 sweep --defaults $QUICK --grid params.M=123.5,870,1300 --grid params.kappa_c=1.25:0.75:2 \
    --out "$S" --quiet
[ -s "$S/points/$key.json" ] || fail "stale claim: the point was not run"
[ -e "$S/points/$key.claim" ] && fail "stale claim: still there"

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
