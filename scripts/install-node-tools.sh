#!/bin/sh
# Install the pinned Node tools (tools/package.json: @redocly/cli for linting openapi.yaml)
# into tools/node_modules. Uses `npm ci` when tools/package-lock.json exists (CI), otherwise
# `npm install` (which writes the lock file). Needs node >= 18 and npm.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
if ! command -v npm >/dev/null 2>&1; then
    echo "install-node-tools: npm not found; install nodejs and npm first" >&2
    exit 1
fi
cd "$here/tools"
if [ -f package-lock.json ]; then
    npm ci --no-audit --no-fund
else
    npm install --no-audit --no-fund
fi
echo "install-node-tools: $(./node_modules/.bin/redocly --version 2>/dev/null || echo '?') in $here/tools/node_modules"
