// Skipping a test case whose input is absent (a mesh the build could not
// fetch), so that ctest reports it as "Skipped", not "Passed".
#pragma once

#include <doctest/doctest.h>

/// Ends the current test case as skipped, saying why. ctest tells a skip by
/// the phrase "skipping this test: " in the output (SKIP_REGULAR_EXPRESSION,
/// set on every suite by pbls_add_test_suite in tests/CMakeLists.txt);
/// doctest itself counts the case as passed, and so would ctest a case that
/// failed a check before skipping: skip before the first check. `why` is
/// streamed: PBLS_SKIP_TEST("no " << path).
#define PBLS_SKIP_TEST(why)                  \
  do {                                       \
    MESSAGE("skipping this test: " << why); \
    return;                                  \
  } while (0)
