#!/bin/bash
# The shipped turntable (scenes/fandisk_turntable.json, 48 frames) on the
# throwaway one-node Slurm cluster of tests/farm/slurm_cluster.sh: wall time
# of the whole sequence submitted with `pbls farm submit` as one array task
# and as two (one CPU and one render thread each), against one local
# process rendering the same frames with one thread (--no-claim), and the
# per-frame overhead of claiming and scheduling derived from them. Prints
# JSON. Needs root and the Debian packages slurm-wlm and munge.
#   renderer/bench/measure_cluster.sh PBLS [WxH] [SPP]     (default 96x96, 4 spp)
set -u
pbls="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
res="${2:-96x96}"
spp="${3:-4}"
src="$(cd "$(dirname "$0")/../.." && pwd)"
. "$src/tests/farm/slurm_cluster.sh"
tmp="$(mktemp -d /tmp/pbls-measure-cluster.XXXXXX)"
chmod 0755 "$tmp"
trap 'cluster_stop; rm -rf "$tmp"' EXIT
scene="$src/scenes/fandisk_turntable.json"
name=fandisk_turntable
# One mesh cache for every process, filled before timing (the conversion
# is not what is measured).
export PBLS_CACHE_DIR="$tmp/cache"
now() { date +%s.%N; }
calc() { awk "BEGIN { printf \"%.4f\", $1 }"; }
"$pbls" render "$scene" --out "$tmp/warm" --frames 0 --resolution 8x8 --spp 1 --quiet --no-claim >&2 || exit 1
cluster_start "$tmp/cluster" >&2 || exit $?

t0=$(now)
"$pbls" render "$scene" --out "$tmp/local" --resolution "$res" --spp "$spp" --threads 1 --no-claim --quiet || exit 1
local_wall=$(calc "$(now) - $t0")

# frame seconds (build + render) summed over the records of $1
frame_sum() {
  cat "$1"/.pbls-farm/records/*.json | sed -n 's/.*"build_seconds": \([0-9.e+-]*\), "render_seconds": \([0-9.e+-]*\),.*/\1 \2/p' |
    awk '{s += $1 + $2} END {printf "%.3f", s}'
}
declare -A wall sum
for tasks in 1 2; do
  out="$tmp/t$tasks"
  t0=$(now)
  "$pbls" farm submit "$scene" --out "$out" --tasks "$tasks" --cpus-per-task 1 --resolution "$res" --spp "$spp" \
    >"$tmp/submit$tasks.txt" || exit 1
  arr=$(sed -n 's/^submitted render array \([0-9]*\) .*/\1/p' "$tmp/submit$tasks.txt")
  n=0
  while [ -n "$(squeue -h -j "$arr" 2>/dev/null)" ]; do
    n=$(( n + 1 )); [ "$n" -lt 6000 ] || { echo "timed out" >&2; exit 1; }
    sleep 0.1
  done
  wall[$tasks]=$(calc "$(now) - $t0")
  sum[$tasks]=$(frame_sum "$out")
  [ "$(ls "$out"/$name.*.png | wc -l)" = 48 ] || { echo "frames missing in $out" >&2; exit 1; }
done
frames=48
cat <<JSON
{
  "benchmark": "farm-cluster",
  "scene": "scenes/fandisk_turntable.json",
  "frames": $frames,
  "resolution": "$res",
  "spp": $spp,
  "cpus": $(nproc),
  "note": "one-node Slurm on 127.0.0.1; each task 1 CPU, 1 render thread; wall from sbatch to the last task's end",
  "local_one_process_seconds": $local_wall,
  "cluster_one_task_seconds": ${wall[1]},
  "cluster_two_tasks_seconds": ${wall[2]},
  "speedup_two_tasks": $(calc "${wall[1]} / ${wall[2]}"),
  "frame_seconds_sum_one_task": ${sum[1]},
  "frame_seconds_sum_two_tasks": ${sum[2]},
  "overhead_per_frame_seconds_one_task": $(calc "(${wall[1]} - ${sum[1]}) / $frames"),
  "overhead_per_frame_seconds_vs_local": $(calc "(${wall[1]} - $local_wall) / $frames")
}
JSON
