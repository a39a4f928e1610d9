#!/usr/bin/env bash
# test_slurm.sh ARCHSIM SOURCE_DIR [sweep|daemon|restart|timeout] — `archsim sweep --slurm` and
# `archsimd --executor slurm` (as `archsim serve`) against a real single-node Slurm
# that this test starts itself (scripts/slurm-local.sh, MaxArraySize 3) and always stops.
# Tiny scenes (Q = 20, a 4-point head, t_end = 2).
#
# Expected outcome (each a FAIL line when not met; exit 1 if any):
#   1. a 2 x 3 grid, --slurm-throttle 2: exit 0, the merge job's id on stdout; two arrays of 3
#      tasks (6 points > MaxArraySize 3) with ArrayTaskThrottle=2 in Slurm's own record; six
#      shards; DIR/table.csv with six `ok` rows in grid order whose keys are `archsim scene --key`
#      of the same overrides; the lab database holds the six results. This needs the merge job
#      to run after the arrays: without the dependency it finds no shards and the rows say
#      `missing`.
#   2. the same command again submits nothing ("6 stored already", no new run directory); a grid
#      extended by one M value and one invalid kappa_c submits only the three new valid points.
#   3. a task killed by scancel: its row is `canceled` (its partial result stored) and names
#      Slurm's CANCELLED; the other point of that array is `ok`.
#   4. a failed second sbatch (injected by a wrapper in front of the real sbatch, once a task of
#      the first array has written its shard): exit 1, the first array canceled in Slurm (gone
#      from the queue), the run directory removed with the tasks' logs and shards.
#   5. no sbatch on PATH, and a cluster that is down: exit 1, a message saying which, nothing
#      written.
# With `daemon` (ctest slurm_daemon), instead:
#   8. three jobs POSTed to `archsim serve --executor slurm` run as Slurm array tasks (each in a
#      task log), end COMPLETE, their results are served (GET /v1/results/KEY 200, status ok),
#      and the same scene again is a cache hit (200, COMPLETE);
#   9. a job whose task is killed with scancel ends CANCELED; a job canceled over HTTP
#      (POST /v1/jobs/ID:cancel, 202) ends CANCELED and its Slurm task is CANCELLED.
# With `restart` (ctest slurm_restart), instead:
#  10. a running job's progress is served from its Slurm task (GET /v1/jobs/ID: progress.t > 0
#      and growing);
#  11. after `kill -9` of the daemon, a restart adopts what it had submitted: a job still running
#      in Slurm stays RUNNING with the same task and attempts 1 (its progress moves on, and a
#      cancel over HTTP then scancels that task), even when the daemon died before recording
#      the array's id (DIR/batches/SEQ.array removed: found by its job name); a job whose task
#      ended by itself while no daemon ran (its scene's 30 s wall budget) ends NUMERICAL_ERROR
#      wall_budget with its partial result served; a task still PENDING at the kill and
#      scancel'ed meanwhile ends CANCELED; every job ran as one Slurm task at most (the pending
#      one never ran), attempts stayed 1 and nothing was requeued; no ledger file is left.
# With `timeout` (ctest slurm_timeout, label slow: Slurm's time limits are whole minutes and it
# looks at them every 30 s, so this takes 60-100 s), instead:
#   6. a point that cannot end by itself under --slurm-time 1: Slurm ends it (TIMEOUT), its row is
#      `canceled` with the partial run's metrics (beats_simulated > 0) and names TIMEOUT;
#   7. a daemon job likewise ends SYSTEM_ERROR with error code slurm_timeout, and its partial
#      result (status canceled) is served under its key.
# SKIP (exit 77) when not root or when the Slurm or munge binaries are missing
# (scripts/install-deps.sh installs them).
# Nothing here assumes a speed (the daemon runs under TSan in ctest's tsan preset): every wait
# polls a state (a job's, a task's, a file's) with a generous timeout.
set -u
A=$1
SRC=$2
MODE=${3:-sweep}
SCRIPT=$SRC/scripts/slurm-local.sh
export PATH=$PATH:/usr/sbin:/sbin
if [[ $(id -u) -ne 0 ]]; then echo "SKIP: needs root (slurmd)"; exit 77; fi
for b in munged slurmctld slurmd sbatch scontrol squeue scancel sinfo; do
  command -v "$b" >/dev/null 2>&1 || { echo "SKIP: $b not installed (apt-get install slurm-wlm munge, or scripts/install-deps.sh)"; exit 77; }
