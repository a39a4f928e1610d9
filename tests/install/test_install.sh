#!/bin/sh
# test_install.sh BUILD_DIR SOURCE_DIR CMAKE CC — the installed engine, usable by another program.
#
# Expected outcome (exit 0 when all hold, 1 with a FAIL line for each that does not):
#   - `cmake --install BUILD_DIR --prefix P` puts bin/archsim, bin/archsimd,
#     include/archsim/arch.h, the static engine, lib/pkgconfig/archsim-engine.pc and
#     lib/cmake/archsim/archsimConfig.cmake in P, and no installed .pc/.cmake file names the
#     source or build tree;
#   - the tree still works after it is moved (P is renamed before anything is built from it);
#   - examples/library/beat.c builds with `CC beat.c $(pkg-config --cflags --libs
#     archsim-engine)` and, as a CMake project, with find_package(archsim) and archsim::engine;
#   - both programs run the quick scene to status ok and print the same lines, whose model
#     version is the installed header's ARCH_MODEL_VERSION, and whose steps, samples, t_final
#     and final joint x equal those of the installed `archsim run examples/quick.json` (the same
#     engine code on the same scene, one OpenBLAS thread: bitwise the same run);
#   - the installed archsimd answers --help.
set -u
B=$1
S=$2
CMAKE=$3
CC=$4
NAME=install
. "$S/tests/unit/cli_testlib.sh" # $T (removed on exit), fail, $fails

"$CMAKE" --install "$B" --prefix "$T/stage" >"$T/install.log" 2>&1 ||
    { cat "$T/install.log" >&2; echo "FAIL: cmake --install" >&2; exit 1; }
mv "$T/stage" "$T/prefix"
P=$T/prefix
LIBDIR=$(dirname "$(find "$P" -name libarchsim_engine.a | head -n 1)")
[ -f "$LIBDIR/libarchsim_engine.a" ] || { echo "FAIL: no libarchsim_engine.a in $P" >&2; exit 1; }
for f in bin/archsim bin/archsimd include/archsim/arch.h; do
    [ -f "$P/$f" ] || fail "$f not installed"
done
[ -f "$LIBDIR/pkgconfig/archsim-engine.pc" ] || fail "archsim-engine.pc not installed"
[ -f "$LIBDIR/cmake/archsim/archsimConfig.cmake" ] || fail "archsimConfig.cmake not installed"
leaks=$(grep -l -r -e "$S" -e "$B" "$LIBDIR/pkgconfig" "$LIBDIR/cmake" 2>/dev/null)
[ -z "$leaks" ] || fail "installed files name the source or build tree: $leaks"

# 1. pkg-config and the plain compiler.
PKG_CONFIG_PATH=$LIBDIR/pkgconfig
export PKG_CONFIG_PATH
flags=$(pkg-config --cflags --libs archsim-engine) || fail "pkg-config archsim-engine"
# shellcheck disable=SC2086 # the flags are words
"$CC" -std=c17 -o "$T/beat-pc" "$S/examples/library/beat.c" $flags 2>"$T/cc.err" ||
    fail "cc with pkg-config flags ($flags): $(cat "$T/cc.err")"

# 2. A CMake project with find_package(archsim).
"$CMAKE" -S "$S/examples/library" -B "$T/beat-cmake" -DCMAKE_PREFIX_PATH="$P" \
    -DCMAKE_C_COMPILER="$CC" -DCMAKE_BUILD_TYPE=Release >"$T/cmake.log" 2>&1 &&
    "$CMAKE" --build "$T/beat-cmake" >>"$T/cmake.log" 2>&1 ||
    fail "CMake project with find_package(archsim): $(tail -n 20 "$T/cmake.log")"

for v in pc cmake; do
    exe=$T/beat-pc
    [ "$v" = cmake ] && exe=$T/beat-cmake/beat
    [ -x "$exe" ] || continue
    "$exe" >"$T/out-$v" 2>"$T/err-$v" || fail "beat ($v) exit $?: $(cat "$T/err-$v")"
    grep -qx 'status ok' "$T/out-$v" || fail "beat ($v): no 'status ok' in $(cat "$T/out-$v")"
done
if [ -s "$T/out-pc" ] && [ -s "$T/out-cmake" ]; then
    cmp -s "$T/out-pc" "$T/out-cmake" ||
        fail "the two builds print different runs: $(diff "$T/out-pc" "$T/out-cmake")"
fi

# 3. The same scene through the installed CLI: the same run.
if [ -s "$T/out-pc" ]; then
    "$P/bin/archsim" run "$S/examples/quick.json" --quiet --out "$T/quick.json" 2>"$T/run.err" ||
        fail "installed archsim run: $(cat "$T/run.err")"
    hv=$(sed -n 's/^#define ARCH_MODEL_VERSION \([0-9]*\).*/\1/p' "$P/include/archsim/arch.h")
    val() { sed -n "s/^$1 //p" "$T/out-pc"; }
    json() { grep -o "\"$1\":[^,}]*" "$T/quick.json" | head -n 1 | sed 's/^[^:]*://'; }
    [ -n "$hv" ] && [ "$(val model_version)" = "$hv" ] ||
        fail "model_version $(val model_version), installed header says '$hv'"
    [ "$(json model_version)" = "$hv" ] || fail "archsim run model_version $(json model_version)"
    [ "$(val steps)" = "$(json steps)" ] || fail "steps $(val steps), archsim run $(json steps)"
    [ "$(val stop_reason)" = "$(json stop_reason | tr -d '"')" ] ||
        fail "stop_reason $(val stop_reason), archsim run $(json stop_reason)"
    n=$(grep -o '"t":\[[^]]*\]' "$T/quick.json" | tr ',' '\n' | wc -l)
    [ "$(val samples)" = "$n" ] || fail "samples $(val samples), archsim run $n"
    x=$(grep -o '"x0":\[[^]]*\]' "$T/quick.json" | sed 's/.*,//; s/\]//')
    awk -v a="$(val x0_final)" -v b="$x" -v t="$(val t_final)" -v u="$(json t_final)" \
        'BEGIN { exit !(a + 0 == b + 0 && t + 0 == u + 0) }' ||
        fail "x0_final $(val x0_final) / t_final $(val t_final), archsim run $x / $(json t_final)"
fi

"$P/bin/archsimd" --help >/dev/null 2>&1 || fail "installed archsimd --help"

[ "$fails" -eq 0 ] || exit 1
echo "ok: installed, built both ways, same run as archsim ($(tr '\n' ' ' <"$T/out-pc"))"
