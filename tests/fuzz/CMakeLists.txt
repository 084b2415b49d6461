# libFuzzer targets for the readers of hostile input: scene files, PLY point
# caches, meshes (assimp and our repair), .vdb files. Built only by a clang
# build with PBLS_FUZZ (the debug-asan preset, which also builds everything
# with ASan and UBSan and libFuzzer's coverage instrumentation,
# -fsanitize=fuzzer-no-link), so one sanitizer build serves the suite and
# the fuzzers.
#
# ctest runs each target twice: over the regression inputs in
# regressions/<target>/ (every crash a fuzzer ever found, run once each,
# must not crash again), and a short fuzzing run from the seed corpus in
# corpus/<target>/ (a fixed seed and 20000 executions, at most 60 s on a
# loaded machine; fuzz_mesh and fuzz_vdb 30 s in fork mode; new inputs go
# to the build tree, never into the sources). A long run:
#   tests/fuzz/run_long.sh build/debug-asan EXECUTIONS
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "PBLS_FUZZ needs clang (libFuzzer); use the debug-asan preset")
endif()

set(fuzz_runs 20000 CACHE STRING "Executions of each fuzz target's short run in ctest")

function(pbls_add_fuzzer name)
  cmake_parse_arguments(F "IGNORE_HANGS" "DICT;MAX_LEN" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS} pbls_options)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  string(REPLACE "fuzz_" "" short ${name})
  set(dict_arg "")
  if(F_DICT)
    set(dict_arg "-dict=${CMAKE_CURRENT_SOURCE_DIR}/${F_DICT}")
  endif()
  set(work "${CMAKE_CURRENT_BINARY_DIR}/work/${short}")
  file(MAKE_DIRECTORY "${work}/corpus")
  # Every regression input, run once (libFuzzer runs the files it is given).
  file(GLOB regressions CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/regressions/${short}/*")
  if(regressions)
    # -timeout: a hang is a finding too (regressions/ply/empty-element-count-2e63-exact).
    add_test(NAME "${name}: the regression inputs" COMMAND ${name} -timeout=60 ${regressions})
    set_tests_properties("${name}: the regression inputs" PROPERTIES ENVIRONMENT "TMPDIR=${work}")
  endif()
  if(F_IGNORE_HANGS)
    # Debian's assimp and OpenVDB hang, exhaust memory or crash on some
    # inputs (known/README.md): fork mode counts those and goes on; a crash
    # or a sanitizer report in our code still fails (run_fork.sh).
    set(test "${name}: 30 s from the seed corpus (fork mode, library hangs, OOMs and crashes counted)")
    add_test(NAME "${test}"
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_fork.sh $<TARGET_FILE:${name}> -max_total_time=30 -seed=1 -max_len=${F_MAX_LEN}
                     -rss_limit_mb=3072 -timeout=20 -artifact_prefix=${work}/ ${dict_arg} "${work}/corpus"
                     "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${short}")
  else()
    set(test "${name}: ${fuzz_runs} executions from the seed corpus")
    add_test(NAME "${test}"
             COMMAND ${name} -runs=${fuzz_runs} -max_total_time=60 -seed=1 -max_len=${F_MAX_LEN} -rss_limit_mb=3072 -timeout=20
                     -artifact_prefix=${work}/ ${dict_arg} "${work}/corpus" "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${short}")
  endif()
  set_tests_properties("${test}" PROPERTIES ENVIRONMENT "TMPDIR=${work}" TIMEOUT 600)
endfunction()

# -max_len: twice the largest seed, rounded up (the scene seeds are up to
# 2 KB, the PLY ones 0.7 KB, the meshes 8.3 KB); the .vdb seeds are 38 and
# 75 KB (OpenVDB stores a dense 8^3 leaf per 512 voxels and the internal
# nodes' child masks), and a longer -max_len than the seed is what keeps it
# whole: libFuzzer truncates every input to -max_len, so the earlier 65536
# fed fuzz_vdb only a broken tetrahedron. The same limits in run_long.sh.
pbls_add_fuzzer(fuzz_scene SOURCES fuzz_scene.cpp LIBS pbls::render DICT scene.dict MAX_LEN 4096)
pbls_add_fuzzer(fuzz_ply SOURCES fuzz_ply.cpp LIBS pbls::io MAX_LEN 2048)
pbls_add_fuzzer(fuzz_mesh SOURCES fuzz_mesh.cpp LIBS pbls::mesh IGNORE_HANGS MAX_LEN 16384)
pbls_add_fuzzer(fuzz_vdb SOURCES fuzz_vdb.cpp LIBS pbls::io IGNORE_HANGS MAX_LEN 81920)
