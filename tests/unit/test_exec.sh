#!/bin/sh
# test_exec.sh ARCHSIM — the process pool (src/exec) behaves the same for `archsim sweep` and
# `archsim study accuracy` on a signal. Expected: SIGTERM to the parent while two runs that
# cannot end by themselves are in progress ends it with exit 15 (canceled; waited for up to
# 120 s, a hang guard, and the time it took printed); the sweep still writes its table, with
# the two running points "canceled" and no result file for them; the study reports the
# interruption; neither leaves a worker process behind.
set -u
A=$1
NAME=exec
. "$(dirname "$0")/cli_testlib.sh"
LONG="--set numerics.Q=20 --set numerics.head_nf=2 --set numerics.head_nq=4 --set run.t_end=100000 --set run.stop_when_periodic=false --set run.max_beats=0"

# interrupt CMD...: start archsim CMD in the background, wait until it has two worker children
# (forked after the pool installed its SIGINT/SIGTERM handler, which they inherit: a signal from
# here on is caught, however slowly they start their runs), send SIGTERM to it, and wait for it
# (120 s at most); sets rc.
interrupt() {
    "$A" "$@" >"$T/out" 2>"$T/err" &
    pid=$!
    i=0
    while [ "$(pgrep -P "$pid" | wc -l)" -lt 2 ] && [ $i -lt 600 ]; do
        sleep 0.1
        i=$((i + 1))
    done
    [ "$(pgrep -P "$pid" | wc -l)" -ge 2 ] || fail "$1: two workers never started: $(cat "$T/err")"
    kids=$(pgrep -P "$pid" | tr '\n' ' ')
    sleep 0.5 # lets the runs get under way; nothing below depends on it
    kill -TERM "$pid"
    if ! ended "$pid" 120; then
        fail "$1: still running 120 s after SIGTERM"
        kill -KILL $kids 2>/dev/null # no endless worker left behind
    fi
    wait "$pid"
    rc=$?
    echo "$1: stopped about $waited s after SIGTERM" >&2
    for k in $kids; do
        kill -0 "$k" 2>/dev/null && fail "$1: worker $k still running after the parent ended"
    done
}

interrupt sweep --defaults $LONG --grid run.output_dt=0.1,0.2,0.3,0.4 --jobs 2 --quiet --out "$T/sw"
[ "$rc" -eq 15 ] || fail "sweep: exit $rc, expected 15; stderr: $(cat "$T/err")"
[ -s "$T/sw/table.csv" ] || fail "sweep: no table.csv"
n=$(grep -c ',canceled,' "$T/sw/table.csv")
[ "$n" -eq 2 ] || fail "sweep: $n canceled rows, expected 2: $(cat "$T/sw/table.csv")"
n=$(ls "$T/sw/points" 2>/dev/null | wc -l)
[ "$n" -eq 0 ] || fail "sweep: $n point results stored, expected none"

interrupt study accuracy --defaults $LONG --q 20,40 --ref-q 60 --head 2:4 --ref-head 2:4 \
    --eps 0.01 --rtol 1e-3 --ref-rtol 1e-3 --t-end 100000 --jobs 2 --quiet --out "$T/st"
[ "$rc" -eq 15 ] || fail "study: exit $rc, expected 15; stderr: $(cat "$T/err")"
grep -q 'interrupted' "$T/err" || fail "study: no interruption message: $(cat "$T/err")"

[ "$fails" -eq 0 ] && echo "test_exec: all passed"
[ "$fails" -eq 0 ]
