#!/bin/sh
# Install the pinned Node tools (tools/package.json: @redocly/cli for linting openapi.yaml,
# puppeteer-core for driving Chromium in the dashboard's browser test, tests/browser)
# into tools/node_modules. Uses `npm ci` when tools/package-lock.json exists (CI), otherwise
# `npm install` (which writes the lock file). Needs node >= 18 and npm; without npm it says so
# and exits 0 (scripts/install-deps.sh calls it unconditionally).
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
if ! command -v npm >/dev/null 2>&1; then
    # Not an error: the lint test (openapi_lint) skips itself where npm is absent.
    echo "install-node-tools: npm not found; skipping (apt-get install nodejs npm to lint openapi.yaml)" >&2
    exit 0
fi
cd "$here/tools"
if [ -f package-lock.json ]; then
    npm ci --no-audit --no-fund
else
    npm install --no-audit --no-fund
fi
echo "install-node-tools: $(./node_modules/.bin/redocly --version 2>/dev/null || echo '?') in $here/tools/node_modules"
