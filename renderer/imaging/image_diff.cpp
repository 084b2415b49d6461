// Noise-aware image comparison (image_diff.h).
#include "render/imaging/image_diff.h"

#include "pbls/base/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace pbls::render {

namespace {

std::string size_text(const Image& im) {
  return std::to_string(im.width()) + "x" + std::to_string(im.height()) + "x" + std::to_string(im.channels());
}

void check_colour(const Image& im, const char* which) {
  if (im.empty() || im.channels() != 3)
    throw Error(std::string("image diff: the ") + which + " needs a non-empty RGB colour layer, got " + size_text(im));
}

// A variance layer must match its colour layer and be non-negative
// (NaN is not checked here: it makes its pixel non-finite, a failure).
void check_variance(const Image& var, const Image& colour, const char* which) {
  if (var.empty()) return;
  if (var.width() != colour.width() || var.height() != colour.height() || var.channels() != 3)
    throw Error(std::string("image diff: the ") + which + "'s variance layer is " + size_text(var) +
                ", its colour layer " + size_text(colour));
  for (int y = 0; y < var.height(); ++y)
    for (int x = 0; x < var.width(); ++x)
      for (int c = 0; c < 3; ++c)
        if (var.pixel(x, y)[c] < 0.0f)
          throw Error(std::string("image diff: the ") + which + "'s variance is negative at pixel (" +
                      std::to_string(x) + ", " + std::to_string(y) + ")");
}

// Samples per pixel: the parameter, else the metadata the renderer writes
// (kSamplesMetadata, "pbls:spp"), else a plain "spp" (images from other
// tools, older renders), else 0 (unknown).
long long samples_of(long long param, const RenderLayers& im, const char* which) {
  if (param < 0) throw Error(std::string("image diff: the ") + which + "'s sample count must be positive");
  long long n = param;
  if (n == 0) {
    auto it = im.metadata.find(kSamplesMetadata);
    if (it == im.metadata.end()) it = im.metadata.find("spp");
    if (it == im.metadata.end()) return 0;
    errno = 0;
    char* end = nullptr;
    n = std::strtoll(it->second.c_str(), &end, 10);
    if (it->second.empty() || *end != '\0' || errno == ERANGE || n < 1)
      throw Error(std::string("image diff: the ") + which + "'s metadata " + it->first + " '" + it->second +
                  "' is not a positive integer");
  }
  if (n == 1)
    throw Error(std::string("image diff: the ") + which +
                " has 1 sample per pixel, which gives no variance estimate for a Z-test");
  return n;
}

// Per-row partial results, reduced in row order so that the figures do not
// depend on the thread schedule.
struct RowStats {
  long long failing = 0, nonfinite = 0, finite_channels = 0;
  double sum_abs_error = 0.0;
  double max_abs_error = -1.0;
  int max_error_x = -1;
  double max_z = -1.0;
  int max_z_x = -1;
};

bool finite3(const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

}  // namespace

DiffResult compare_images(const RenderLayers& render, const RenderLayers& reference, const DiffParams& params) {
  check_colour(render.color, "render");
  check_colour(reference.color, "reference");
  const Image& a = render.color;
  const Image& b = reference.color;
  if (a.width() != b.width() || a.height() != b.height())
    throw Error("image diff: size mismatch: the render is " + std::to_string(a.width()) + "x" +
                std::to_string(a.height()) + ", the reference " + std::to_string(b.width()) + "x" +
                std::to_string(b.height()));
  if (!(params.alpha > 0.0 && params.alpha < 1.0))
    throw Error("image diff: alpha must be in (0, 1), got " + std::to_string(params.alpha));
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0.0 && std::isfinite(v)))
      throw Error(std::string("image diff: ") + name + " must be finite and >= 0, got " + std::to_string(v));
  };
  non_negative(params.floor_rel, "floor_rel");
  non_negative(params.floor_abs, "floor_abs");
  non_negative(params.abs_tolerance, "abs_tolerance");
  non_negative(params.rel_tolerance, "rel_tolerance");
  if (!(params.max_failing_fraction >= 0.0 && params.max_failing_fraction <= 1.0))
    throw Error("image diff: max_failing_fraction must be in [0, 1], got " +
                std::to_string(params.max_failing_fraction));

  const bool have_variance = !render.variance.empty() || !reference.variance.empty();
  DiffResult r;
  r.method =
      params.method == DiffMethod::Auto ? (have_variance ? DiffMethod::ZTest : DiffMethod::Tolerance) : params.method;
  const bool ztest = r.method == DiffMethod::ZTest;
  if (params.method == DiffMethod::Auto && !ztest)
    r.fallback = "fell back to a fixed tolerance: neither image has a variance layer (EXR channels variance.R, "
                 "variance.G, variance.B), which the Z-test needs; render with the film's \"variance\" layer "
                 "(on unless \"layers\" leaves it out)";
  if (ztest && !have_variance)
    throw Error("image diff: the Z-test needs a variance layer in the render or the reference; neither has one");
  if (ztest) {
    check_variance(render.variance, a, "render");
    check_variance(reference.variance, b, "reference");
  }
  const int w = a.width(), h = a.height();
  r.width = w;
  r.height = h;
  r.total_pixels = (long long)w * h;
  r.alpha = params.alpha;
  if (ztest) {
    // Only the sample count of an image whose variance is used matters.
    if (!render.variance.empty()) r.render_spp = samples_of(params.render_spp, render, "render");
    if (!reference.variance.empty()) r.reference_spp = samples_of(params.reference_spp, reference, "reference");
    // Student's t needs the count of every image whose variance is used.
    r.student_t = (render.variance.empty() || r.render_spp > 0) && (reference.variance.empty() || r.reference_spp > 0);
    r.per_test_alpha = sidak_level(params.alpha, 3.0 * double(r.total_pixels));
  } else {
    r.abs_tolerance = params.abs_tolerance;
    r.rel_tolerance = params.rel_tolerance;
    r.allowed_failures = (long long)std::floor(params.max_failing_fraction * double(r.total_pixels));
  }
  const double log_alpha1 = ztest ? std::log(r.per_test_alpha) : 0.0;
  const bool use_va = ztest && !render.variance.empty();
  const bool use_vb = ztest && !reference.variance.empty();
  const double dof_a = double(r.render_spp - 1), dof_b = double(r.reference_spp - 1);

  r.difference = Image(w, h, 3);
  if (ztest) r.z = Image(w, h, 3);
  r.score = Image(w, h, 1);
  r.status.assign(size_t(r.total_pixels), PixelStatus::Pass);
  std::vector<RowStats> rows(static_cast<size_t>(h));

  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& range) {
    for (int y = range.begin(); y != range.end(); ++y) {
      RowStats& st = rows[size_t(y)];
      for (int x = 0; x < w; ++x) {
        const float* pa = a.pixel(x, y);
        const float* pb = b.pixel(x, y);
        const float* va = use_va ? render.variance.pixel(x, y) : nullptr;
        const float* vb = use_vb ? reference.variance.pixel(x, y) : nullptr;
        float* d = r.difference.pixel(x, y);
        for (int c = 0; c < 3; ++c) d[c] = pa[c] - pb[c];
        const size_t idx = size_t(y) * size_t(w) + size_t(x);
        if (!finite3(pa) || !finite3(pb) || (va && !finite3(va)) || (vb && !finite3(vb))) {
          r.status[idx] = PixelStatus::NonFinite;
          ++st.nonfinite;
          ++st.failing;
          if (ztest)
            for (int c = 0; c < 3; ++c) r.z.pixel(x, y)[c] = std::numeric_limits<float>::quiet_NaN();
          continue;
        }
        double score = 0.0;
        for (int c = 0; c < 3; ++c) {
          const double diff = double(pa[c]) - double(pb[c]);
          const double err = std::abs(diff);
          st.sum_abs_error += err;
          ++st.finite_channels;
          if (err > st.max_abs_error) {
            st.max_abs_error = err;
            st.max_error_x = x;
          }
          if (ztest) {
            const double var_a = va ? double(va[c]) : 0.0;
            const double var_b = vb ? double(vb[c]) : 0.0;
            const double scale = std::max(std::abs(double(pa[c])), std::abs(double(pb[c])));
            const double fr = params.floor_rel * scale;
            const double var = var_a + var_b + fr * fr + params.floor_abs * params.floor_abs;
            double z = 0.0;
            if (diff != 0.0) z = var > 0.0 ? diff / std::sqrt(var) : std::copysign(HUGE_VAL, diff);
            r.z.pixel(x, y)[c] = float(z);
            if (std::abs(z) > st.max_z) {
              st.max_z = std::abs(z);
              st.max_z_x = x;
            }
            double p = 1.0;
            if (z != 0.0) {
              // Welch-Satterthwaite degrees of freedom of var_a + var_b; the
              // floors are not estimated and carry none. Without estimated
              // variance (both 0) only the floors remain: normal.
              const double s = var_a + var_b;
              const double den =
                  (var_a > 0.0 ? var_a * var_a / dof_a : 0.0) + (var_b > 0.0 ? var_b * var_b / dof_b : 0.0);
              p = (r.student_t && s > 0.0 && den > 0.0) ? student_two_sided_p(z, s * s / den) : normal_two_sided_p(z);
            }
            // log(p) / log(alpha_1) > 1 exactly when p < alpha_1; p = 0
            // (underflow beyond |z| ~ 38) scores as a large finite number.
            score = std::max(score, p > 0.0 ? std::log(p) / log_alpha1 : 1e3);
          } else {
            const double threshold = params.abs_tolerance + params.rel_tolerance * std::abs(double(pb[c]));
            score = std::max(score, threshold > 0.0 ? err / threshold : (err > 0.0 ? 1e3 : 0.0));
          }
        }
        r.score.pixel(x, y)[0] = float(score);
        if (score > 1.0) {
          r.status[idx] = PixelStatus::Fail;
          ++st.failing;
        }
      }
    }
  });

  long long finite_channels = 0;
  double sum = 0.0;
  for (int y = 0; y < h; ++y) {
    const RowStats& st = rows[size_t(y)];
    r.failing_pixels += st.failing;
    r.nonfinite_pixels += st.nonfinite;
    finite_channels += st.finite_channels;
    sum += st.sum_abs_error;
    if (st.max_error_x >= 0 && (r.max_error_x < 0 || st.max_abs_error > r.max_abs_error)) {
      r.max_abs_error = st.max_abs_error;
      r.max_error_x = st.max_error_x;
      r.max_error_y = y;
    }
    if (st.max_z_x >= 0 && (st.max_z > r.max_z || r.max_z_x < 0)) {
      r.max_z = st.max_z;
      r.max_z_x = st.max_z_x;
      r.max_z_y = y;
    }
  }
  r.mean_abs_error = finite_channels > 0 ? sum / double(finite_channels) : 0.0;
  if (r.nonfinite_pixels > 0)
    r.pass = false;
  else
    r.pass = ztest ? r.failing_pixels == 0 : r.failing_pixels <= r.allowed_failures;
  return r;
}

std::string diff_verdict(const DiffResult& r) {
  char buf[512];
  if (r.method == DiffMethod::ZTest) {
    std::snprintf(buf, sizeof buf, "alpha %g, Sidak%s", r.alpha, r.student_t ? ", Student-t" : "");
  } else {
    std::snprintf(buf, sizeof buf, "tolerance abs %g rel %g, %lld allowed", r.abs_tolerance, r.rel_tolerance,
                  r.allowed_failures);
  }
  const std::string method = buf;
  std::snprintf(buf, sizeof buf, "pbls diff: %s %lld of %lld pixels differ (%s), mean |err| %.2g, max |err| %.2g",
                r.pass ? "PASS" : "FAIL", r.failing_pixels, r.total_pixels, method.c_str(), r.mean_abs_error,
                r.max_abs_error);
  std::string line = buf;
  if (r.method == DiffMethod::ZTest) {
    std::snprintf(buf, sizeof buf, ", max z %.2g", r.max_z);
    line += buf;
  }
  if (r.nonfinite_pixels > 0) line += ", " + std::to_string(r.nonfinite_pixels) + " non-finite";
  if (!r.fallback.empty()) line += "; " + r.fallback;
  return line;
}

}  // namespace pbls::render
