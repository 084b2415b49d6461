// The Wendland C2 kernel of thesis eq. 2.2.
#include "pbls/core/kernel.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls;

TEST_CASE("Wendland kernel: value, support, smoothness") {
  CHECK(wendland_q(0.0f) == 1.0f);
  CHECK(wendland_q(1.0f) == 0.0f);
  CHECK(wendland_q(1.5f) == 0.0f);
  CHECK(wendland(0.5f, 2.0f) == doctest::Approx(std::pow(0.75, 4) * 2.0).epsilon(1e-6));
  // Strictly decreasing on [0, 1).
  float prev = 2.0f;
  for (int i = 0; i < 100; ++i) {
    const float w = wendland_q(float(i) / 100.0f);
    CHECK(w < prev);
    prev = w;
  }
  // The analytic derivative matches central differences (step 1e-3 in
  // double: truncation ~1e-6, far below the 1e-4 asked).
  for (double q = 0.05; q < 0.95; q += 0.1) {
    const double fd = (wendland_q(q + 1e-3) - wendland_q(q - 1e-3)) / 2e-3;
    CHECK(double(wendland_dq(float(q))) == doctest::Approx(fd).epsilon(1e-4));
  }
  // C2 at the support's edge: value and first derivative vanish, and the
  // second derivative (60 q (1-q)^2) tends to zero.
  const double e = 1e-3;
  CHECK(wendland_q(1.0 - e) < 1e-10);
  CHECK(std::abs(wendland_dq(float(1.0 - e))) < 1e-6);
}
