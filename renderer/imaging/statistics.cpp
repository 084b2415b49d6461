// The distributions behind the Z-test of image_diff.h.
#include "render/imaging/image_diff.h"

#include "pbls/base/error.h"

#include <cmath>

namespace pbls::render {

namespace {

// Regularised incomplete beta function I_x(a, b) for a, b > 0, x in [0, 1],
// from its continued fraction (DLMF 8.17.22),
//   I_x(a, b) = x^a (1-x)^b / (a B(a, b)) * 1 / (1 + d1 / (1 + d2 / (1 + ...))),
//   d_{2m+1} = -(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1)),
//   d_{2m}   =  m (b - m) x / ((a + 2m - 1)(a + 2m)),
// evaluated by the modified Lentz method. The fraction converges fast for
// x < (a + 1) / (a + b + 2); above that, I_x(a, b) = 1 - I_{1-x}(b, a).
double incomplete_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  if (x > (a + 1.0) / (a + b + 2.0)) return 1.0 - incomplete_beta(b, a, 1.0 - x);
  // lgamma_r: std::lgamma writes the global signgam, a data race when the
  // comparison runs on several threads.
  int sign = 0;
  const double log_beta = ::lgamma_r(a, &sign) + ::lgamma_r(b, &sign) - ::lgamma_r(a + b, &sign);
  const double front = std::exp(a * std::log(x) + b * std::log1p(-x) - log_beta) / a;
  constexpr double tiny = 1e-300;
  double f = 1.0, c = 1.0, d = 0.0;
  for (int n = 1; n <= 1000; ++n) {
    const double m = double(n / 2);
    const double dn = (n % 2 == 1) ? -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))
                                   : m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m));
    d = 1.0 + dn * d;
    d = 1.0 / (std::abs(d) < tiny ? tiny : d);
    c = 1.0 + dn / c;
    if (std::abs(c) < tiny) c = tiny;
    f *= c * d;
    if (std::abs(c * d - 1.0) < 1e-15) return front / f;
  }
  // The fraction needs O(sqrt(max(a, b))) terms; 1000 covers nu up to ~1e5
  // and larger nu is handled as normal by the caller.
  throw Error("incomplete beta: no convergence for a = " + std::to_string(a) + ", b = " + std::to_string(b) +
              ", x = " + std::to_string(x));
}

}  // namespace

double normal_two_sided_p(double z) { return std::erfc(std::abs(z) / std::sqrt(2.0)); }

double student_two_sided_p(double t, double nu) {
  if (!(nu > 0.0)) throw Error("Student's t: degrees of freedom must be positive, got " + std::to_string(nu));
  if (std::isnan(t)) return std::nan("");
  if (std::isinf(t)) return 0.0;
  // Beyond 1e5 degrees of freedom t and normal tails agree to ~1e-5 relative
  // at the levels used here, and the continued fraction grows slow.
  if (nu > 1e5) return normal_two_sided_p(t);
  return incomplete_beta(0.5 * nu, 0.5, nu / (nu + t * t));
}

double sidak_level(double alpha, double m) {
  if (!(alpha > 0.0 && alpha < 1.0)) throw Error("alpha must be in (0, 1), got " + std::to_string(alpha));
  if (!(m >= 1.0)) throw Error("Sidak correction needs at least one test");
  // 1 - (1 - alpha)^(1/m) without cancellation for large m.
  return -std::expm1(std::log1p(-alpha) / m);
}

}  // namespace pbls::render
