#!/bin/sh
# Lint openapi.yaml with the pinned @redocly/cli (tools/package.json), every warning an error
# (redocly.yaml). Skips (exit 77) only when npm is absent; installs the tools if they are not
# there yet (scripts/install-node-tools.sh).
set -eu
src=${1:?usage: lint_openapi.sh SOURCE_DIR}
if ! command -v npm >/dev/null 2>&1; then
    echo "SKIP: npm is not installed; openapi.yaml was not linted (install nodejs + npm, then scripts/install-node-tools.sh)"
    exit 77
fi
redocly="$src/tools/node_modules/.bin/redocly"
if [ ! -x "$redocly" ]; then
    "$src/scripts/install-node-tools.sh"
fi
export REDOCLY_TELEMETRY=off REDOCLY_SUPPRESS_UPDATE_NOTICE=true NO_COLOR=1
cd "$src"
"$redocly" lint --config redocly.yaml openapi.yaml
