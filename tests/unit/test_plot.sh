#!/bin/sh
# test_plot.sh ARCHSIM — `archsim plot` and `archsim export` on a short real run: files written,
# SVGs whole, CSV shapes, and the documented exit codes for bad usage and bad input.
set -u
A=$1
NAME=plot
. "$(dirname "$0")/cli_testlib.sh"

# A short run: 21 samples of the default scene at the fast preset, Q = 40 (no complete beat yet).
expect 0 run --defaults --quiet --set numerics.accuracy=fast --set run.t_end=1 --set run.output_dt=0.05 --out "$T/r.json"
expect 0 plot "$T/r.json" "$T/pics"
for f in waveform track limit_cycle kymograph; do
    s="$T/pics/$f.svg"
    [ -s "$s" ] || { fail "$f.svg missing"; continue; }
    head -c 5 "$s" | grep -q '^<svg ' || fail "$f.svg does not start with <svg"
    tail -n 1 "$s" | grep -q '^</svg>$' || fail "$f.svg does not end with </svg>"
done
[ -s "$T/out" ] && fail "plot wrote to stdout"

expect 0 export "$T/r.json" "$T/csv"
n=$(wc -l <"$T/csv/waveform.csv")
[ "$n" -eq $((1 + 21 * 41)) ] || fail "waveform.csv has $n lines, expected $((1 + 21 * 41))"
head -n 1 "$T/csv/waveform.csv" | grep -qx 't_tau_d,s_L,x_L,y_L,theta_rad,kappa_per_L,m_dimensionless' ||
    fail "waveform.csv header: $(head -n 1 "$T/csv/waveform.csv")"
n=$(wc -l <"$T/csv/curvature.csv")
[ "$n" -eq 42 ] || fail "curvature.csv has $n lines, expected 42"
n=$(wc -l <"$T/csv/metrics.csv")
[ "$n" -eq 2 ] || fail "metrics.csv has $n lines, expected 2"
grep -q '^0,none,t_end,' "$T/csv/metrics.csv" || fail "metrics.csv row: $(tail -n 1 "$T/csv/metrics.csv")"
# No complete beat yet: beats.csv is its header alone (rows are checked in test_analysis).
n=$(wc -l <"$T/csv/beats.csv")
[ "$n" -eq 1 ] || fail "beats.csv has $n lines, expected 1"
head -n 1 "$T/csv/beats.csv" | grep -qx 'beat,t_end_tau_d,beat_period_tau_d,window_beats,period_tau_d,frequency_per_tau_d,vsl_per_beat_L,amplitude_L,periodicity_residual_rad,period_change' ||
    fail "beats.csv header: $(head -n 1 "$T/csv/beats.csv")"

# The result can come from stdin.
"$A" export - "$T/csv2" <"$T/r.json" 2>"$T/err" || fail "export from stdin: $(cat "$T/err")"
cmp -s "$T/csv/metrics.csv" "$T/csv2/metrics.csv" || fail "export from stdin differs"

# Errors: usage 2, unreadable input 3, malformed result 2, unwritable directory 3.
expect 2 plot
expect 2 plot "$T/r.json"
expect 2 export "$T/r.json" "$T/a" "$T/b"
expect 2 plot --frob "$T/r.json" "$T/pics"
expect 0 help plot
expect 3 plot "$T/missing.json" "$T/pics"
printf '{"samples": 3' >"$T/bad.json"
expect 2 plot "$T/bad.json" "$T/pics"
printf '{"status": "ok"}' >"$T/bad2.json"
expect 2 export "$T/bad2.json" "$T/csv"
: >"$T/file"
expect 3 plot "$T/r.json" "$T/file/sub"

[ "$fails" -eq 0 ] && echo "test_plot: all checks passed"
exit $((fails != 0))
