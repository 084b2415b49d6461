#!/bin/sh
# ctest wrapper for tests/fluids/blender_dam_break.py: runs Blender's
# Mantaflow dam break at 10 cells per a with --check (the script's volume,
# Z(0) and no-runaway checks). Blender is not a CI dependency: without it
# the test exits 77, which ctest reports as skipped (SKIP_RETURN_CODE).
script="$1"
blender="${PBLS_BLENDER:-blender}"
if ! command -v "$blender" >/dev/null 2>&1; then
  echo "skipping this test: Blender ($blender) is not installed"
  exit 77
fi
exec "$blender" -b --factory-startup -noaudio --python-exit-code 1 --python "$script" -- --cells 10 --check
