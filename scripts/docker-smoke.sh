#!/usr/bin/env bash
# docker-smoke.sh [--keep] — build docker/Dockerfile with podman and smoke-test the image
# (docs/docker.md). Not part of CI: it needs root, the Debian mirror and a few CPU-minutes.
#
#   1. podman, buildah, debootstrap and runc (apt-get, when missing);
#   2. a private containers.conf (CONTAINERS_CONF): runc, cgroupfs, file events, the ulimits this
#      machine allows (docs/docker.md, "The smoke test", says why);
#   3. no registry: the base image debian:bookworm is a minbase debootstrap of bookworm from the
#      mirror in /etc/apt/sources.list.d/debian.sources, imported and tagged
#      docker.io/library/debian:bookworm (skipped when that image exists);
#   4. podman build --format docker (keeps the HEALTHCHECK) -> localhost/archsim:smoke;
#   5. run it with a named volume for the database, a random token as a podman secret at
#      /run/secrets/archsim_token and port 8080 published on 127.0.0.1:$ARCHSIM_SMOKE_PORT;
#   6. health (curl and `podman healthcheck run`), a request without the token (401), a job
#      submitted with curl (examples/quick.json), polled to COMPLETE, its result, waveform CSV
#      and a plot read back;
#   7. `podman stop` (SIGTERM: exit status 0), a new container on the same volume: the same
#      scene is a cache hit.
# Exit 0 when every step passed. Containers, volume, secret and the work directory are removed
# on exit (--keep leaves the container running); the images stay (podman rmi to remove them).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PORT=${ARCHSIM_SMOKE_PORT:-18080}
KEEP=0
[[ ${1:-} == --keep ]] && KEEP=1
[[ $(id -u) -eq 0 ]] || { echo "docker-smoke: needs root (podman rootful, debootstrap)" >&2; exit 2; }

W=$(mktemp -d /var/tmp/archsim-smoke.XXXXXX)
TAG=archsim-smoke-$$
IMAGE=localhost/archsim:smoke
BASE=docker.io/library/debian:bookworm
URL=http://127.0.0.1:$PORT
step() { printf '\n== %s\n' "$*"; }
# jget NAME: the first "NAME": value (number or string, unquoted) of the JSON on stdin.
jget() { { grep -o "\"$1\":\(\"[^\"]*\"\|[^,}]*\)" || true; } | head -n 1 | sed 's/^[^:]*://; s/^"//; s/"$//'; }
die() { echo "docker-smoke: FAIL: $*" >&2; exit 1; }
cleanup() {
    if ((KEEP)); then
        echo "kept: container $TAG-2 on $URL, volume $TAG, secret $TAG, token $W/token"
        return
    fi
    podman rm -f -t 5 "$TAG-1" "$TAG-2" >/dev/null 2>&1 || true
    podman volume rm -f "$TAG" >/dev/null 2>&1 || true
    podman secret rm "$TAG" >/dev/null 2>&1 || true
    rm -rf "$W"
}
trap cleanup EXIT