done
T=$(mktemp -d "${TMPDIR:-/tmp}/archsim-slurm.XXXXXX")
C=$T/cluster
trap '"$SCRIPT" stop "$C"; rm -rf "$T"' EXIT
fails=0
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }
fail() { fails=$((fails + 1)); echo "FAIL: $*" >&2; }
# expect CODE ARGS...: exit code of archsim ARGS (stdout in $T/out, stderr in $T/err).
expect() {
  local code=$1; shift
  "$A" "$@" >"$T/out" 2>"$T/err"
  local rc=$?
  [[ $rc -eq $code ]] || fail "archsim $* : exit $rc, expected $code; stderr: $(cat "$T/err")"
}
t0=$(date +%s.%N)
"$SCRIPT" start "$C" --max-array-size 3 || { echo "FAIL: the cluster did not start"; exit 1; }
t1=$(date +%s.%N)
echo "cluster up in $(secs $t0 $t1) s"
export SLURM_CONF=$C/slurm.conf
QUICK="--set numerics.Q=20 --set numerics.head_nf=2 --set numerics.head_nq=4 --set run.t_end=2"
S=$T/sw
LAB=$T/lab.db
ENDLESS="--set numerics.Q=20 --set numerics.head_nf=2 --set numerics.head_nq=4 --set run.output_dt=10 --set run.stop_when_periodic=false --set run.max_beats=0"

# The daemon with the Slurm executor (`archsim serve` is archsimd; its tasks run this archsim).
D=$T/daemon
daemon_start() { # extra flags...
  mkdir -p "$D"
  "$A" serve --listen 127.0.0.1:0 --port-file "$D/port" --db "$D/jobs.db" --executor slurm \
    --slurm-dir "$D/slurm" "$@" 2>"$D/log" &
  DPID=$!
  for _ in $(seq 1 600); do [[ -s $D/port ]] && break; sleep 0.1; done # 60 s
  [[ -s $D/port ]] || { fail "daemon did not start: $(cat "$D/log")"; return 1; }
  URL=http://127.0.0.1:$(cat "$D/port")
}
daemon_stop() {
  kill -TERM "$DPID" 2>/dev/null
  wait "$DPID"
  local rc=$?
  [[ $rc -eq 0 ]] || fail "daemon exit $rc: $(tail -n 5 "$D/log")"
}
# post BODY: sets CODE and BODY_OUT (and JOB, KEY from it).
post() {
  CODE=$(curl -s -o "$T/body" -w '%{http_code}' -X POST -H 'Content-Type: application/json' \
    -d "$1" "$URL/v1/jobs")
  BODY_OUT=$(cat "$T/body")
  JOB=$(grep -o '"id":[0-9]*' "$T/body" | head -n 1 | cut -d: -f2)
  KEY=$(grep -o '"key":"[0-9a-f]*"' "$T/body" | head -n 1 | cut -d'"' -f4)
}
job_field() { # ID FIELD: the value of "FIELD":"..." in GET /v1/jobs/ID
  curl -s "$URL/v1/jobs/$1" | grep -o "\"$2\":\"[A-Za-z_]*\"" | head -n 1 | cut -d'"' -f4
}
wait_state() { # ID STATE SECONDS
  local st=""
  for _ in $(seq 1 $(($3 * 4))); do
    st=$(job_field "$1" state)
    [[ $st == "$2" ]] && return 0
    case $st in COMPLETE | NUMERICAL_ERROR | SYSTEM_ERROR | CANCELED) break ;; esac
    sleep 0.25
  done
  fail "job $1 is $st, expected $2: $(curl -s "$URL/v1/jobs/$1")"
  return 1
}
wait_log() { # FILE-GLOB TEXT: until a task log holds TEXT (120 s)
  for _ in $(seq 1 480); do
    grep -qs "$2" $1 && return 0
    sleep 0.25
  done
  fail "no '$2' in $1"
  return 1
}
TINY='"numerics":{"Q":20,"head_nf":2,"head_nq":4},"run":{"t_end":2}'
FOREVER='"numerics":{"Q":20,"head_nf":2,"head_nq":4},"run":{"t_end":100000,"output_dt":10,"stop_when_periodic":false,"max_beats":0}'

