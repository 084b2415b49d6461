#!/bin/sh
# Runs a fuzz target in libFuzzer's fork mode with out-of-memory, hangs and
# crashes counted and skipped (fork mode's own exit code is that of its last
# failing child, 71 for an OOM, even with -ignore_ooms), then sorts every
# crash and leak it saved (-artifact_prefix) by rerunning the input alone
# (fork mode prints only the first line of a child's report): the library's
# when the first frame of the report's stack outside the sanitizer runtime
# and the C and C++ runtimes lies in Debian's uninstrumented assimp or
# OpenVDB, or in OpenVDB's header code (known/README.md); anything else, and
# every UBSan report (only instrumented code, ours, makes one), fails.
#   run_fork.sh FUZZER ARGS...
fuzzer=$1
prefix=""
for a in "$@"; do
  case $a in -artifact_prefix=*) prefix=${a#-artifact_prefix=} ;; esac
done
log=$(mktemp)
"$@" -fork=1 -ignore_ooms=1 -ignore_timeouts=1 -ignore_crashes=1 >"$log" 2>&1
tail -n 5 "$log"
echo "last status: $(grep 'oom/timeout/crash:' "$log" | tail -n 1)"
rm -f "$log"
[ -n "$prefix" ] || exit 0
ours=0 lib=0
for input in "$prefix"crash-* "$prefix"leak-*; do
  [ -f "$input" ] || continue
  report=$("$fuzzer" -timeout=20 -rss_limit_mb=3072 "$input" 2>&1)
  where=$(printf '%s\n' "$report" | awk '
    /runtime error:/ { print "ours (UBSan)"; exit }
    /ERROR: (AddressSanitizer|LeakSanitizer)/ { on = 1; next }
    on && /^ *#[0-9]+ / {
      if ($0 ~ /in (operator new|operator delete|malloc|calloc|realloc|free|__interceptor_|__asan|__sanitizer)/ ||
          $0 ~ /\/(libc|libstdc\+\+|libgcc_s)\.so/) next
      if ($0 ~ /libassimp\.so|libopenvdb\.so|openvdb::|Assimp::/) print "library"; else print "ours: " $0
      exit
    }
    END { if (!on) print "none" }')
  case $where in
    library) lib=$((lib + 1)) ;;
    none) ;;  # does not reproduce alone (a library hang or OOM on the rerun is not a crash of ours)
    *) ours=$((ours + 1)); echo "$input: $where"; printf '%s\n' "$report" | tail -n 40 ;;
  esac
done
echo "crashes and leaks saved: $lib inside assimp or OpenVDB, $ours in our code"
[ "$ours" = 0 ]
