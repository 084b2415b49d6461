#!/bin/sh
# run_without_avx2.sh QEMU PROGRAM [ARGS...]
# Runs PROGRAM in qemu's user-mode emulator as a Nehalem, an x86-64 CPU with
# SSE4.2 and without AVX, AVX2 or FMA; an AVX instruction there is SIGILL.
# PBLS_EXPECT_SIMD tells the simd test which kernels the detection must pick.
# Exits 77 (ctest's SKIP_RETURN_CODE here) when QEMU is not an executable.
qemu=$1
shift
if [ ! -x "$qemu" ]; then
  echo "qemu-x86_64 not found (Debian package qemu-user): skipped"
  exit 77
fi
PBLS_EXPECT_SIMD=baseline exec "$qemu" -cpu Nehalem "$@"
