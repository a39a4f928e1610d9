# cli_testlib.sh — sourced by the shell tests of archsim (test_plot.sh, test_sweep.sh, …) after
# they set A (the archsim binary) and NAME: a temporary directory $T removed on exit, a failure
# counter, the expect helper, and catching / ended for the tests that signal a running archsim.
T=$(mktemp -d "${TMPDIR:-/tmp}/archsim-$NAME.XXXXXX")
trap 'rm -rf "$T"' EXIT
fails=0
fail() {
    fails=$((fails + 1))
    echo "FAIL: $*" >&2
}
# expect CODE ARGS...: exit code of archsim ARGS (stdout in $T/out, stderr in $T/err).
expect() {
    code=$1; shift
    "$A" "$@" >"$T/out" 2>"$T/err"
    rc=$?
    [ "$rc" -eq "$code" ] || fail "archsim $* : exit $rc, expected $code; stderr: $(cat "$T/err")"
}
# catching PID: wait (60 s at most) until process PID has installed its SIGINT and SIGTERM
# handlers (SigCgt in /proc/PID/status: SIGINT is bit 1, SIGTERM bit 14), so that a signal sent
# next is caught rather than fatal however slowly the process starts (a sanitizer build on a
# loaded machine). Returns 1 if it never does or has ended.
catching() {
    _n=0
    while [ "$_n" -lt 600 ] && kill -0 "$1" 2>/dev/null; do
        grep -q '^State:[[:space:]]*Z' "/proc/$1/status" 2>/dev/null && return 1
        _m=$(sed -n 's/^SigCgt:[[:space:]]*//p' "/proc/$1/status" 2>/dev/null)
        _m=${_m#"${_m%????}"}
        [ -n "$_m" ] && [ $((0x$_m & 0x4002)) -eq $((0x4002)) ] && return 0
        sleep 0.1
        _n=$((_n + 1))
    done
    return 1
}
# ended PID SECONDS: wait until process PID (a child of this shell) has ended, SECONDS at the
# most (a bound that only catches a hang: make it generous); if it has not, kill it and return
# 1. Sets waited to the whole seconds it took (a measurement, printed by the caller).
ended() {
    _t0=$(date +%s)
    _n=0
    while kill -0 "$1" 2>/dev/null && [ "$_n" -lt $(($2 * 10)) ]; do
        sleep 0.1
        _n=$((_n + 1))
    done
    waited=$(($(date +%s) - _t0))
    if kill -0 "$1" 2>/dev/null; then
        kill -KILL "$1" 2>/dev/null
        return 1
    fi
    return 0
}