if [[ $MODE == timeout ]]; then
  # 6. The time limit: SIGTERM from Slurm, the partial result stored, TIMEOUT in the row; the
  # daemon's job (7.) runs meanwhile.
  daemon_start --slurm-time 1 || exit 1
  post "{$FOREVER}"
  [[ $CODE == 202 ]] || fail "POST: $CODE $BODY_OUT"
  DJOB=$JOB DKEY=$KEY
  expect 0 sweep --defaults $ENDLESS --grid run.t_end=20,100000 --slurm --slurm-time 1 \
    --slurm-wait --out "$S" --db "$LAB"
  row=$(sed -n 3p "$S/table.csv")
  case "$row" in
  100000,canceled,*",canceled,"*"Slurm task "*"_1: TIMEOUT"*) ;;
  *) fail "timeout row: '$row'" ;;
  esac
  beats=$(echo "$row" | awk -F, '{print $11}')
  [[ -n $beats && $beats -gt 0 ]] || fail "timeout row has no beats simulated: '$row'"
  sed -n 2p "$S/table.csv" | grep -q '^20,t_end,.*,ok,' || fail "ok row: $(sed -n 2p "$S/table.csv")"
  # 7. The daemon's job past its time limit: SYSTEM_ERROR slurm_timeout, the partial result kept.
  wait_state "$DJOB" SYSTEM_ERROR 200
  [[ $(job_field "$DJOB" code) == slurm_timeout ]] || fail "job $DJOB: $(curl -s "$URL/v1/jobs/$DJOB")"
  curl -s "$URL/v1/results/$DKEY" | grep -q '"status":"canceled"' ||
    fail "no partial result for $DKEY: $(curl -s "$URL/v1/results/$DKEY" | head -c 300)"
  daemon_stop
  echo "time-limit cases in $(secs $t1 "$(date +%s.%N)") s"
  [[ $fails -eq 0 ]] || { echo "$fails failure(s)"; exit 1; }
  echo "ok"
  exit 0
fi

job_num() { # ID FIELD: the number in "FIELD":N of GET /v1/jobs/ID
  curl -s "$URL/v1/jobs/$1" | grep -o "\"$2\":[0-9.e+-]*" | head -n 1 | cut -d: -f2
}
task_of() { # JOB: the Slurm task (ARRAY_TASK) whose log names the job
  basename "$(grep -ls "job $1: key" "$D"/slurm/logs/*_*.out | head -n 1)" .out
}
slurm_state() { # TASK: its JobState in slurmctld (a task canceled while still pending in its
  # array's range has no record of its own: the array's)
  local st
  st=$(scontrol show job -o "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2)
  [[ -n $st ]] || st=$(scontrol show job -o "${1%_*}" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2)
  echo "$st"
}
wait_slurm_final() { # TASK: until Slurm says it has ended
  local st=""
  for _ in $(seq 1 600); do
    st=$(slurm_state "$1")
    case $st in PENDING | RUNNING | COMPLETING | CONFIGURING | "") sleep 0.25 ;; *) return 0 ;; esac
  done
  fail "Slurm task $1 still $st"
  return 1
}
wait_progress_above() { # JOB T: until progress.t > T (prints it)
  local t=""
  for _ in $(seq 1 480); do
    t=$(job_num "$1" t)
    if [[ -n $t ]] && awk -v a="$t" -v b="$2" 'BEGIN { exit !(a > b) }'; then
      echo "$t"
      return 0
    fi
    sleep 0.25
  done
  fail "job $1: progress.t never above $2: $(curl -s "$URL/v1/jobs/$1")"
  echo 0
  return 1
}

