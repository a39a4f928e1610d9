#!/usr/bin/env bash
# format-report.sh — how far the C sources are from .clang-format. A report, never a failure:
# style.md keeps a .clang-format, but applying it to every file at once would rewrite code that
# several people are editing in parallel, so files are formatted when they are next edited and
# this prints what is left. Usage: scripts/format-report.sh [-v] (-v lists the files).
set -uo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang-format >/dev/null; then
    echo "format-report: clang-format not installed; skipped"
    exit 0
fi
mapfile -t files < <(git ls-files '*.c' '*.h')
differ=()
for f in "${files[@]}"; do
    if ! clang-format --dry-run --Werror "$f" >/dev/null 2>&1; then
        differ+=("$f")
    fi
done
echo "format-report: ${#differ[@]} of ${#files[@]} C files differ from .clang-format (report only)"
if [ "${1:-}" = "-v" ]; then
    printf '  %s\n' "${differ[@]}"
fi
exit 0
