#!/usr/bin/env bash
# Instructions per RHS evaluation of each configuration of bench_effects, counted by callgrind
# (repeatable whatever else the machine is doing): (Ir of 30 RHS - Ir of 10 RHS) / 20, so the
# set-up (head operators, their factorisation) cancels. Usage: bench/effects_instructions.sh [BENCH]
set -euo pipefail
B=${1:-build/release/bench/bench_effects}
command -v valgrind >/dev/null || { echo "valgrind is needed" >&2; exit 1; }
export OPENBLAS_NUM_THREADS=1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
ir() { valgrind --tool=callgrind --callgrind-out-file="$T/cg" "$B" --rhs "$1" "$2" >"$T/name" 2>"$T/log";
       grep -oE 'Collected : [0-9]+' "$T/log" | grep -oE '[0-9]+'; }
printf '| configuration | instructions per RHS | ratio |\n|---|---|---|\n'
base=""
for c in 0 1 2 3 4 5 6 7 8 9 10; do
  a=$(ir "$c" 10) || break
  b=$(ir "$c" 30)
  name=$(cut -d: -f1 "$T/name")
  per=$(( (b - a) / 20 ))
  [[ -z $base ]] && base=$per
  printf '| %s | %d | %.2f |\n' "$name" "$per" "$(echo "$per / $base" | bc -l)"
done