if [[ $MODE == restart ]]; then
  daemon_start || exit 1
  # 10. Progress from the Slurm task.
  post "{\"params\":{\"kappa_c\":3},$FOREVER}"
  jA=$JOB
  wait_log "$D/slurm/logs/*_*.out" "job $jA: key"
  tA=$(wait_progress_above "$jA" 0)
  wait_progress_above "$jA" "$tA" >/dev/null
  curl -s "$URL/v1/jobs/$jA" | grep -q '"progress":{"t":[^}]*"fraction":[^}]*"steps":[0-9]*' ||
    fail "job $jA progress: $(curl -s "$URL/v1/jobs/$jA")"
  # 11. Two more jobs, each in its own array: one that stops by itself 30 s into its run (its
  # scene's wall budget: time enough for the steps up to the kill on a loaded machine, checked
  # below by its task's state at the kill), and one left PENDING (the node's two CPUs are
  # taken) to be scancel'ed while the daemon is down. Then kill -9.
  post "{\"params\":{\"kappa_c\":3.5},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":100000,\"output_dt\":10,\"stop_when_periodic\":false,\"max_beats\":0,\"wall_budget\":30}}"
  jB=$JOB KB=$KEY
  wait_log "$D/slurm/logs/*_*.out" "job $jB: key"
  post "{\"params\":{\"kappa_c\":4},$FOREVER}"
  jD=$JOB
  taskD=""
  for _ in $(seq 1 240); do
    bD=$(grep -lx "$jD" "$D"/slurm/batches/*.txt 2>/dev/null)
    [[ -n $bD && -s ${bD%.txt}.array ]] && { taskD=$(cat "${bD%.txt}.array")_0; break; }
    sleep 0.25
  done
  [[ -n $taskD && $(slurm_state "$taskD") == PENDING ]] || fail "job $jD: task '$taskD' $(slurm_state "$taskD")"
  taskA=$(task_of "$jA") taskB=$(task_of "$jB")
  [[ ${taskA%_*} != "${taskB%_*}" && ${taskB%_*} != "${taskD%_*}" ]] ||
    fail "expected three arrays: $taskA $taskB $taskD"
  kill -9 "$DPID"
  wait "$DPID" 2>/dev/null
  [[ $(slurm_state "$taskB") == RUNNING ]] || fail "task $taskB of job $jB was not running at the kill: $(slurm_state "$taskB")"
  scancel "$taskD" || fail "scancel $taskD"
  wait_slurm_final "$taskB"
  wait_slurm_final "$taskD"
  [[ $(slurm_state "$taskA") == RUNNING ]] || fail "task $taskA: $(slurm_state "$taskA")"
  # The daemon died between sbatch and writing the array's id, for jA's batch.
  bA=$(grep -lx "$jA" "$D"/slurm/batches/*.txt)
  [[ -n $bA && -f ${bA%.txt}.array ]] || fail "no ledger for job $jA: $(ls "$D/slurm/batches")"
  rm -f "${bA%.txt}.array"
  mv "$D/log" "$D/log.1"
  rm -f "$D/port"
  daemon_start || exit 1
  grep -q "adopted 1 job(s) of Slurm array ${taskA%_*}" "$D/log" || fail "daemon log: $(cat "$D/log")"
  ! grep -q "interrupted job(s)" "$D/log" || fail "jobs were requeued: $(cat "$D/log")"
  wait_state "$jB" NUMERICAL_ERROR 120
  [[ $(job_field "$jB" code) == wall_budget ]] || fail "job $jB: $(curl -s "$URL/v1/jobs/$jB")"
  curl -s "$URL/v1/results/$KB" | grep -q '"status":"wall_budget"' ||
    fail "no partial result for $KB: $(curl -s "$URL/v1/results/$KB" | head -c 300)"
  wait_state "$jD" CANCELED 120
  [[ $(job_field "$jA" state) == RUNNING ]] || fail "job $jA after the restart: $(curl -s "$URL/v1/jobs/$jA")"
  t1A=$(job_num "$jA" t)
  wait_progress_above "$jA" "$t1A" >/dev/null
  for j in $jA $jB $jD; do
    [[ $(job_num "$j" attempts) == 1 ]] || fail "job $j attempts: $(curl -s "$URL/v1/jobs/$j")"
    n=$(grep -ls "job $j: key" "$D"/slurm/logs/*_*.out | wc -l)
    [[ $n -eq $([[ $j == "$jD" ]] && echo 0 || echo 1) ]] || fail "job $j ran as $n Slurm tasks"
  done
  code=$(curl -s -o "$T/body" -w '%{http_code}' -X POST "$URL/v1/jobs/$jA:cancel")
  [[ $code == 202 ]] || fail "cancel job $jA: $code $(cat "$T/body")"
  wait_state "$jA" CANCELED 120
  wait_slurm_final "$taskA"
  [[ $(slurm_state "$taskA") == CANCELLED ]] || fail "task $taskA of the adopted job: $(slurm_state "$taskA")"
  [[ -z $(ls "$D/slurm/batches") ]] || fail "ledger left: $(ls "$D/slurm/batches")"
  daemon_stop
  echo "progress, kill -9 and adoption in $(secs $t1 "$(date +%s.%N)") s"
  [[ $fails -eq 0 ]] || { echo "$fails failure(s)"; exit 1; }
  echo "ok"
  exit 0
fi

if [[ $MODE == daemon ]]; then
  # 8. Jobs over HTTP run as array tasks; their results are served from the cache.
  daemon_start || exit 1
  grep -q "executor slurm" "$D/log" || fail "daemon log: $(cat "$D/log")"
  jobs=() keys=()
  for k in 1.5 2 2.5; do
    post "{\"params\":{\"kappa_c\":$k},$TINY}"
    [[ $CODE == 202 ]] || fail "POST kappa_c=$k: $CODE $BODY_OUT"
    jobs+=("$JOB") keys+=("$KEY")
  done
  for i in 0 1 2; do
    wait_state "${jobs[$i]}" COMPLETE 120
    grep -qs "job ${jobs[$i]}: key ${keys[$i]}" "$D"/slurm/logs/*_*.out ||
      fail "job ${jobs[$i]} did not run as a Slurm task: $(ls "$D/slurm/logs")"
    code=$(curl -s -o "$T/res" -w '%{http_code}' "$URL/v1/results/${keys[$i]}")
    [[ $code == 200 ]] && grep -q '"status":"ok"' "$T/res" || fail "result ${keys[$i]}: $code $(head -c 200 "$T/res")"
  done
  n=$(grep -c "job(s) submitted as Slurm array" "$D/log")
  [[ $n -ge 1 ]] || fail "no Slurm array in the daemon log: $(cat "$D/log")"
  post "{\"params\":{\"kappa_c\":2},$TINY}"
  [[ $CODE == 200 ]] && grep -q '"state":"COMPLETE"' "$T/body" || fail "resubmit is not a cache hit: $CODE $BODY_OUT"
  t2=$(date +%s.%N)
  echo "3 jobs over HTTP as Slurm tasks in $(secs $t1 $t2) s ($n array(s))"
  # 9. A task killed by scancel ends CANCELED; a cancel over HTTP scancels the task.
  post "{\"params\":{\"kappa_c\":3},$FOREVER}"
  j1=$JOB
  post "{\"params\":{\"kappa_c\":3.5},$FOREVER}"
  j2=$JOB
  wait_log "$D/slurm/logs/*_*.out" "job $j1: key"
  wait_log "$D/slurm/logs/*_*.out" "job $j2: key"
  task=$(grep -ls "job $j1: key" "$D"/slurm/logs/*_*.out | head -n 1)
  task=$(basename "$task" .out)
  scancel "$task" || fail "scancel $task"
  wait_state "$j1" CANCELED 120
  code=$(curl -s -o "$T/body" -w '%{http_code}' -X POST "$URL/v1/jobs/$j2:cancel")
  [[ $code == 202 ]] || fail "cancel job $j2: $code $(cat "$T/body")"
  wait_state "$j2" CANCELED 120
  task2=$(basename "$(grep -ls "job $j2: key" "$D"/slurm/logs/*_*.out | head -n 1)" .out)
  st=$(scontrol show job -o "$task2" | grep -o 'JobState=[A-Z_]*')
  [[ $st == JobState=CANCELLED ]] || fail "Slurm task $task2 of the canceled job: $st"
  daemon_stop
  echo "scancel and HTTP cancel in $(secs $t2 "$(date +%s.%N)") s"
  [[ $fails -eq 0 ]] || { echo "$fails failure(s)"; exit 1; }
  echo "ok"
  exit 0
fi

# 1. Two arrays, throttled, merged.
expect 0 sweep --defaults $QUICK --grid params.M=123.5,870 --grid params.kappa_c=1.25,2,2.75 \
  --slurm --slurm-throttle 2 --slurm-wait --out "$S" --db "$LAB"
merge=$(cat "$T/out")
[[ $merge =~ ^[0-9]+$ ]] || fail "stdout is '$merge', expected the merge job's id"
run=$(ls -d "$S"/slurm/run-* 2>/dev/null | head -n 1)
[[ -n $run ]] || fail "no run directory under $S/slurm"
grep -q "6 submitted as 2 Slurm array(s) (MaxArraySize 3, at most 2 at once)" "$T/err" ||
  fail "start line: $(cat "$T/err")"
mapfile -t arrays < <(awk '$1 == "array" {print $2 " " $3 " " $4}' "$run/jobs.txt")
[[ ${#arrays[@]} -eq 2 && ${arrays[0]#* } == "0 3" && ${arrays[1]#* } == "3 3" ]] ||
  fail "jobs.txt arrays: $(cat "$run/jobs.txt")"
grep -q "^merge $merge\$" "$run/jobs.txt" || fail "jobs.txt has no 'merge $merge'"
for a in "${arrays[@]}"; do
  id=${a%% *}
  n=$(scontrol show job -o "$id" | grep -c "ArrayTaskThrottle=2 ")
  [[ $n -eq 3 ]] || fail "array $id: $n tasks with ArrayTaskThrottle=2, expected 3: $(scontrol show job -o "$id")"
  n=$(scontrol show job -o "$id" | grep -c "JobState=COMPLETED ")
  [[ $n -eq 3 ]] || fail "array $id: $n tasks COMPLETED, expected 3"
done
[[ $(ls "$run/shards"/*.db 2>/dev/null | wc -l) -eq 6 ]] || fail "shards: $(ls "$run/shards")"
grep -q '"exit":0' "$run/collect.json" 2>/dev/null || fail "collect.json: $(cat "$run/collect.json" 2>&1)"
n=$(wc -l <"$S/table.csv")
[[ $n -eq 7 ]] || fail "table.csv has $n lines, expected 7: $(cat "$S/table.csv")"
i=0
for mk in 123.5,1.25 123.5,2 123.5,2.75 870,1.25 870,2 870,2.75; do
  i=$((i + 1))
  row=$(sed -n "$((i + 1))p" "$S/table.csv")
  case "$row" in
  "$mk,t_end,none,"*",ok,"*",") ;;
  *) fail "row $i is '$row', expected $mk ... t_end none ... ok" ;;
  esac
  key=$(echo "$row" | awk -F, '{print $(NF-1)}')
  want=$("$A" scene --defaults $QUICK --set params.M="${mk%,*}" --set params.kappa_c="${mk#*,}" --key)
  [[ $key == "$want" ]] || fail "row $i key $key, archsim scene --key $want"
done
"$A" db --db "$LAB" stats >"$T/stats" 2>&1 || fail "db stats: $(cat "$T/stats")"
grep -q '"results": 6' "$T/stats" || fail "lab database: $(cat "$T/stats")"
t2=$(date +%s.%N)
echo "6-point sweep (2 arrays, throttle 2) submitted, run and merged in $(secs $t1 $t2) s"

# 2. Resume: nothing to submit; an extended grid submits only the new valid points.
cp "$S/table.csv" "$T/table1.csv"
expect 0 sweep --defaults $QUICK --grid params.M=123.5,870 --grid params.kappa_c=1.25,2,2.75 \
  --slurm --slurm-throttle 2 --slurm-wait --out "$S" --db "$LAB"
grep -q "6 stored already in .*nothing to submit" "$T/err" || fail "resume: $(cat "$T/err")"
[[ $(ls -d "$S"/slurm/run-* | wc -l) -eq 1 ]] || fail "resume made a run directory"
cmp -s "$T/table1.csv" "$S/table.csv" || fail "resume: table differs: $(diff "$T/table1.csv" "$S/table.csv")"
expect 0 sweep --defaults $QUICK --grid params.M=123.5,870,1300 --grid params.kappa_c=1.25,2,2.75,-1 \
  --slurm --slurm-wait --out "$S" --db "$LAB"
grep -q "12 points, 6 stored already in .*, 3 invalid, 3 submitted as 1 Slurm array" "$T/err" ||
  fail "extended grid: $(cat "$T/err")"
n=$(grep -c ',ok,' "$S/table.csv")
[[ $n -eq 9 ]] || fail "extended grid: $n ok rows, expected 9: $(cat "$S/table.csv")"
n=$(grep -c ',invalid,,"params.kappa_c must be' "$S/table.csv")
[[ $n -eq 3 ]] || fail "extended grid: $n invalid rows, expected 3"
t3=$(date +%s.%N)
echo "resume and extension in $(secs $t2 $t3) s"

# 3. scancel of one task: the endless point (no periodic stop, no beat cap) is killed.
K=$T/cancel
expect 0 sweep --defaults $ENDLESS --grid run.t_end=20,100000 --slurm --out "$K" --db "$LAB"
merge=$(cat "$T/out")
krun=$(ls -d "$K"/slurm/run-* | head -n 1)
arr=$(awk '$1 == "array" {print $2; exit}' "$krun/jobs.txt")
simulating=0
for _ in $(seq 1 480); do # until task 1 is simulating (120 s)
  grep -q "task 1: point 1" "$krun/logs/${arr}_1.out" 2>/dev/null && { simulating=1; break; }
  sleep 0.25
done
[[ $simulating == 1 ]] || fail "task ${arr}_1 never started its point: $(cat "$krun/logs/${arr}_1.out" 2>&1)"
scancel "${arr}_1" || fail "scancel ${arr}_1"
for _ in $(seq 1 480); do # until the merge job has run (120 s)
  st=$(scontrol show job -o "$merge" 2>/dev/null | grep -o 'JobState=[A-Z_]*')
  [[ $st == JobState=PENDING || $st == JobState=RUNNING || $st == JobState=COMPLETING ]] || break
  sleep 0.25
done
[[ $st == JobState=COMPLETED ]] || fail "merge job $merge: $st"
row=$(sed -n 3p "$K/table.csv")
case "$row" in
100000,canceled,*",canceled,"*"Slurm task ${arr}_1: CANCELLED"*) ;;
*) fail "canceled row: '$row'" ;;
esac
sed -n 2p "$K/table.csv" | grep -q '^20,t_end,.*,ok,' || fail "ok row: $(sed -n 2p "$K/table.csv")"
t4=$(date +%s.%N)
echo "scancel case in $(secs $t3 $t4) s"

# 4. The second sbatch fails once a task of the first array has written its shard (so that there
# are logs and shards to remove; the wrapper waits up to 30 s for it, inside the 60 s archsim
# gives a Slurm command, and says whether it saw one): the first array is canceled and nothing
# is left.
W=$T/wrap
mkdir -p "$W"
real_sbatch=$(command -v sbatch)
F=$T/inject
cat >"$W/sbatch" <<EOF
#!/bin/sh
n=\$(cat "$W/count" 2>/dev/null || echo 0); n=\$((n + 1)); echo \$n >"$W/count"
if [ \$n -eq 2 ]; then
  i=0
  while [ \$i -lt 120 ] && ! ls "$F"/slurm/run-*/shards/*.db >/dev/null 2>&1; do sleep 0.25; i=\$((i + 1)); done
  ls "$F"/slurm/run-*/shards/*.db >/dev/null 2>&1 && touch "$W/saw_shard"
  echo "sbatch: error: injected failure" >&2; exit 1
fi
exec "$real_sbatch" "\$@"
EOF
chmod +x "$W/sbatch"
PATH=$W:$PATH expect 1 sweep --defaults $QUICK --grid params.kappa_c=1.1,1.2,1.3,1.4 \
  --slurm --out "$F" --db "$LAB"
grep -q "submitting array 2 of 2: sbatch failed (exit 1): sbatch: error: injected failure" "$T/err" ||
  fail "injected: $(cat "$T/err")"
grep -q "canceled the 1 array(s) already submitted" "$T/err" || fail "injected: no cancel: $(cat "$T/err")"
[[ -z $(ls -A "$F/slurm" 2>/dev/null) ]] || fail "injected: left $(ls -R "$F/slurm")"
[[ ! -e $F/table.csv ]] || fail "injected: a table was written"
[[ -e $W/saw_shard ]] || fail "injected: no task of the first array wrote its shard within 30 s"
for _ in $(seq 1 240); do # until the canceled array has left the queue (60 s)
  left=$(squeue -h -n archsim-sweep -o %i)
  [[ -z $left ]] && break
  sleep 0.25
done
[[ -z $left ]] || fail "injected: still in the queue: $left"

# 5. No sbatch on PATH; the cluster down. Nothing written either way.
N=$T/none
PATH=/nonexistent expect 1 sweep --defaults $QUICK --grid params.M=100 --slurm --out "$N" --db "$LAB"
grep -q "sbatch not found on PATH.*nothing was written or submitted" "$T/err" || fail "no sbatch: $(cat "$T/err")"
[[ ! -e $N ]] || fail "no sbatch: $N was created"
"$SCRIPT" stop "$C"
expect 1 sweep --defaults $QUICK --grid params.M=100 --slurm --out "$N" --db "$LAB"
grep -q "Slurm is not reachable: scontrol failed .*Unable to contact slurm controller.*nothing was written or submitted" "$T/err" ||
  fail "cluster down: $(cat "$T/err")"
[[ ! -e $N ]] || fail "cluster down: $N was created"
t5=$(date +%s.%N)
echo "failure cases in $(secs $t4 $t5) s; total $(secs $t0 $t5) s"
[[ $fails -eq 0 ]] || { echo "$fails failure(s)"; exit 1; }
echo "ok"
