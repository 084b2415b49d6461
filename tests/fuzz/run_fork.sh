#!/bin/sh
# Runs a fuzz target in libFuzzer's fork mode with out-of-memory and hangs
# ignored (inside Debian's assimp and OpenVDB, known/README.md) and passes
# unless a child crashed or a sanitizer reported: fork mode's own exit code
# is that of its last failing child (71 for an OOM) even with -ignore_ooms.
#   run_fork.sh FUZZER ARGS...
log=$(mktemp)
"$@" -fork=1 -ignore_ooms=1 -ignore_timeouts=1 >"$log" 2>&1
tail -n 5 "$log"
last=$(grep 'oom/timeout/crash:' "$log" | tail -n 1)
echo "last status: $last"
crashes=$(printf '%s\n' "$last" | sed -n 's|.*oom/timeout/crash: *[0-9]*/[0-9]*/\([0-9]*\).*|\1|p')
if grep -qE 'ERROR: (AddressSanitizer|UndefinedBehaviorSanitizer|LeakSanitizer)|runtime error:' "$log" ||
   [ "${crashes:-1}" != 0 ]; then
  cat "$log"
  rm -f "$log"
  exit 1
fi
rm -f "$log"
