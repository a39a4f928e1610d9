#!/usr/bin/env bash
# Installs what archsim needs to build and test on Debian 12 (run as root, or with sudo).
# Idempotent: re-running only checks that the packages are there. slurm-wlm and munge are for
# tests/integration/test_slurm.sh, which starts a private single-node Slurm (docs/slurm.md).
set -euo pipefail
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
PKGS=(build-essential cmake pkg-config curl sqlite3 slurm-wlm munge
      libsundials-dev libopenblas-dev liblapacke-dev libmicrohttpd-dev libjansson-dev
      libsqlite3-dev nettle-dev libcurl4-openssl-dev
      chromium)  # chromium: the dashboard's browser test (tests/browser)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y \
    --no-install-recommends "${missing[@]}"
fi
# Node-based tools used by the test suite (OpenAPI linter, puppeteer-core for the browser test),
# pinned, installed locally.
if [[ -x scripts/install-node-tools.sh ]]; then
  scripts/install-node-tools.sh
fi
