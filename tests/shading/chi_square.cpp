#include "chi_square.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <sstream>

namespace pbls::render::test {

namespace {

// Series for the lower function, P(a, x) = e^-x x^a / Gamma(a + 1)
// sum_n x^n / ((a + 1) ... (a + n)); converges fast for x < a + 1.
double gamma_p_series(double a, double x) {
  double term = 1.0 / a, sum = term;
  for (int n = 1; n < 1000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * 1e-15) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

// Continued fraction for Q(a, x) (Legendre's), evaluated by the modified
// Lentz method; converges fast for x > a + 1.
double gamma_q_fraction(double a, double x) {
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-15) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

double simpson_1d(const std::function<double(double)>& f, double a, double b, double fa, double fm, double fb,
                  double whole, double tolerance, int depth) {
  const double m = 0.5 * (a + b);
  const double lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = f(lm), frm = f(rm);
  const double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
  const double right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
  const double delta = left + right - whole;
  if (depth <= 0 || std::abs(delta) <= 15.0 * tolerance) return left + right + delta / 15.0;
  return simpson_1d(f, a, m, fa, flm, fm, left, 0.5 * tolerance, depth - 1) +
         simpson_1d(f, m, b, fm, frm, fb, right, 0.5 * tolerance, depth - 1);
}

// Adaptive Simpson with the interval first split into 4, so that a narrow
// feature between the three initial nodes is not missed.
double adaptive_simpson(const std::function<double(double)>& f, double a, double b, double tolerance) {
  constexpr int kInitial = 4, kDepth = 14;
  double sum = 0.0;
  for (int i = 0; i < kInitial; ++i) {
    const double lo = a + (b - a) * i / kInitial, hi = a + (b - a) * (i + 1) / kInitial;
    const double flo = f(lo), fmid = f(0.5 * (lo + hi)), fhi = f(hi);
    const double whole = (hi - lo) / 6.0 * (flo + 4.0 * fmid + fhi);
    sum += simpson_1d(f, lo, hi, flo, fmid, fhi, whole, tolerance / kInitial, kDepth);
  }
  return sum;
}

}  // namespace

double chi2_significance() { return 1.0 - std::pow(1.0 - 0.01, 1.0 / kChi2Cases); }

double gamma_q(double a, double x) {
  if (x <= 0.0) return 1.0;
  if (x < a + 1.0) return 1.0 - gamma_p_series(a, x);
  return gamma_q_fraction(a, x);
}

double integrate_2d(const std::function<double(double, double)>& f, double x0, double x1, double y0, double y1,
                    double tolerance) {
  const auto outer = [&](double x) {
    return adaptive_simpson([&](double y) { return f(x, y); }, y0, y1, tolerance / (x1 - x0));
  };
  return adaptive_simpson(outer, x0, x1, tolerance);
}

Chi2Result chi2_test(const Chi2Setup& s, const std::function<Draw(Rng&)>& draw) {
  const int cells = s.nx * s.ny;
  const int n_discrete = static_cast<int>(s.discrete_probabilities.size());
  // Cells: grid, then discrete outcomes, then the miss outcome.
  std::vector<double> observed(static_cast<size_t>(cells + n_discrete + 1), 0.0);
  Rng rng(s.seed, 0x5eed);
  const double dx = (s.x1 - s.x0) / s.nx, dy = (s.y1 - s.y0) / s.ny;
  for (int i = 0; i < s.samples; ++i) {
    const Draw d = draw(rng);
    int cell = cells + n_discrete;
    if (d.kind == Draw::kPoint && d.x >= s.x0 && d.x <= s.x1 && d.y >= s.y0 && d.y <= s.y1) {
      const int ix = std::clamp(static_cast<int>((d.x - s.x0) / dx), 0, s.nx - 1);
      const int iy = std::clamp(static_cast<int>((d.y - s.y0) / dy), 0, s.ny - 1);
      cell = iy * s.nx + ix;
    } else if (d.kind == Draw::kDiscrete) {
      cell = cells + d.label;
    }
    observed[cell] += 1.0;
  }

  Chi2Result r;
  std::vector<double> expected(observed.size(), 0.0);
  // Tolerance per cell: 1e-9 of probability is 2e-4 samples at 2e5 draws,
  // negligible next to the Poisson noise sqrt(5) of the smallest cell kept.
  for (int iy = 0; iy < s.ny; ++iy) {
    for (int ix = 0; ix < s.nx; ++ix) {
      double v = 0.0;
      if (s.cell_points > 0) {
        const int n = s.cell_points;
        for (int a = 0; a < n; ++a)
          for (int b = 0; b < n; ++b)
            v += s.density(s.x0 + (ix + (a + 0.5) / n) * dx, s.y0 + (iy + (b + 0.5) / n) * dy);
        v *= dx * dy / (double(n) * n);
      } else {
        v = integrate_2d(s.density, s.x0 + ix * dx, s.x0 + (ix + 1) * dx, s.y0 + iy * dy, s.y0 + (iy + 1) * dy,
                         1e-9);
      }
      expected[iy * s.nx + ix] = v;
      r.integral += v;
    }
  }
  double total = r.integral;
  for (int k = 0; k < n_discrete; ++k) {
    expected[cells + k] = s.discrete_probabilities[k];
    total += s.discrete_probabilities[k];
  }
  // The miss probability; a slightly negative remainder is quadrature error.
  expected[cells + n_discrete] = std::max(0.0, 1.0 - total);
  for (double& e : expected) e *= s.samples;

  // Pool the cells expecting fewer than 5 samples.
  std::vector<size_t> order(expected.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return expected[a] < expected[b]; });
  double pooled_e = 0.0, pooled_o = 0.0;
  int kept = 0;
  std::vector<std::pair<double, double>> bins;  // (observed, expected)
  for (size_t idx : order) {
    if (expected[idx] == 0.0 && observed[idx] > 0.0) r.support_violation = true;
    if (expected[idx] < 5.0) {
      pooled_e += expected[idx];
      pooled_o += observed[idx];
    } else {
      bins.emplace_back(observed[idx], expected[idx]);
      ++kept;
    }
  }
  if (pooled_e > 0.0) {
    if (pooled_e < 5.0 && !bins.empty()) {
      bins.front().first += pooled_o;
      bins.front().second += pooled_e;
    } else {
      bins.emplace_back(pooled_o, pooled_e);
    }
  }
  for (const auto& [o, e] : bins) r.chi2 += (o - e) * (o - e) / e;
  r.dof = static_cast<int>(bins.size()) - 1;
  r.p_value = r.dof > 0 ? gamma_q(0.5 * r.dof, 0.5 * r.chi2) : 1.0;
  std::ostringstream os;
  os << "chi2 = " << r.chi2 << ", dof = " << r.dof << ", p = " << r.p_value << ", grid integral = " << r.integral
     << ", misses observed " << observed.back() << " expected " << expected.back()
     << (r.support_violation ? ", SAMPLES OUTSIDE THE SUPPORT" : "");
  r.summary = os.str();
  return r;
}

Chi2Setup sphere_setup(std::function<double(const Vec3f&)> pdf_dir, int n_theta, int n_phi) {
  Chi2Setup s;
  s.x0 = 0.0;
  s.x1 = M_PI;
  s.y0 = 0.0;
  s.y1 = 2.0 * M_PI;
  s.nx = n_theta;
  s.ny = n_phi;
  s.density = [pdf = std::move(pdf_dir)](double theta, double phi) { return pdf(spherical(theta, phi)) * std::sin(theta); };
  return s;
}

Draw sphere_draw(const Vec3f& w) {
  const Vec3f l = w.normalized();
  double phi = std::atan2(static_cast<double>(l.y()), static_cast<double>(l.x()));
  if (phi < 0.0) phi += 2.0 * M_PI;
  return Draw::point(std::acos(std::clamp(static_cast<double>(l.z()), -1.0, 1.0)), phi);
}

Chi2Result chi2_sphere(const std::function<std::optional<Vec3f>(Rng&)>& sample_dir,
                       const std::function<double(const Vec3f&)>& pdf_dir, const Frame& frame, int n_theta,
                       int n_phi, int samples, uint64_t seed) {
  Chi2Setup s = sphere_setup([&](const Vec3f& local) { return pdf_dir(frame.to_world(local)); }, n_theta, n_phi);
  s.samples = samples;
  s.seed = seed;
  return chi2_test(s, [&](Rng& rng) {
    const std::optional<Vec3f> w = sample_dir(rng);
    return w ? sphere_draw(frame.to_local(*w)) : Draw::miss();
  });
}

}  // namespace pbls::render::test
