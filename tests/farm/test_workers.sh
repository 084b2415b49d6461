#!/bin/bash
# Concurrent local workers on one output folder (render/sequence.h, claims):
# three `pbls render` processes started at once on the same frames render
# each frame exactly once (one render record per frame, written by whoever
# claimed it), and every output is complete and pixel-identical to a single
# worker's render. Three cases: a camera-only sequence, a simulated one run
# whole by every worker, and one rendered --from-caches after
# --simulate-only.
#   test_workers.sh PBLS SOURCE_DIR
set -u
pbls="$1"
src="$2"
tmp="$(mktemp -d /tmp/pbls-workers-test.XXXXXX)"
trap 'rc=$?; [ "$rc" = 0 ] && rm -rf "$tmp" || echo "kept $tmp"; exit $rc' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# A camera-only sequence: a turntable around a sphere's level set.
cat >"$tmp/spin.json" <<'JSON'
{
  "version": 1,
  "camera": {"type": "pinhole", "eye": [0, 0.6, 2.6], "target": [0, 0.4, 0], "fov": 35,
             "animation": {"type": "turntable", "axis": [0, 1, 0], "degrees": 90}},
  "film": {"resolution": [64, 48]},
  "integrator": {"type": "path", "spp": 2, "max_depth": 3, "seed": 3},
  "materials": {"m": {"type": "diffuse", "albedo": [0.7, 0.5, 0.3]}},
  "lights": [{"type": "environment", "radiance": [1, 1, 1]}],
  "shapes": [
    {"type": "quad", "corner": [-4, 0, -4], "edge_u": [0, 0, 8], "edge_v": [8, 0, 0], "material": "m"},
    {"type": "level_set", "material": "m", "shape": {"type": "box", "half_extents": [0.4, 0.3, 0.2]},
     "spacing": 0.05, "transform": {"translate": [0, 0.4, 0]}}
  ],
  "sequence": {"frames": 9, "fps": 24}
}
JSON

# check NAME OUT REF FRAMES: outputs identical to REF's, one record each.
check() {
  local name="$1" out="$2" ref="$3" n="$4" k f
  for k in $(seq 0 $(( n - 1 ))); do
    f=$(printf '%s.%04d' "$name" "$k")
    cmp -s "$out/$f.png" "$ref/$f.png" || fail "$out: frame $k: PNG missing or different from the single worker's"
    idiff -fail 0 -warn 0 "$out/$f.exr" "$ref/$f.exr" >/dev/null || fail "$out: frame $k: EXR pixels differ"
    local r
    r=$(find "$out/.pbls-farm/records" -name "$f.*.json" 2>/dev/null | wc -l)
    [ "$r" = 1 ] || fail "$out: frame $k was rendered $r times"
  done
  [ -z "$(find "$out" -name '*.pbls-tmp.*')" ] || fail "$out: temporaries left"
  local pids
  pids=$(grep -ho '"pid": [0-9]*' "$out"/.pbls-farm/records/*.json | sort -u | wc -l)
  echo "$out: $n frames, rendered once each by $pids of the 3 workers"
  [ "$pids" -ge 2 ] || fail "$out: one worker rendered every frame: the workers did not run at the same time"
}

# workers OUT ARGS...: three at once; all must succeed.
workers() {
  local out="$1" p1 p2 p3
  shift
  "$pbls" render "$@" --out "$out" --worker 0/3 --quiet & p1=$!
  "$pbls" render "$@" --out "$out" --worker 1/3 --quiet & p2=$!
  "$pbls" render "$@" --out "$out" --worker 2/3 --quiet & p3=$!
  wait $p1 || fail "worker 0 failed"
  wait $p2 || fail "worker 1 failed"
  wait $p3 || fail "worker 2 failed"
}

# 1. camera only
"$pbls" render "$tmp/spin.json" --out "$tmp/spin_ref" --no-claim --quiet || fail "single worker"
workers "$tmp/spin" "$tmp/spin.json" --threads 1
check spin "$tmp/spin" "$tmp/spin_ref" 9

# 2. simulated, every worker simulating (each claims the frames it renders)
scene="$src/scenes/csg_sequence.json"
opts=(--frames 0-8 --spp 2 --resolution 64x48 --threads 1)
"$pbls" render "$scene" --out "$tmp/csg_ref" "${opts[@]}" --no-claim --quiet || fail "single worker (simulated)"
workers "$tmp/csg" "$scene" "${opts[@]}"
check csg_sequence "$tmp/csg" "$tmp/csg_ref" 9

# 3. simulated, two stages
"$pbls" render "$scene" --out "$tmp/staged" "${opts[@]}" --simulate-only --quiet || fail "--simulate-only"
[ -z "$(find "$tmp/staged" -name '*.png')" ] || fail "--simulate-only rendered images"
[ "$(find "$tmp/staged" -name '*.ply' | wc -l)" = 9 ] || fail "--simulate-only did not write 9 caches"
workers "$tmp/staged" "$scene" "${opts[@]}" --from-caches
check csg_sequence "$tmp/staged" "$tmp/csg_ref" 9
exit 0
