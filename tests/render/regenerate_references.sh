#!/bin/sh
# Regenerates the render regression references (tests/render/references/)
# on purpose, after a change meant to change the images. Each regression
# case, run with PBLS_REGENERATE_REFERENCES=1, renders its scene at the
# reference sample count and seed, writes the EXR and fails (it tested
# nothing); this script expects that failure and checks that every case
# wrote its reference.
#   tests/render/regenerate_references.sh [BUILD_DIR]   (default build/release)
set -eu
cd "$(dirname "$0")/../.."
build=${1:-build/release}
exe="$build/tests/render/test_render"
[ -x "$exe" ] || { echo "regenerate_references: no $exe; build test_render first" >&2; exit 2; }
log=$(mktemp)
trap 'rm -f "$log"' EXIT
PBLS_REGENERATE_REFERENCES=1 "$exe" -tc='regression: *' >"$log" 2>&1 || true
cases=$(grep -c '^TEST CASE:' "$log" || true)
wrote=$(grep -o 'regenerated [^ ]*\.exr' "$log" | sort -u)
count=$(printf '%s\n' "$wrote" | grep -c . || true)
printf '%s\n' "$wrote"
if [ "$count" -eq 0 ] || [ "$count" -lt "$cases" ]; then
  echo "regenerate_references: $count references written for $cases failing cases; see the log:" >&2
  cat "$log" >&2
  exit 1
fi
echo "regenerate_references: $count references written; look at them before committing"
