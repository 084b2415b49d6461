// Skipping a test case whose input is absent (a mesh the build could not
// fetch), so that ctest reports it as "Skipped", not "Passed"; and, in a CI
// run, failing it instead, so that CI cannot pass without the real input.
#pragma once

#include <doctest/doctest.h>

#include <cstdlib>
#include <string>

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

namespace pbls_test {

/// True when $CI is set to anything but "", "0" or "false" (GitHub Actions,
/// GitLab and most CI systems set CI=true; .ci/run does).
inline bool in_ci() {
  const char* ci = std::getenv("CI");
  if (!ci) return false;
  const std::string v = ci;
  return !(v.empty() || v == "0" || v == "false");
}

}  // namespace pbls_test

/// The test case's real input is missing (`found` is false): skipped as
/// PBLS_SKIP_TEST does, except under CI ($CI set), where it fails naming
/// what is missing. Use before the first check.
#define PBLS_REQUIRE_INPUT(found, why)                                                     \
  do {                                                                                     \
    if (!(found)) {                                                                        \
      if (pbls_test::in_ci()) FAIL("a real input is missing and CI is set: " << why);     \
      PBLS_SKIP_TEST(why);                                                                 \
    }                                                                                      \
  } while (0)
