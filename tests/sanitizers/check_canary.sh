#!/bin/sh
# check_canary.sh CANARY MODE EXPECTED: runs the deliberately faulty
# program under the test environment (the debug-asan preset's ASAN_OPTIONS,
# UBSAN_OPTIONS, LSAN_OPTIONS) and passes only when it exits non-zero with
# the sanitizer report EXPECTED on stderr and never got past the error
# ("not halted"). So a sanitizer leg whose flags or options stopped halting
# (or stopped instrumenting) fails here, not silently.
set -u
canary=$1 mode=$2 expected=$3
out=$("$canary" "$mode" 2>&1)
status=$?
printf '%s\n' "$out" | head -20
if [ "$status" -eq 0 ]; then
  echo "check_canary: '$mode' exited 0: the sanitizer did not stop the program" >&2
  exit 1
fi
if printf '%s\n' "$out" | grep -q "not halted"; then
  echo "check_canary: '$mode' ran past the error (halt_on_error off?)" >&2
  exit 1
fi
if ! printf '%s\n' "$out" | grep -q "$expected"; then
  echo "check_canary: '$mode' exited $status without the report '$expected'" >&2
  exit 1
fi
echo "check_canary: '$mode' stopped with '$expected' (exit $status)"
