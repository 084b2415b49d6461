#!/bin/bash
# pbls farm on a real Slurm (tests/farm/CMakeLists.txt): a one-node cluster
# on 127.0.0.1 (slurm_cluster.sh) renders a simulated sequence submitted
# with `pbls farm submit`; every frame must exist and match, pixel for pixel,
# a local single-process render of the same frames. Then a render task is
# requeued mid-frame; the sequence must still complete, each frame rendered
# to completion once, nothing truncated or left over.
#   test_slurm.sh PBLS SOURCE_DIR
# Exit 0 pass, 1 fail, 77 skipped (the daemons could not start; the reason
# is printed after "skipping this test: ").
set -u
pbls="$1"
src="$2"
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=slurm_cluster.sh
. "$here/slurm_cluster.sh"

tmp="$(mktemp -d /tmp/pbls-slurm-test.XXXXXX)"
chmod 0755 "$tmp"
finish() {
  local rc=$?
  cluster_stop
  if [ "$rc" != 0 ] && [ "$rc" != 77 ]; then
    echo "--- logs (kept in $tmp)"
    tail -n 20 "$tmp"/cluster/slurmctld.log "$tmp"/cluster/slurmd.log 2>/dev/null
    for f in "$tmp"/*/.pbls-farm/slurm/*.log; do [ -f "$f" ] && { echo "== $f"; tail -n 15 "$f"; }; done
  else
    rm -rf "$tmp"
  fi
  exit "$rc"
}
trap finish EXIT
trap 'exit 1' INT TERM
fail() { echo "FAIL: $*"; exit 1; }

cluster_start "$tmp/cluster" || exit $?
echo "cluster up: $(sinfo -h -N -o '%N %c CPUs %T')"

scene="$src/scenes/csg_sequence.json"
name=csg_sequence

# Waits until none of the jobs is queued or running, at most $2 seconds.
wait_jobs() {
  local ids="$1" limit="$2" n=0
  while [ -n "$(squeue -h -j "$ids" 2>/dev/null)" ]; do
    n=$(( n + 1 ))
    [ "$n" -le $(( limit * 2 )) ] || { squeue; fail "the jobs $ids did not finish in $limit s"; }
    sleep 0.5
  done
}
# Every frame of $1 (first..last $2 $3) is pixel-identical to $4's; one
# render record per frame; no temporaries; no claims left.
check_frames() {
  local out="$1" first="$2" last="$3" ref="$4" k f
  for k in $(seq "$first" "$last"); do
    f=$(printf '%s.%04d' "$name" "$k")
    [ -s "$out/$f.png" ] && [ -s "$out/$f.exr" ] || fail "frame $k: $out/$f.png or .exr missing"
    # PNGs are byte-identical; EXR headers carry the date, so their pixels
    # are compared (idiff -fail 0: any difference fails).
    cmp -s "$out/$f.png" "$ref/$f.png" || fail "frame $k: $f.png differs from the local render"
    idiff -fail 0 -warn 0 "$out/$f.exr" "$ref/$f.exr" >/dev/null || fail "frame $k: $f.exr pixels differ from the local render"
    local records
    records=$(find "$out/.pbls-farm/records" -name "$f.*.json" | wc -l)
    [ "$records" = 1 ] || fail "frame $k: $records render records (expected exactly 1)"
  done
  local extra
  extra=$(find "$out" -name '*.pbls-tmp.*' | head -3)
  [ -z "$extra" ] || fail "temporaries left: $extra"
  # Every frame's claims end with a release (the highest generation).
  local d top
  for d in "$out"/.pbls-farm/claims/*/; do
    top=$(ls "$d" | sort -n | tail -n 1)
    grep -q '^released' "$d/$top" || fail "a claim is left: $d$top"
  done
  local images
  images=$(find "$out" -maxdepth 1 -name "$name.*.png" | wc -l)
  [ "$images" = $(( last - first + 1 )) ] || fail "$images PNGs in $out, expected $(( last - first + 1 ))"
}

# --- 1. a simulated sequence, 8 frames, 2 array tasks
opts=(--spp 2 --resolution 48x36)
"$pbls" render "$scene" --out "$tmp/ref1" --frames 0-7 "${opts[@]}" --no-claim --quiet || fail "local render"
"$pbls" farm submit "$scene" --out "$tmp/farm1" --frames 0-7 --tasks 2 --cpus-per-task 1 "${opts[@]}" \
  >"$tmp/submit1.txt" || fail "pbls farm submit"
