// The distributions behind the Z-test (image_diff.h), against closed forms.
#include "render/imaging/image_diff.h"

#include "pbls/base/error.h"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

using namespace pbls;
using namespace pbls::render;

TEST_CASE("p-values of the normal and Student t distributions, and the Sidak level") {
  SUBCASE("normal two-sided p-values") {
    CHECK(normal_two_sided_p(0.0) == 1.0);
    CHECK(normal_two_sided_p(1.959963985) == doctest::Approx(0.05).epsilon(1e-8));
    CHECK(normal_two_sided_p(-2.575829304) == doctest::Approx(0.01).epsilon(1e-8));
    CHECK(normal_two_sided_p(6.0) == doctest::Approx(1.973175400e-9).epsilon(1e-7));
  }
  SUBCASE("Student's t against the closed forms for nu = 1, 2, 3") {
    const double pi = std::numbers::pi;
    for (double t : {0.1, 0.7, 1.5, 3.0, 12.0, 150.0, 4000.0}) {
      CAPTURE(t);
      // nu = 1 (Cauchy): p = 1 - (2/pi) atan|t|; for large t use 2/(pi t)-like
      // form atan(1/t) to avoid cancellation in the expected value.
      const double p1 = (2.0 / pi) * std::atan(1.0 / t);
      // nu = 2: p = 1 - t / sqrt(2 + t^2).
      const double p2 = 2.0 / (std::sqrt(2.0 + t * t) * (std::sqrt(2.0 + t * t) + t));
      // nu = 3: p = 1 - (2/pi) (atan(u) + u / (1 + u^2)), u = t / sqrt(3).
      const double u = t / std::sqrt(3.0);
      const double p3 = (2.0 / pi) * (std::atan(1.0 / u) - u / (1.0 + u * u));
      CHECK(student_two_sided_p(t, 1.0) == doctest::Approx(p1).epsilon(1e-10));
      CHECK(student_two_sided_p(-t, 2.0) == doctest::Approx(p2).epsilon(1e-10));
      CHECK(student_two_sided_p(t, 3.0) == doctest::Approx(p3).epsilon(1e-7));
    }
    // Tabulated quantiles: t_{0.975}(10) = 2.228139, t_{0.995}(30) = 2.749996.
    CHECK(student_two_sided_p(2.228139, 10.0) == doctest::Approx(0.05).epsilon(1e-5));
    CHECK(student_two_sided_p(2.749996, 30.0) == doctest::Approx(0.01).epsilon(1e-5));
    // Real (Welch) degrees of freedom lie between their neighbours, and many
    // degrees of freedom approach the normal distribution.
    CHECK(student_two_sided_p(4.0, 7.5) > student_two_sided_p(4.0, 8.0));
    CHECK(student_two_sided_p(4.0, 7.5) < student_two_sided_p(4.0, 7.0));
    CHECK(student_two_sided_p(5.0, 5e4) == doctest::Approx(normal_two_sided_p(5.0)).epsilon(2e-3));
    CHECK(student_two_sided_p(0.0, 4.0) == 1.0);
    CHECK_THROWS_AS(student_two_sided_p(1.0, 0.0), Error);
  }
  SUBCASE("Sidak level") {
    CHECK(sidak_level(0.01, 1.0) == doctest::Approx(0.01).epsilon(1e-12));
    // (1 - a1)^m = 1 - alpha, computed without cancellation at m ~ 1e7.
    const double m = 3.0 * 1920 * 1080;
    const double a1 = sidak_level(0.01, m);
    CHECK(std::pow(1.0 - a1, m) == doctest::Approx(0.99).epsilon(1e-9));
    CHECK(a1 < 0.01 / m * 1.01);
    CHECK(a1 > 0.01 / m);  // Sidak is slightly less strict than Bonferroni
    CHECK_THROWS_AS(sidak_level(0.0, 10.0), Error);
    CHECK_THROWS_AS(sidak_level(1.0, 10.0), Error);
  }
}
