#!/bin/sh
# test_cli.sh ARCHSIM SOURCE_DIR — exit codes and messages of the archsim command line.
# Every check prints what it expected and what it got; the script fails if any check failed.
set -u
A=$1
SRC=$2
NAME=cli
. "$(dirname "$0")/cli_testlib.sh" # $T, fail, catching, ended (its expect is replaced below)
checks=0

# expect CODE STDERR_SUBSTRING [STDIN_TEXT] -- ARGS...: run archsim, check exit code and stderr.
expect() {
    code=$1; msg=$2; input=$3; shift 4
    checks=$((checks + 1))
    printf '%s' "$input" | "$A" "$@" >"$T/out" 2>"$T/err"
    rc=$?
    if [ "$rc" -ne "$code" ]; then
        fail "archsim $* : exit $rc, expected $code; stderr: $(cat "$T/err")"
    elif [ -n "$msg" ] && ! grep -qF -- "$msg" "$T/err"; then
        fail "archsim $* : stderr lacks '$msg'; got: $(cat "$T/err")"
    fi
}

# Usage and dispatch.
expect 2 "usage: archsim COMMAND" "" --
expect 2 "archsim: unknown command 'frob' (try 'archsim help')" "" -- frob
expect 0 "" "" -- help
grep -q "^  run " "$T/out" || fail "help lists no run"
grep -q "^   13  run ended: step budget" "$T/out" || fail "help lacks the exit code table"
# docs/cli.md lists every exit code that `archsim help` prints.
for code in $(sed -n 's/^ *\([0-9][0-9]*\)  .*/\1/p' "$T/out"); do
    checks=$((checks + 1))
    grep -q "^| $code |" "$SRC/docs/cli.md" || fail "docs/cli.md lacks exit code $code"
done
expect 0 "" "" -- --help
expect 0 "" "" -- help run
grep -q "^usage: archsim run" "$T/out" || fail "help run prints no usage"
expect 2 "archsim: help: unknown command 'nope'" "" -- help nope
expect 0 "" "" -- version
grep -q "^archsim [0-9]" "$T/out" && grep -q "^model version [0-9]" "$T/out" || fail "version output: $(cat "$T/out")"
expect 2 "version: takes no arguments" "" -- version extra

# Input errors.
expect 3 "archsim: $T/missing.json: No such file or directory" "" -- run "$T/missing.json"
expect 3 "archsim: $T/missing.json: No such file or directory" "" -- scene "$T/missing.json"
printf '{"params":{"S":18,}}' >"$T/bad.json"
expect 2 "archsim: $T/bad.json: invalid JSON at line 1" "" -- run "$T/bad.json"

# Bad scenes on stdin: exact message lines.
expect 2 "archsim: params.S: must be a finite number in (0, 100]" '{"params":{"S":0}}' -- run
expect 2 "archsim: params.kappa: unknown key; allowed: S, rho, M, kappa_c" '{"params":{"kappa":1}}' -- run -
expect 2 "archsim: parms: unknown section; allowed: params, effects, numerics, run, units, initial" '{"parms":{}}' -- scene
expect 2 "archsim: stdin: duplicate key at line 1" '{"run":{"t_end":1,"t_end":2}}' -- run
expect 2 "archsim: numerics.Q: ell*Q must be an integer" '{"numerics":{"Q":30}}' -- run
expect 2 "archsim: effects.head: must be one of \"ellipsoid\", \"none\" (got \"ball\")" '{"effects":{"head":"ball"}}' -- run
expect 2 "archsim: initial.theta[1]: must be a number (got string)" '{"initial":{"theta":[1,"a"]}}' -- scene
expect 2 "archsim: stdin: invalid JSON" '{"params":{"S":NaN}}' -- run
expect 2 "a scene must be a JSON object (got array)" '[1]' -- scene

