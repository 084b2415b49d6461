# One doctest executable per module; doctest_discover_tests registers every
# TEST_CASE with ctest so that `ctest -j` spreads them over the cores.
include(doctest)

add_library(pbls_test_main STATIC test_main.cpp)
target_link_libraries(pbls_test_main PUBLIC doctest::doctest)
# test_skip.h, for every suite.
target_include_directories(pbls_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# pbls_add_test_suite(NAME sources...): a doctest executable registered with
# ctest, test names prefixed by the suite name. PBLS_SOURCE_DIR and
# PBLS_BINARY_DIR let tests find scenes, reference images and build outputs.
# Tests run with PBLS_CACHE_DIR set to <build>/test-cache. A test that
# prints "skipping this test: " (PBLS_SKIP_TEST, test_skip.h) is reported by
# ctest as skipped.
function(pbls_add_test_suite name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pbls_test_main pbls_options)
  target_compile_definitions(${name} PRIVATE PBLS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             PBLS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Compile time, which is most of CI's (tests/README.md, "Time"): a suite's
  # own code is batched into unity translation units (cmake/unity_build.cmake
  # lists the files that must stay alone) and optimised at -O1 in the
  # optimised builds. The code under test, the libraries and the program,
  # keeps the build type's flags (-O3 in Release), so what the suites
  # measure is what ships; only the test cases' own loops and the library
  # templates they instantiate themselves run at -O1. Measured (one file a
  # unit at -O3 against batches at -O1, same idle machine): test_evolution
  # 59.6 against 23.4 s of compile CPU, test_render 65.6 against 29.9 s; the
  # suites' run time unchanged (tests/README.md, "Time").
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON)
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release,RelWithDebInfo,MinSizeRel>:-O1>)
  # Mesh conversions a test triggers through the default cache stay in the
  # build tree, never in the user's ~/.cache.
  doctest_discover_tests(${name} TEST_PREFIX "${name}: "
                         PROPERTIES ENVIRONMENT "PBLS_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache"
                                    SKIP_REGULAR_EXPRESSION "skipping this test: ")
endfunction()

# ctest splits a discovered case's name at ';' (a CMake list), so a case
# named "a; b" was registered as "b", whose filter matched no case and
# passed with nothing run. No case name may hold one.
add_test(NAME "tests: no test case name holds a ';' (ctest would run none of it)"
         COMMAND sh -c "! grep -rn --include=*.cpp 'TEST_CASE(\"[^\"]*;' '${CMAKE_CURRENT_SOURCE_DIR}'")

add_subdirectory(core)
add_subdirectory(shading)
add_subdirectory(imaging)
add_subdirectory(render)
add_subdirectory(evolution)
add_subdirectory(mesh)
add_subdirectory(vdb)
add_subdirectory(fluids)
# test_cli and test_sources run `pbls bench`: not in a build without the
# benchmarks (PBLS_BENCHMARKS=OFF, the debug-asan preset).
if(PBLS_BENCHMARKS)
  add_subdirectory(sources)
  add_subdirectory(cli)
endif()
add_subdirectory(farm)
# The sanitizer leg's check on itself (a deliberately faulty program that
# ASan, UBSan and LSan must stop), in an ASan+UBSan build only.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address" AND CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*undefined")
  add_subdirectory(sanitizers)
endif()
# libFuzzer targets (tests/fuzz/CMakeLists.txt), in the clang sanitizer build.
option(PBLS_FUZZ "Build the libFuzzer targets (clang; the debug-asan preset)" OFF)
if(PBLS_FUZZ)
  add_subdirectory(fuzz)
endif()

# The default build must run on x86-64 CPUs without AVX2 (the kernels are
# chosen at run time, pbls/core/include/pbls/core/simd.h). The program may
# hold AVX instructions only in those kernels (a scan of its code). With
# qemu's user-mode emulator installed, a subset of test_core and test_render
# runs on an emulated CPU without AVX: it must pass on the baseline kernels,
# and an AVX instruction run outside them is SIGILL. Skipped without qemu.
# Neither is registered for a PBLS_MARCH build, which needs its CPU, nor
# for a sanitizer build (other code generation; ASan's shadow memory under
# qemu-user).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$" AND NOT PBLS_MARCH AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  add_test(NAME "pbls: AVX instructions only in the run-time kernels"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_avx2_confined.sh $<TARGET_FILE:pbls>)
  find_program(PBLS_QEMU_X86_64 qemu-x86_64 DOC "qemu user-mode emulator (qemu-user), for the tests without AVX2")
  function(pbls_add_test_without_avx2 suite cases)
    set(name "${suite} without AVX2 (qemu Nehalem)")
    add_test(NAME "${name}"
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_without_avx2.sh "${PBLS_QEMU_X86_64}"
                     $<TARGET_FILE:${suite}> "--test-case=${cases}")
    set_tests_properties("${name}" PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                         ENVIRONMENT "PBLS_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache")
  endfunction()
  pbls_add_test_without_avx2(test_core "simd: the kernels*,MLS*,degenerate*,per-point*,convergence: circle*")
  pbls_add_test_without_avx2(test_render "intersection: rays from outside*")
endif()
