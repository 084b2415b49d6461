#!/bin/bash
# Regression use by default (registered by tests/render/CMakeLists.txt):
# two renders of scenes/default.json that differ only in their seed carry
# the variance layer and sample count without asking, so `pbls diff` runs
# its Z-test and passes; the same scene with its key light off fails (a
# per-pixel test at 16 samples has little power: measured, a 5% or even a
# 2x brighter light passes at 160x90 and 16 spp, and with Student's t the
# light turned off too, so that pair is rendered at 80x45 and 64 spp;
# tests/README.md);
# with the variance layer turned off ("layers": []) `pbls diff` falls back
# to its tolerance and says so, naming the missing layer.
#   diff_default.sh PBLS SCENES_DIR WORK_DIR
set -u
pbls=$1 scenes=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
cd "$work" || exit 1
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
small="--resolution 160x90 --spp 16 --quiet"
"$pbls" render "$scenes/default.json" $small --seed 1 --out a || fail "render a"
"$pbls" render "$scenes/default.json" $small --seed 2 --out b || fail "render b"
sed 's/"radiance": 5.8}/"radiance": 0.0}/' "$scenes/default.json" >default.json
grep -q '"radiance": 0.0}' default.json || fail "could not turn off the light in the copy of default.json"
# At 16 spp Student's t (15 degrees of freedom, the sample count the
# renderer stamps) finds no pixel of the light turned off (max z 6.8); at
# 64 spp and a quarter of the pixels (the same work) it does.
deep="--resolution 80x45 --spp 64 --quiet"
"$pbls" render "$scenes/default.json" $deep --seed 1 --out a64 || fail "render a64"
"$pbls" render default.json $deep --seed 2 --out dark || fail "render dark"
sed 's/"film": {/"film": {"layers": [], /' "$scenes/default.json" >default.json
"$pbls" render default.json $small --seed 1 --out novar_a || fail "render novar a"
"$pbls" render default.json $small --seed 2 --out novar_b || fail "render novar b"

"$pbls" diff a/default.exr b/default.exr >same.txt
rc=$?
echo "seeds 1 and 2: $(cat same.txt)"
[ "$rc" -eq 0 ] || fail "two seeds of the default scene differ (exit $rc)"
grep -q "alpha 0.01, Sidak" same.txt || fail "not the Z-test: $(cat same.txt)"
"$pbls" diff a64/default.exr dark/default.exr >dark.txt
rc=$?
echo "key light off: $(cat dark.txt)"
[ "$rc" -eq 1 ] || fail "the scene without its key light passes (exit $rc)"
"$pbls" diff novar_a/default.exr novar_b/default.exr >novar.txt
echo "no variance layer: $(cat novar.txt)"
grep -q "fell back to a fixed tolerance: neither image has a variance layer" novar.txt ||
  fail "the fallback is not announced: $(cat novar.txt)"
[ "$failures" -eq 0 ] || exit 1
echo "diff_default: passed"