# --set parsing.
expect 2 "archsim: --set: expected path=value" "" -- scene --defaults --set params.S
expect 2 "archsim: --set needs a value" "" -- run --defaults --set
expect 2 "archsim: params.nope: unknown key; allowed: S" "" -- run --defaults --set params.nope=1
expect 2 "archsim: nope: unknown section" "" -- run --defaults --set nope.S=1
expect 2 "archsim: params.S: value \"abc\" is not JSON" "" -- run --defaults --set params.S=abc
expect 2 "archsim: params.S: must be a number (got string)" "" -- run --defaults --set 'params.S="18"'
expect 2 "archsim: effects.head: must be one of" "" -- run --defaults --set effects.head=sphere
expect 2 "archsim: numerics.Q: must be an integer (got 40.5)" "" -- scene --defaults --set numerics.Q=40.5
expect 2 "archsim: params.S: must be a finite number in (0, 100]" '{}' -- scene --set params.S=-1
expect 0 "" "" -- scene --defaults --set params.kappa_c=2.5 --set=effects.head=none --canonical
grep -qF '"kappa_c":2.5,' "$T/out" && grep -qF '"head":"none"' "$T/out" || fail "--set not applied: $(cat "$T/out")"
expect 0 "" '{"params":{"kappa_c":1.50}}' -- scene --canonical
cp "$T/out" "$T/c1"
expect 0 "" '{"params":{"kappa_c":15e-1}}' -- scene --canonical
cmp -s "$T/out" "$T/c1" || fail "canonical text depends on spelling"
expect 0 "" "" -- scene --defaults --key
k1=$(cat "$T/out")
expect 0 "" "" -- scene --defaults --key --set params.rho=30
k2=$(cat "$T/out")
[ ${#k1} -eq 64 ] && [ "$k1" != "$k2" ] || fail "keys: '$k1' '$k2'"
expect 0 "" "" -- scene "$SRC/examples/quick.json"
grep -q '"Q": 20,' "$T/out" || fail "scene quick.json: $(cat "$T/out")"
expect 2 "scene: --canonical and --key exclude each other" "" -- scene --defaults --canonical --key

# Option errors of run.
expect 2 "run: unknown option --frob" "" -- run --defaults --frob
expect 2 "run: more than one scene" "" -- run a.json b.json
expect 2 "run: give a scene or --defaults, not both" "" -- run a.json --defaults
expect 2 "--out needs a value" "" -- run --defaults --out
expect 2 "fields: unexpected argument --bogus" "" -- fields --bogus

# Outputs: nothing partial is left behind.
expect 3 "archsim: $T/no/dir/r.json: No such file or directory" "" -- run "$SRC/examples/quick.json" --out "$T/no/dir/r.json"
expect 2 "params.S" '{"params":{"S":0}}' -- run --out "$T/r.json"
[ -e "$T/r.json" ] && fail "a bad scene left $T/r.json"

# A run: the exit code is the one of the status written into the result.
code_of() {
    case $1 in
    ok) echo 0 ;; cvode) echo 10 ;; singular) echo 11 ;; nonfinite) echo 12 ;;
    step_budget) echo 13 ;; wall_budget) echo 14 ;; canceled) echo 15 ;;
    self_contact) echo 16 ;; internal | nomem) echo 17 ;; *) echo 99 ;;
    esac
}
status_of() {
    sed -n 's/.*"status":"\([a-z_]*\)".*/\1/p' "$1" | head -n 1
}
checks=$((checks + 1))
"$A" run "$SRC/examples/quick.json" --set run.t_end=0.3 --out "$T/r.json" --quiet 2>"$T/err"
rc=$?
if [ ! -s "$T/r.json" ]; then
    fail "run wrote no result (exit $rc): $(cat "$T/err")"
else
    st=$(status_of "$T/r.json")
    [ "$(code_of "$st")" -eq "$rc" ] || fail "run exit $rc but status '$st'"
    tail -c 1 "$T/r.json" | od -c | grep -q '\\n' || fail "result lacks a final newline"
fi
ls "$T" | grep -q '\.tmp\.' && fail "temporary left behind: $(ls "$T")"

