#!/bin/sh
# Runs a fuzz target in libFuzzer's fork mode with out-of-memory, hangs and
# crashes counted and skipped, then sorts the crashes: one whose sanitizer
# report's top frame lies inside Debian's uninstrumented assimp or OpenVDB
# (known/README.md) is theirs and counted; any other crash, or a sanitizer
# report from our code, fails. (Fork mode's own exit code is that of its
# last failing child, 71 for an OOM, even with -ignore_ooms.)
#   run_fork.sh FUZZER ARGS...
log=$(mktemp)
"$@" -fork=1 -ignore_ooms=1 -ignore_timeouts=1 -ignore_crashes=1 >"$log" 2>&1
tail -n 5 "$log"
last=$(grep 'oom/timeout/crash:' "$log" | tail -n 1)
echo "last status: $last"
# Each report: its kind (the ERROR line, or a UBSan "runtime error") and its
# top frame ("#0 ..."). A UBSan report comes only from instrumented code,
# ours; an ASan report with the top frame in the libraries is theirs.
ours=$(awk '
  /runtime error:/ { print "ours: " $0; next }
  /ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer: deadly signal)/ { want = $0; next }
  want != "" && /^ *#0 / {
    if ($0 !~ /libassimp\.so|libopenvdb\.so/) print "ours: " want " at " $0
    else lib++
    want = ""
  }
  END { if (lib) print "library: " lib " reports with the top frame in libassimp or libopenvdb" > "/dev/stderr" }
' "$log")
if [ -n "$ours" ]; then
  echo "$ours"
  cat "$log"
  rm -f "$log"
  exit 1
fi
rm -f "$log"
