#!/bin/sh
# A long fuzzing run of every target, niced, one after another or (JOBS > 1)
# side by side: each for SECONDS from its seed corpus (and what earlier long
# runs found, kept in BUILD/tests/fuzz/long/<target>/corpus), crashes saved
# to .../artifacts/. Prints each target's executions and the total. A crash
# is fixed, and its input copied to tests/fuzz/regressions/<target>/.
#   tests/fuzz/run_long.sh BUILD_DIR SECONDS [JOBS]
# TARGETS="ply mesh" limits the run to those targets.
set -eu
src=$(cd "$(dirname "$0")" && pwd)
build=$1 seconds=$2 jobs=${3:-1}
run() {
  t=$1
  w="$build/tests/fuzz/long/$t"
  mkdir -p "$w/corpus" "$w/artifacts"
  dict=""
  if [ "$t" = scene ]; then dict="-dict=$src/scene.dict"; fi
  # shellcheck disable=SC2086
  TMPDIR="$w" nice "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=3072 \
    -timeout=20 -print_final_stats=1 -artifact_prefix="$w/artifacts/" $dict "$w/corpus" "$src/corpus/$t" \
    >"$w/log.txt" 2>&1 || echo "fuzz_$t: stopped with a finding, see $w/log.txt and $w/artifacts/"
  n=$(sed -n 's/^stat::number_of_executed_units: *//p' "$w/log.txt" | tail -n 1)
  echo "fuzz_$t: ${n:-0} executions in $seconds s; corpus $(ls "$w/corpus" | wc -l) inputs; artifacts $(ls "$w/artifacts" | wc -l)"
}
mkdir -p "$build/tests/fuzz/long"
if [ "$jobs" -gt 1 ]; then
  for t in ${TARGETS:-scene ply mesh vdb}; do run "$t" >"$build/tests/fuzz/long/$t.summary" 2>&1 & done
  wait
  cat "$build"/tests/fuzz/long/*.summary
else
  for t in ${TARGETS:-scene ply mesh vdb}; do run "$t"; done
fi