# An output that is a FIFO or a device (/dev/null) is written in place: renaming a temporary onto
# it would replace it by a regular file (as root, /dev/null itself). A reader of the FIFO gets the
# whole result and the FIFO is still one afterwards.
mkfifo "$T/fifo"
cat "$T/fifo" >"$T/fifo.out" &
catpid=$!
expect 0 "" "" -- run "$SRC/examples/quick.json" --set run.t_end=0.3 --out "$T/fifo" --quiet
if [ -p "$T/fifo" ]; then
    wait "$catpid"
    grep -q '"status":"ok"' "$T/fifo.out" || fail "the FIFO's reader got no result"
else
    kill "$catpid" 2>/dev/null
    fail "--out onto a FIFO replaced it by a regular file"
fi

# Step budget: a stop rule, exit 13 (when the engine can run at all).
checks=$((checks + 1))
"$A" run "$SRC/examples/quick.json" --set run.max_steps=5 --out "$T/s.json" --quiet 2>"$T/err"
rc=$?
st=$(status_of "$T/s.json")
if [ "$st" != internal ]; then
    [ "$rc" -eq 13 ] && [ "$st" = step_budget ] || fail "max_steps=5: exit $rc, status '$st'"
fi

# A run past its contacts (run.stop_on_contact = false) ends ok and its closing line says when
# the contact began and how long it lasted; the same scene with the stop ends self_contact (16).
# (18, 36.4, 2000, 10) at Q = 20 crosses itself near t = 4.35.
CROSS="--defaults --set params.M=2000 --set params.kappa_c=10 --set numerics.accuracy=custom
 --set numerics.Q=20 --set numerics.head_nf=2 --set numerics.head_nq=4 --set run.t_end=6
 --set run.output_dt=0.5"
expect 16 "run ended with self_contact at t = 4.35" "" -- run $CROSS --out "$T/x1.json"
expect 0 "ok (t_end): t = 6," "" -- run $CROSS --set run.stop_on_contact=false --out "$T/x2.json"
grep -q "; in contact from t = 4.35.* entries, [0-9]* steps)" "$T/err" ||
    fail "a run past contact does not say so: $(cat "$T/err")"
expect 0 "" "" -- run "$SRC/examples/quick.json" --set run.t_end=0.3 --out "$T/x3.json"
grep -q "in contact" "$T/err" && fail "a run without contact mentions one: $(cat "$T/err")"

# SIGINT cancels through the progress callback and still writes the partial result. The run is
# made endless (no periodic stop, no beat limit, t_end 1e5) so that it cannot end before the
# signal, however fast the engine is; the signal goes once archsim has its handlers installed
# (catching), however slowly it starts, and the run must then stop (ended: 60 s, a hang guard).
ENDLESS="--set run.stop_when_periodic=false --set run.max_beats=0 --set run.t_end=100000"
# signal_run SIG OUT: run the endless scene into OUT, send SIG once caught; sets rc.
signal_run() {
    checks=$((checks + 1))
    "$A" run "$SRC/examples/progressive.json" $ENDLESS --out "$2" --quiet 2>"$T/err" &
    pid=$!
    catching "$pid" || fail "$1: archsim run never caught SIGINT and SIGTERM: $(cat "$T/err")"
    sleep 0.5 # lets the run get under way; nothing below depends on it
    kill -"$1" "$pid" 2>/dev/null
    ended "$pid" 60 || fail "$1: archsim run still running 60 s after the signal"
    wait "$pid"
    rc=$?
    echo "$1: archsim run stopped after about $waited s" >&2
}
signal_run INT "$T/c.json"
st=$(status_of "$T/c.json")
if [ "$st" != internal ]; then
    [ "$rc" -eq 15 ] && [ "$st" = canceled ] || fail "SIGINT: exit $rc, status '$st': $(cat "$T/err")"
fi

# SIGTERM (kill, scancel, a batch time limit) does the same.
signal_run TERM "$T/t.json"
st=$(status_of "$T/t.json")
if [ "$st" != internal ]; then
    [ "$rc" -eq 15 ] && [ "$st" = canceled ] || fail "SIGTERM: exit $rc, status '$st': $(cat "$T/err")"
fi
ls "$T"/t.json.tmp.* >/dev/null 2>&1 && fail "SIGTERM left a temporary file"

echo "$checks checks, $fails failed" >&2
[ "$fails" -eq 0 ]
