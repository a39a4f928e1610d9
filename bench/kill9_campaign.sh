#!/bin/sh
# kill9_campaign.sh — a re-runnable kill -9 campaign against archsimd (issue 23): KILLS times,
# start the daemon on one database, submit a batch of small jobs (distinct scenes, and one
# resubmitted scene, which must be answered by the queue or the cache), let it work for a random
# 0.2–2.0 s, kill -9 it, and check the file (PRAGMA integrity_check). Then one last start runs the
# queue dry and the figures are printed:
#   accepted   jobs the daemon answered 202/200 with an id (each line of accepted.txt)
#   lost       accepted ids not in the jobs table, or not COMPLETE at the end
#   run twice  keys with more than one COMPLETE job (a result computed twice)
#   integrity  checks that said "ok", of KILLS + 1
# It asserts nothing about speed; a figure that is not 0 lost / 0 run twice / all ok is the
# finding. Needs curl, jq and sqlite3.
#
#   bench/kill9_campaign.sh [ARCHSIMD] [KILLS] [WORKDIR]
#   bench/kill9_campaign.sh build/rel2/src/server/archsimd 20 /tmp/k9
set -eu
DAEMON=${1:-build/release/src/server/archsimd}
KILLS=${2:-20}
T_END=${T_END:-60} # each job's run.t_end: long enough that a kill finds jobs RUNNING
W=${3:-$(mktemp -d /tmp/kill9.XXXXXX)}
mkdir -p "$W"
DB=$W/campaign.db
ACC=$W/accepted.txt
: > "$ACC"
rm -f "$DB" "$DB-wal" "$DB-shm"
ok_checks=0
pid=

start() {
    rm -f "$W/port"
    "$DAEMON" --listen 127.0.0.1:0 --port-file "$W/port" --db "$DB" --workers 2 \
        --queue-max 10000 2>> "$W/daemon.log" &
    pid=$!
    i=0
    while [ ! -s "$W/port" ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
    PORT=$(cat "$W/port")
    i=0
    until curl -sf "http://127.0.0.1:$PORT/v1/health" > /dev/null; do
        sleep 0.1
        i=$((i + 1))
        [ $i -lt 600 ] || { echo "archsimd did not answer /v1/health" >&2; exit 1; }
    done
}

submit() { # $1: kappa_c
    body='{"numerics":{"Q":20,"head_nf":2,"head_nq":4},"params":{"kappa_c":'$1'},"run":{"t_end":'"$T_END"',"output_dt":0.1,"stop_when_periodic":false}}'
    curl -s -X POST -H 'Content-Type: application/json' -d "$body" \
        "http://127.0.0.1:$PORT/v1/jobs" | jq -r 'select(.id != null and .id > 0) | "\(.id) \(.key)"' \
        >> "$ACC" || true
}

integrity() {
    if [ "$(sqlite3 "$DB" 'PRAGMA integrity_check')" = ok ]; then ok_checks=$((ok_checks + 1)); fi
}

n=0
k=1
while [ $k -le "$KILLS" ]; do
    start
    for j in 1 2 3 4 5 6 7 8; do
        n=$((n + 1))
        submit "$(awk -v n=$n 'BEGIN { printf "%.4f", 1.5 + n / 1000 }')"
    done
    submit 1.5010 # the first batch's first scene again: a duplicate or a cache hit
    sleep "$(awk -v s="$k$$" 'BEGIN { srand(s); printf "%.2f", 0.2 + 1.8 * rand() }')"
    kill -9 "$pid"
    wait "$pid" 2> /dev/null || true
    integrity
    k=$((k + 1))
done

start # run the queue dry
i=0
while [ "$(sqlite3 "$DB" "SELECT count(*) FROM jobs WHERE state IN ('QUEUED','RUNNING')")" != 0 ]; do
    sleep 0.5
    i=$((i + 1))
    [ $i -lt 2400 ] || { echo "the queue did not drain" >&2; break; }
done
kill -TERM "$pid"
wait "$pid" 2> /dev/null || true
integrity

ids=$(cut -d' ' -f1 "$ACC" | sort -un | paste -sd, -)
accepted=$(cut -d' ' -f1 "$ACC" | sort -un | wc -l)
present=$(sqlite3 "$DB" "SELECT count(*) FROM jobs WHERE id IN ($ids) AND state = 'COMPLETE'")
twice=$(sqlite3 "$DB" "SELECT count(*) FROM (SELECT key FROM jobs WHERE state = 'COMPLETE' GROUP BY key HAVING count(*) > 1)")
retried=$(sqlite3 "$DB" "SELECT count(*) FROM jobs WHERE attempts > 1")
echo "kills $KILLS, accepted $accepted jobs ($(wc -l < "$ACC") answers with an id), lost $((accepted - present)), run twice $twice, integrity ok $ok_checks/$((KILLS + 1)), jobs claimed again after a kill $retried (workdir $W)"
