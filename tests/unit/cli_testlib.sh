# cli_testlib.sh — sourced by the shell tests of archsim (test_plot.sh, test_sweep.sh) after
# they set A (the archsim binary) and NAME: a temporary directory $T removed on exit, a failure
# counter and the expect helper.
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