step "tools"
need=()
for p in podman buildah debootstrap runc; do command -v "$p" >/dev/null || need+=("$p"); done
if ((${#need[@]})); then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y podman buildah \
        debootstrap runc
fi
cat >"$W/containers.conf" <<'CONF'
[containers]
# root cannot raise rlimits above the machine's (nofile 20000)
default_ulimits = ["nofile=20000:20000", "nproc=4096:4096"]
[engine]
# crun refuses the hybrid cgroup layout; no systemd to manage cgroups or take events
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
CONF
export CONTAINERS_CONF=$W/containers.conf
podman --version

step "base image $BASE"
if podman image exists "$BASE"; then
    echo "present: $(podman image inspect --format '{{.Id}}' "$BASE" | cut -c1-12)"
else
    # The URIs of the stanza whose Suites include plain "bookworm".
    MIRROR=$(awk '/^URIs:/ { u = $2 } /^Suites:/ { for (i = 2; i <= NF; i++) if ($i == "bookworm") s = 1 }
                  /^$/ { if (s && u) { print u; exit } s = 0 } END { if (s && u) print u }' \
             /etc/apt/sources.list.d/debian.sources 2>/dev/null | head -n 1)
    MIRROR=${MIRROR:-http://deb.debian.org/debian}
    echo "debootstrap --variant=minbase bookworm from $MIRROR"
    t0=$SECONDS
    debootstrap --variant=minbase bookworm "$W/rootfs" "$MIRROR" >"$W/debootstrap.log" 2>&1 ||
        { tail -n 20 "$W/debootstrap.log" >&2; die "debootstrap"; }
    tar -C "$W/rootfs" -c . | podman import - localhost/bookworm-base >"$W/import.log" 2>&1 ||
        { cat "$W/import.log" >&2; die "podman import"; }
    podman tag localhost/bookworm-base "$BASE"
    rm -rf "$W/rootfs"
    echo "imported in $((SECONDS - t0)) s"
fi

step "build $IMAGE"
BUILD=$(git -C "$ROOT" describe --always --dirty 2>/dev/null || echo unknown)
t0=$SECONDS
podman build --pull=never --format docker --build-arg ARCHSIM_BUILD="$BUILD" \
    -f "$ROOT/docker/Dockerfile" -t "$IMAGE" "$ROOT" >"$W/build.log" 2>&1 ||
    { tail -n 40 "$W/build.log" >&2; die "podman build"; }
echo "built in $((SECONDS - t0)) s (build $BUILD)"
echo "runtime packages: $(podman run --rm --no-healthcheck --entrypoint cat "$IMAGE" \
    /usr/local/share/archsim/runtime-packages | tr '\n' ' ')"
podman images --format 'image {{.ID}} size {{.Size}}' "$IMAGE"
podman image inspect --format 'healthcheck {{.Config.Healthcheck.Test}}' "$IMAGE"

step "run (volume $TAG, secret $TAG, $URL)"
head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$W/token"
TOKEN=$(cat "$W/token")
podman secret create "$TAG" "$W/token" >/dev/null
podman volume create "$TAG" >/dev/null
# podman's stderr goes to $W/podman.log: without systemd it reports on every run/stop that it
# cannot set up the periodic health-check timer (`podman healthcheck run` still works).
start() {
    # The secret as the daemon wants a token file: owned by its user, no access for others.
    podman run -d --name "$1" -p "127.0.0.1:$PORT:8080" -v "$TAG:/var/lib/archsim" \
        --secret "$TAG,target=archsim_token,uid=10001,gid=10001,mode=0400" "$IMAGE" \
        >/dev/null 2>>"$W/podman.log" || { cat "$W/podman.log" >&2; die "podman run"; }
    for _ in $(seq 60); do
        curl -fsS "$URL/v1/health" >"$W/health" 2>/dev/null && return 0
        sleep 1
    done
    podman logs "$1" >&2 || true
    die "$1 did not answer /v1/health in 60 s"
}
start "$TAG-1"
podman logs "$TAG-1" 2>&1 | head -n 3
echo "health: $(cat "$W/health")"
podman healthcheck run "$TAG-1" 2>>"$W/podman.log" && echo "podman healthcheck run: healthy" || die "HEALTHCHECK failed"

step "requests"
AUTH="Authorization: Bearer $TOKEN"
code=$(curl -s -o /dev/null -w '%{http_code}' "$URL/v1/version")
[[ $code == 401 ]] || die "GET /v1/version without the token answered $code, expected 401"
echo "without the token: $code"
echo "version: $(curl -fsS -H "$AUTH" "$URL/v1/version")"
submit() {
    curl -sS -X POST -H "$AUTH" -H 'Content-Type: application/json' \
        --data-binary @"$ROOT/examples/quick.json" "$URL/v1/jobs"
}
resp=$(submit)
echo "POST /v1/jobs examples/quick.json: $resp"
ID=$(jget id <<<"$resp")
KEY=$(jget key <<<"$resp")
[[ -n $ID && -n $KEY ]] || die "no id/key in the answer"
state=
for _ in $(seq 120); do
    job=$(curl -fsS -H "$AUTH" "$URL/v1/jobs/$ID")
    state=$(jget state <<<"$job")
    [[ $state == QUEUED || $state == RUNNING ]] || break
    sleep 1
done
echo "job $ID: $state"
[[ $state == COMPLETE ]] || die "job $ID ended $state: $job"
curl -fsS -H "$AUTH" "$URL/v1/results/$KEY" >"$W/result.json"
for f in status stop_reason steps model_version; do
    printf '%s ' "$f=$(jget "$f" <"$W/result.json")"
done
echo
rows=$(curl -fsS -H "$AUTH" -H 'Accept: text/csv' "$URL/v1/results/$KEY/waveform" | wc -l)
echo "waveform.csv: $rows lines"
svg=$(curl -fsS -H "$AUTH" "$URL/v1/results/$KEY/plots/waveform.svg" | tail -n 1)
[[ $svg == '</svg>' ]] || die "waveform.svg does not end with </svg>"
echo "waveform.svg: ends with </svg>"

step "stop, restart on the same volume"
t0=$SECONDS
podman stop -t 30 "$TAG-1" >/dev/null 2>>"$W/podman.log"
rc=$(podman inspect --format '{{.State.ExitCode}}' "$TAG-1")
echo "stopped in $((SECONDS - t0)) s, exit status $rc"
[[ $rc == 0 ]] || die "archsimd exited $rc on SIGTERM"
podman logs "$TAG-1" 2>&1 | tail -n 2
podman rm "$TAG-1" >/dev/null 2>>"$W/podman.log"
start "$TAG-2"
resp=$(submit)
echo "POST the same scene again: $resp"
grep -q '"cached":true' <<<"$resp" || die "the result did not survive on the volume"

step "passed"
