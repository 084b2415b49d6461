# The sanitizer leg checks itself: a deliberately faulty program
# (canary.cpp), built with the preset's flags, must be stopped by
# AddressSanitizer, UndefinedBehaviorSanitizer and LeakSanitizer with their
# reports, under the same test environment as the suite (check_canary.sh).
# Registered only in an ASan+UBSan build (the debug-asan preset).
add_executable(sanitizer_canary canary.cpp)
# No warnings target: the faults are the point.
foreach(check
        "heap-overflow|AddressSanitizer: heap-buffer-overflow|a one-past-the-end read is stopped by AddressSanitizer"
        "signed-overflow|runtime error: signed integer overflow|a signed overflow is stopped by UBSan"
        "leak|LeakSanitizer: detected memory leaks|a leak is reported by LeakSanitizer")
  string(REPLACE "|" ";" parts "${check}")
  list(GET parts 0 mode)
  list(GET parts 1 expected)
  list(GET parts 2 title)
  add_test(NAME "sanitizers: ${title}"
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_canary.sh $<TARGET_FILE:sanitizer_canary> ${mode} "${expected}")
  set_tests_properties("sanitizers: ${title}" PROPERTIES LABELS sanitize TIMEOUT 60)
endforeach()

# `sanitize`: what CI's sanitizer leg builds (.ci/quickstart sanitize;
# tests/README.md, "Sanitizers"). Every library is compiled (the program
# links them all) and run by the program's tests (every shipped scene
# rendered small, the farm's scripts), the fuzz targets (scene reader,
# PLY, meshes through assimp and repair, .vdb), and the suites below. The
# other suites run in the release leg; under ASan their build alone would
# take the leg over CI's budget. ctest's placeholders for suites not built
# ("<suite>_NOT_BUILT") are excluded by the leg.
set(pbls_sanitize_suites test_core test_farm test_mesh)
add_custom_target(sanitize)
add_dependencies(sanitize pbls sanitizer_canary ${pbls_sanitize_suites})
if(PBLS_FUZZ)
  add_dependencies(sanitize fuzz_scene fuzz_ply fuzz_mesh fuzz_vdb)
endif()
