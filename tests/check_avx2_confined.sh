#!/bin/sh
# check_avx2_confined.sh PROGRAM
# Fails if PROGRAM holds an AVX (VEX-encoded) instruction outside the
# functions whose names contain "avx2": the kernels chosen at run time
# (pbls/core/include/pbls/core/simd.h). Anywhere else such an instruction
# would be SIGILL on a CPU without AVX. The code linked into PROGRAM
# statically is all compiled here; shared libraries (Embree, TBB, libc)
# choose their own code at run time and are not scanned.
set -eu
objdump -d --no-show-raw-insn -C "$1" | awk -F '\t' '
  /^[0-9a-f]+ <.*>:$/ { fn = $0; next }
  NF >= 2 {
    split($2, w, " ")
    m = w[1]
    # AVX instructions are the v-prefixed mnemonics (verr, verw and the vm*
    # virtualisation instructions are not AVX), and BMI1/2 is VEX-encoded too.
    vex = (m ~ /^v/ && m !~ /^(verr|verw|vm)/) || m ~ /^(andn|bextr|blsi|blsmsk|blsr|bzhi|mulx|pdep|pext|rorx|sarx|shlx|shrx)$/
    if (vex && fn !~ /avx2/ && !(fn in seen)) { seen[fn] = 1; bad++; print "AVX outside the kernels: " fn " (" $2 ")" }
    if (vex && fn ~ /avx2/) kernels[fn] = 1
  }
  END {
    n = 0; for (k in kernels) n++
    printf "%d kernel functions with AVX, %d other functions with AVX\n", n, bad
    # No kernel at all means the scan or the build is not what it assumes.
    exit (bad > 0 || n == 0) ? 1 : 0
  }'
