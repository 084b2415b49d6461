#!/bin/sh
# A long fuzzing run of every target, niced, one after another or (JOBS > 1)
# side by side: each for SECONDS from its seed corpus (and what earlier long
# runs found, kept in BUILD/tests/fuzz/long/<target>/corpus), crashes saved
# to .../artifacts/. Prints each target's executions and the total. A crash
# is fixed, and its input copied to tests/fuzz/regressions/<target>/.
#   tests/fuzz/run_long.sh BUILD_DIR SECONDS [JOBS]
# TARGETS="ply mesh" limits the run to those targets; NICE (10) the niceness. The sanitizers'
# options and suppressions are those of the debug-asan test preset
# (CMakePresets.json). fuzz_mesh and fuzz_vdb run in fork mode with hangs,
# out-of-memory and crashes inside Debian's assimp and OpenVDB counted and
# skipped (known/README.md), as in their short runs; every crash's input is
# left in artifacts/ and its report in log.txt, to be sorted as run_fork.sh
# does (top frame in the library: known/; anywhere else: ours, fixed).
# fuzz_scene and fuzz_ply stop at their first finding. -max_len as in
# CMakeLists.txt.
set -eu
src=$(cd "$(dirname "$0")" && pwd)
build=$1 seconds=$2 jobs=${3:-1}
supp="$src/../sanitizers"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:suppressions=$supp/asan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$supp/ubsan.supp"
run() {
  t=$1
  w="$build/tests/fuzz/long/$t"
  mkdir -p "$w/corpus" "$w/artifacts"
  dict="" fork="" timeout=10
  case $t in
    scene) max_len=4096 dict="-dict=$src/scene.dict" ;;
    ply) max_len=2048 ;;
    mesh) max_len=16384 ;;
    vdb) max_len=81920 ;;
  esac
  if [ "$t" = mesh ] || [ "$t" = vdb ]; then
    fork="-fork=1 -ignore_ooms=1 -ignore_timeouts=1 -ignore_crashes=1" timeout=20
  fi
  # shellcheck disable=SC2086
  TMPDIR="$w" nice -n "${NICE:-10}" "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -max_len=$max_len \
    -rss_limit_mb=3072 -timeout=$timeout -print_final_stats=1 -artifact_prefix="$w/artifacts/" $fork $dict \
    "$w/corpus" "$src/corpus/$t" \
    >"$w/log.txt" 2>&1 || echo "fuzz_$t: stopped with a finding, see $w/log.txt and $w/artifacts/"
  # Executions: the final statistics, or in fork mode the last status line
  # ("#N: cov: ... oom/timeout/crash: a/b/c ...").
  n=$(sed -n 's/^stat::number_of_executed_units: *//p' "$w/log.txt" | tail -n 1)
  if [ -n "$fork" ]; then n=$(sed -n 's/^#\([0-9]*\): cov:.*/\1/p' "$w/log.txt" | tail -n 1); fi
  skipped=$(grep -o 'oom/timeout/crash: [0-9/]*' "$w/log.txt" | tail -n 1)
  echo "fuzz_$t: ${n:-0} executions in $seconds s; corpus $(ls "$w/corpus" | wc -l) inputs;" \
    "artifacts $(ls "$w/artifacts" | wc -l)${skipped:+; $skipped}"
}
mkdir -p "$build/tests/fuzz/long"
if [ "$jobs" -gt 1 ]; then
  for t in ${TARGETS:-scene ply mesh vdb}; do run "$t" >"$build/tests/fuzz/long/$t.summary" 2>&1 & done
  wait
  cat "$build"/tests/fuzz/long/*.summary
else
  for t in ${TARGETS:-scene ply mesh vdb}; do run "$t"; done
fi
