#!/bin/sh
# Renders one shipped scene small, as a new user would, and checks what it
# wrote (registered for every scenes/*.json by tests/render/CMakeLists.txt):
# a still once; a sequence for its first two frames, then once more, which
# must find both frames (and a simulation's point caches) done and render
# nothing. Each EXR must read back (`pbls diff` of the file with itself).
# A scene whose CGAL mesh is not on the data search path is skipped (exit
# 77), or fails when $CI is set; MESH_SCENES=skip skips those scenes with
# the reason (the sanitizer build, where converting them takes too long).
#   render_shipped.sh PBLS SCENE.json OUT_DIR
set -eu
pbls=$1 scene=$2 out=$3
name=$(basename "$scene" .json)
rm -rf "$out"
mkdir -p "$out"

mesh=$(sed -n 's/.*"mesh": *"\(cgal\/[^"]*\)".*/\1/p' "$scene" | head -n 1)
if [ -n "$mesh" ]; then
  if [ "${MESH_SCENES:-}" = skip ]; then
    echo "skipping this test: $name converts $mesh at the scene's spacing, minutes in this unoptimised build; the release preset renders it"
    exit 77
  fi
  found=""
  for d in $(printf '%s' "${PBLS_DATA_PATH:-}" | tr ':' ' ') "${XDG_DATA_HOME:-$HOME/.local/share}/pbls"; do
    [ -f "$d/$mesh" ] && found="$d/$mesh"
  done
  if [ -z "$found" ]; then
    ci=${CI:-}
    if [ -n "$ci" ] && [ "$ci" != 0 ] && [ "$ci" != false ]; then
      echo "render_shipped: $name needs $mesh, which is not on the data search path, and CI is set" >&2
      exit 1
    fi
    echo "skipping this test: $name needs $mesh, not on the data search path (the build fetches CGAL's meshes; see tests/mesh/CMakeLists.txt)"
    exit 77
  fi
fi

fail() {
  echo "render_shipped: $name: $*" >&2
  exit 1
}
small="--resolution 24x16 --spp 2 --threads 2 --quiet --out $out"
if grep -q '"sequence"' "$scene"; then
  # shellcheck disable=SC2086
  "$pbls" render "$scene" $small --frames 0-1 --stats "$out/first.json" || fail "the first run failed"
  for k in 0 1; do
    for ext in exr png; do
      f=$(ls "$out"/"$name".*"$k"."$ext" 2>/dev/null | head -n 1)
      [ -n "$f" ] && [ -s "$f" ] || fail "frame $k: no .$ext written"
    done
  done
  grep -q '"rendered": true' "$out/first.json" || fail "the first run rendered no frame"
  # The second run resumes: both frames are there, nothing is rendered.
  # shellcheck disable=SC2086
  "$pbls" render "$scene" $small --frames 0-1 --stats "$out/second.json" || fail "the second run failed"
  if grep -q '"rendered": true' "$out/second.json"; then fail "the second run rendered again instead of resuming"; fi
  if grep -q '"simulation"' "$scene"; then
    ls "$out"/"$name".*1.ply >/dev/null 2>&1 || fail "a simulated sequence wrote no point cache for frame 1"
    grep -q '"simulated_steps": 0' "$out/second.json" || fail "the second run simulated again instead of reading the caches"
  fi
else
  # shellcheck disable=SC2086
  "$pbls" render "$scene" $small || fail "the render failed"
  for ext in exr png; do [ -s "$out/$name.$ext" ] || fail "no $name.$ext written"; done
fi
for f in "$out"/*.exr; do
  "$pbls" diff "$f" "$f" --quiet || fail "$f does not read back as an image equal to itself"
done
ls "$out"/.*pbls-tmp* >/dev/null 2>&1 && fail "temporary files left behind"
echo "render_shipped: $name rendered and checked"
