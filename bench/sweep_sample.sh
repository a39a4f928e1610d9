#!/usr/bin/env bash
# bench/sweep_sample.sh — what the paper's whole parameter sweep costs (issue 11), from a fixed,
# seeded sample of its grid: S in {12,14,16,18} x rho in {18.2,27.3,36.4} x M in 100..2000 step
# 100 x kappa_c in 1..10 step 0.5 (4 x 3 x 20 x 19 = 4560 tuples).
#
# Each sampled tuple is run to its normal stop (examples/progressive.json: periodic stop, rest,
# contact, max_beats or t_end 300) as `archsim run` with --set overrides, on JOBS worker
# processes at once (xargs -P), one OpenBLAS thread each. The summary prints the distribution of
# wall and user-CPU seconds per tuple (median, p90, max), the stop reasons, failures and budget
# ends, the RHS per simulated tau_d, and the extrapolation of the sample's total to the whole
# grid with a 95 % bootstrap interval, from the wall times (on JOBS workers) and from the CPU
# times (two workers on two free cores, whatever JOBS is). A figure, never an assertion.
#
# usage: bench/sweep_sample.sh [--list] [--n N] [--seed SEED] [--jobs J] [--out DIR]
#                              [--wall-budget S] [--archsim PATH] [--set path=value ...]
#   --list          print the sampled tuples (index S rho M kappa_c), one a line, and exit: the
#                   same sample every time for the same N and SEED (other benchmarks reuse it)
#   --n N           sample size (default 40), drawn without replacement
#   --seed SEED     generator seed (default 11)
#   --jobs J        concurrent runs (default 2)
#   --out DIR       results: DIR/points/<index>.json, DIR/summary.txt (default sweep-sample);
#                   a tuple whose result file exists is not run again (resumable)
#   --wall-budget S run.wall_budget per tuple (default 900 s; budget ends are reported)
#   --set p=v       extra overrides for every tuple (e.g. --set numerics.accuracy=fast)
# The generator is a 31-bit LCG in bash arithmetic, so the sample does not depend on the awk or
# python on the machine.
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
n=40 seed=11 jobs=2 out=sweep-sample budget=900 list=0
archsim="$here/build/release/src/cli/archsim"
sets=()
while [ $# -gt 0 ]; do
    case "$1" in
    --list) list=1 ;;
    --n) n=$2; shift ;;
    --seed) seed=$2; shift ;;
    --jobs) jobs=$2; shift ;;
    --out) out=$2; shift ;;
    --wall-budget) budget=$2; shift ;;
    --archsim) archsim=$2; shift ;;
    --set) sets+=(--set "$2"); shift ;;
    -h | --help) sed -n '2,27p' "$0"; exit 0 ;;
    *) echo "sweep_sample.sh: unknown option $1" >&2; exit 2 ;;
    esac
    shift
done

S_vals=(12 14 16 18)
rho_vals=(18.2 27.3 36.4)
total=$((4 * 3 * 20 * 19))
if [ "$n" -lt 1 ] || [ "$n" -gt "$total" ]; then
    echo "sweep_sample.sh: --n must be 1..$total" >&2
    exit 2
fi

# Tuple index i in [0, 4560) in `archsim sweep`'s grid order for the axes S, rho, M, kappa_c
# (kappa_c varies fastest).
tuple() {
    local i=$1 k=$(($1 % 19)) m=$(($1 / 19 % 20)) r=$(($1 / 380 % 3)) s=$(($1 / 1140))
    local kc=$(((2 + k) / 2)).$((((2 + k) % 2) * 5))
    echo "$i ${S_vals[$s]} ${rho_vals[$r]} $(((m + 1) * 100)) $kc"
}

sample() {
    local x=$seed count=0
    declare -A seen=()
    while [ "$count" -lt "$n" ]; do
        x=$(((1103515245 * x + 12345) % 2147483648))
        local i=$(((x >> 8) % total))
        if [ -z "${seen[$i]:-}" ]; then
            seen[$i]=1
            count=$((count + 1))
            tuple "$i"
        fi
    done
}

if [ "$list" = 1 ]; then
    sample
    exit 0
fi

[ -x "$archsim" ] || { echo "sweep_sample.sh: $archsim not built (cmake --build --preset release)" >&2; exit 2; }
mkdir -p "$out/points"
export OPENBLAS_NUM_THREADS=1
sample >"$out/tuples.txt"
{
    echo "sweep sample: n=$n seed=$seed jobs=$jobs wall_budget=$budget extra: ${sets[*]:-none}"
    echo "start $(date -u +%FT%TZ); $(uptime)"
    echo "git $(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo '?')"
} >"$out/run.txt"