cat "$tmp/submit1.txt"
sim=$(sed -n 's/^submitted simulation job \([0-9]*\)$/\1/p' "$tmp/submit1.txt")
arr=$(sed -n 's/^submitted render array \([0-9]*\) .*/\1/p' "$tmp/submit1.txt")
[ -n "$sim" ] && [ -n "$arr" ] || fail "no job ids in the output of pbls farm submit"
# The render array waits for the simulation.
scontrol show job "$arr" | grep -q "Dependency=afterok:$sim" || fail "the render array does not depend on job $sim"
wait_jobs "$sim,$arr" 150
for j in "$sim" "${arr}_0" "${arr}_1"; do
  scontrol show job "$j" | grep -q "JobState=COMPLETED" || { scontrol show job "$j"; fail "job $j did not complete"; }
done
check_frames "$tmp/farm1" 0 7 "$tmp/ref1"
# Both tasks rendered (the claims shared the frames out).
tasks=$(grep -ho '"job": "[0-9_]*"' "$tmp"/farm1/.pbls-farm/records/*.json | sort -u | wc -l)
[ "$tasks" = 2 ] || fail "the frames were rendered by $tasks array task(s), expected 2"
"$pbls" farm status "$tmp/farm1" --json >"$tmp/status1.json" || fail "pbls farm status"
grep -q '"missing": \[\]' "$tmp/status1.json" && grep -q '"rendered_more_than_once": \[\]' "$tmp/status1.json" ||
  { cat "$tmp/status1.json"; fail "pbls farm status does not report 8 frames done once each"; }
echo "part 1: 8 frames by 2 array tasks, identical to the local render"

# --- 2. a task requeued in the middle of a frame
# Frames long enough (over a second each on a task's one CPU) that the requeue
# lands before the claimed frame is done: at 6 spp a frame could finish in
# the moment between finding the claim and the requeue's signal, and its
# record was then the killed process's.
opts=(--spp 48 --resolution 96x72)
"$pbls" render "$scene" --out "$tmp/ref2" --frames 0-5 "${opts[@]}" --no-claim --quiet || fail "local render 2"
"$pbls" farm submit "$scene" --out "$tmp/farm2" --frames 0-5 --tasks 2 --cpus-per-task 1 "${opts[@]}" \
  >"$tmp/submit2.txt" || fail "pbls farm submit 2"
sim=$(sed -n 's/^submitted simulation job \([0-9]*\)$/\1/p' "$tmp/submit2.txt")
arr=$(sed -n 's/^submitted render array \([0-9]*\) .*/\1/p' "$tmp/submit2.txt")
# Wait for task 1 to hold a claim on a frame it has not finished.
victim="" frame="" pid=""
for _ in $(seq 240); do
  for d in "$tmp"/farm2/.pbls-farm/claims/*/; do
    [ -d "$d" ] || continue
    c="$d$(ls "$d" | sort -n | tail -n 1)"
    if grep -q "^job ${arr}_1\$" "$c" && ! grep -q '^released' "$c"; then
      frame=$(basename "$d")
      pid=$(sed -n 's/^pid //p' "$c")
      victim="${arr}_1"
      break 2
    fi
  done
  sleep 0.25
done
[ -n "$victim" ] || fail "task ${arr}_1 never claimed a frame"
ls "$tmp"/farm2/.pbls-farm/records/"$frame".*.json >/dev/null 2>&1 && fail "frame $frame finished before the requeue"
scontrol requeue "$victim" || fail "scontrol requeue $victim"
echo "requeued $victim while it rendered $frame (pid $pid)"
# A requeued job waits for its begin time; start it now.
sleep 1
scontrol update jobid="$victim" StartTime=now >/dev/null 2>&1 || true
wait_jobs "$sim,$arr" 150
check_frames "$tmp/farm2" 0 5 "$tmp/ref2"
scontrol show job "$victim" | grep -q "Restarts=1" || { scontrol show job "$victim"; fail "$victim was not requeued"; }
# The interrupted frame was finished by another process than the one killed.
grep -q "\"pid\": $pid," "$tmp"/farm2/.pbls-farm/records/"$frame".*.json && fail "frame $frame's record is from the killed process"
took=$(grep -l '"took_over": {' "$tmp"/farm2/.pbls-farm/records/*.json | wc -l)
echo "part 2: requeued mid-frame; all 6 frames complete, once each ($took claim takeover(s))"
exit 0