t0=$(date +%s.%N)
# One line per tuple: index S rho M kappa_c; each run is skipped if its result exists.
export archsim out budget
setstr=
[ ${#sets[@]} -gt 0 ] && printf -v setstr '%q ' "${sets[@]}"
export setstr
xargs -P "$jobs" -L 1 bash -c '
    i=$0 S=$1 rho=$2 M=$3 kc=$4
    f="$out/points/$i.json"
    [ -s "$f" ] && exit 0
    eval "extra=($setstr)"
    /usr/bin/time -f %U -o "$f.cpu" "$archsim" run "'"$here"'/examples/progressive.json" --quiet \
        --set params.S="$S" --set params.rho="$rho" --set params.M="$M" --set params.kappa_c="$kc" \
        "${extra[@]}" --set run.wall_budget="$budget" --out "$f.part" >/dev/null 2>&1 || true
    [ -s "$f.part" ] && mv "$f.part" "$f"
    [ -s "$f" ] && mv "$f.cpu" "$out/points/$i.cpu"
    exit 0' <"$out/tuples.txt"
t1=$(date +%s.%N)
echo "end $(date -u +%FT%TZ); $(uptime); elapsed $(echo "$t1 - $t0" | bc) s" >>"$out/run.txt"

python3 - "$out" "$jobs" "$total" <<'EOF' | tee "$out/summary.txt"
import json, os, random, statistics, sys
out, jobs, total = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
rows = []
for line in open(os.path.join(out, "tuples.txt")):
    i, S, rho, M, kc = line.split()
    f = os.path.join(out, "points", i + ".json")
    if not os.path.exists(f):
        rows.append(dict(i=i, S=S, rho=rho, M=M, kc=kc, status="missing", stop="-", wall=None))
        continue
    r = json.load(open(f))
    c = r["cost"]
    fc = os.path.join(out, "points", i + ".cpu")
    cpu = float(open(fc).read().split()[-1]) if os.path.exists(fc) else None
    rows.append(dict(i=i, S=S, rho=rho, M=M, kc=kc, status=r["status"], stop=r["stop_reason"],
                     wall=c["wall"], cpu=cpu, rhs=c["rhs_evals"], steps=c["steps"], t=r["t_final"],
                     beats=(r.get("metrics") or {}).get("beats_simulated")))
print(open(os.path.join(out, "run.txt")).read().rstrip())
print(f"{'idx':>5} {'S':>3} {'rho':>5} {'M':>5} {'kc':>4}  {'status':<12} {'stop':<14} {'wall_s':>8} {'cpu_s':>7} {'t':>7} {'beats':>5} {'RHS':>7} {'RHS/tau':>7}")
for r in rows:
    if r["wall"] is None:
        print(f"{r['i']:>5} {r['S']:>3} {r['rho']:>5} {r['M']:>5} {r['kc']:>4}  missing")
        continue
    rpt = r["rhs"] / r["t"] if r["t"] > 0 else float("nan")
    print(f"{r['i']:>5} {r['S']:>3} {r['rho']:>5} {r['M']:>5} {r['kc']:>4}  {r['status']:<12} {r['stop']:<14} "
          f"{r['wall']:8.2f} {(r['cpu'] if r['cpu'] is not None else float('nan')):7.2f} {r['t']:7.1f} {str(r['beats']):>5} {r['rhs']:7d} {rpt:7.1f}")
done = [r for r in rows if r["wall"] is not None]
w = sorted(r["wall"] for r in done)
def pct(v, p):
    k = (len(v) - 1) * p
    lo = int(k); hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)
stops, stats = {}, {}
for r in done:
    stops[r["stop"]] = stops.get(r["stop"], 0) + 1
    stats[r["status"]] = stats.get(r["status"], 0) + 1
print()
print(f"tuples run: {len(done)} of {len(rows)}; status: {stats}; stop reasons: {stops}")
fails = [r for r in done if r["status"] not in ("ok", "wall_budget", "self_contact")]
print(f"failures (status other than ok / self_contact / wall_budget): {len(fails)}; "
      f"budget ends: {stats.get('wall_budget', 0)}; contact ends: {stats.get('self_contact', 0)}")
if w:
    print(f"wall per tuple (s, {jobs} concurrent): median {pct(w, 0.5):.2f}  p90 {pct(w, 0.9):.2f}  "
          f"max {w[-1]:.2f}  mean {statistics.fmean(w):.2f}  sum {sum(w):.1f}")
    cpus = sorted(r["cpu"] for r in done if r["cpu"] is not None)
    if cpus:
        print(f"CPU (user) s per tuple: median {pct(cpus, 0.5):.2f}  p90 {pct(cpus, 0.9):.2f}  "
              f"max {cpus[-1]:.2f}  mean {statistics.fmean(cpus):.2f}  sum {sum(cpus):.1f} "
              f"(wall / CPU {sum(w) / max(sum(cpus), 1e-9):.2f}: the load)")
    tot_rhs = sum(r["rhs"] for r in done); tot_t = sum(r["t"] for r in done)
    print(f"RHS: {tot_rhs} over {tot_t:.1f} tau_d simulated ({tot_rhs / tot_t:.1f} per tau_d); "
          f"wall per RHS {1e3 * sum(w) / tot_rhs:.3f} ms")
    # Whole grid on `jobs` workers: total/jobs x mean wall per tuple; 95 % bootstrap interval
    # of the mean (the sample is a uniform draw without replacement from the grid).
    rng = random.Random(12345)
    means = sorted(statistics.fmean(rng.choices(w, k=len(w))) for _ in range(4000))
    lo, hi = means[int(0.025 * len(means))], means[int(0.975 * len(means)) - 1]
    h = lambda m: m * total / jobs / 3600.0
    print(f"extrapolated whole grid ({total} tuples, {jobs} workers), from wall: {h(statistics.fmean(w)):.2f} h "
          f"(95 % bootstrap interval {h(lo):.2f} .. {h(hi):.2f} h)")
    if len(cpus) == len(w):
        # two workers on two otherwise free cores, whatever --jobs the sample ran with
        cm = sorted(statistics.fmean(rng.choices(cpus, k=len(cpus))) for _ in range(4000))
        h2 = lambda m: m * total / 2 / 3600.0
        print(f"extrapolated whole grid from CPU time (two free cores): {h2(statistics.fmean(cpus)):.2f} h "
              f"(95 % bootstrap interval {h2(cm[int(0.025 * len(cm))]):.2f} .. {h2(cm[int(0.975 * len(cm)) - 1]):.2f} h)")
EOF
