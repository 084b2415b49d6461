/// @file image_diff.h
/// @brief Noise-aware comparison of a render with a reference: the engine of
/// `pbls diff` and of the render regression tests.
///
/// **Z-test** (when either image has a variance layer). Each colour channel
/// of each pixel is one test of "both images estimate the same value":
///
///   z = (a - b) / sqrt(var_a + var_b + (f_rel max(|a|, |b|))^2 + f_abs^2)
///
/// where var_* is the variance of the pixel's mean (image.h), a missing
/// variance layer counts as 0 (that image is taken as exact, e.g. a
/// converged reference), and f_rel, f_abs are the floors below. Two-sided
/// p-values; a channel fails when p < alpha_1, the Sidak level
/// alpha_1 = 1 - (1 - alpha)^(1/m) over all m = 3 * width * height tests, so
/// that the probability of any false failure on two renders of the same
/// scene is alpha (the test Mitsuba 3's render regressions use). A pixel
/// fails when any of its channels does; the verdict fails when any pixel
/// fails.
///   - Per channel rather than one statistic per pixel: the three channels'
///     noise is strongly correlated (they come from the same paths) and the
///     covariance is not stored, so a combined chi-square statistic would be
///     miscalibrated. Sidak's inequality (Sidak 1967) keeps the family-wise
///     rate at or below alpha for jointly normal two-sided tests whatever
///     their correlation, so correlated channels and pixels (a
///     reconstruction filter wider than a pixel) only make it conservative.
///   - Student-t: var_* is itself estimated from the samples. When the
///     sample counts are known (DiffParams, else each image's metadata
///     kSamplesMetadata that the renderer writes, else a plain "spp") the
///     statistic is referred to Student's t with the
///     Welch-Satterthwaite degrees of freedom
///     nu = (v_a + v_b)^2 / (v_a^2 / (n_a - 1) + v_b^2 / (n_b - 1)),
///     otherwise to the normal distribution, which is right only for large
///     sample counts: at 8 samples per pixel and 64x64 pixels the normal
///     reference failed 20 of 20 pairs of independent renders of one image
///     where alpha = 0.01 allows 0.2, and Student's t none
///     (tests/imaging/test_diff.cpp).
///   - Floors: where every sample of a pixel had the same value (a constant
///     background, black) its variance is 0, and two renders can still
///     differ by floating-point rounding (summation order, threads, half
///     floats in a reference). The default relative floor 2e-4 puts the
///     worst rounding of a half-float reference (2^-11 relative) at
///     |z| <= 2.5, below the threshold of even a single test at alpha 0.01
///     (2.58), and float32 accumulation over n samples (about
///     sqrt(n) * 6e-8 relative) far lower; a real change of 0.2% in a
///     noise-free region still gives |z| = 10. The absolute floor 1e-6 does
///     the same near black, far below one 8-bit display step (~3e-4
///     linear). Exactly equal values always pass (z = 0).
///   - Fireflies: a rare very bright sample raises its pixel's own variance
///     estimate with its mean, so |z| stays moderate; the test is weakest
///     where both images miss a rare, bright path (both variances then
///     underestimate), which only more samples cure. Use enough samples that
///     each pixel mean is close to normal (tens at least).
///
/// **Tolerance** (neither image has variance, or asked for): a channel fails
/// when |a - b| > abs_tolerance + rel_tolerance |b| (b the reference); the
/// verdict fails when more than max_failing_fraction of the pixels fail.
///
/// In both methods a pixel with NaN or Inf in either colour value, or in a
/// variance value the test uses, is a failing pixel, counted also in
/// DiffResult::nonfinite_pixels, and fails the verdict whatever the
/// tolerances. Error statistics (mean and max |a - b|) cover the finite
/// pixels only.
#pragma once

#include "render/imaging/image.h"

#include <cstdint>
#include <string>
#include <vector>

namespace pbls::render {

/// The metadata key of the sample count per pixel, as the renderer stamps
/// it on every render (render/tracing/renderer.h) and compare_images reads
/// it. (In an EXR it is the attribute "pbls:pbls:spp": image_io prefixes
/// every metadata key with "pbls:".)
inline constexpr const char* kSamplesMetadata = "pbls:spp";

enum class DiffMethod {
  Auto,       ///< ZTest when either image has a variance layer, else Tolerance
  ZTest,      ///< requires a variance layer in at least one image
  Tolerance,  ///< ignores variance layers
};

struct DiffParams {
  DiffMethod method = DiffMethod::Auto;
  double alpha = 0.01;  ///< family-wise false-failure rate of the Z-test, in (0, 1)
  /// Samples per pixel of each image, for Student's t; 0: the image's
  /// kSamplesMetadata (else "spp") metadata if present (a positive
  /// integer), else unknown (normal distribution). 1 sample gives no
  /// variance estimate and is an error.
  long long render_spp = 0;
  long long reference_spp = 0;
  double floor_rel = 2e-4;  ///< relative standard-deviation floor (see above)
  double floor_abs = 1e-6;  ///< absolute standard-deviation floor (see above)
  /// Tolerance method: per-channel threshold abs_tolerance + rel_tolerance |b|
  /// and the fraction of pixels allowed to exceed it. The defaults accept
  /// rounding-level differences of a deterministic render (a different CPU
  /// or compiler) and up to 0.1% of pixels whose paths flipped (a ray
  /// grazing an edge), as idiff's -failpercent would.
  double abs_tolerance = 1e-3;
  double rel_tolerance = 1e-2;
  double max_failing_fraction = 1e-3;
};

enum class PixelStatus : std::uint8_t { Pass, Fail, NonFinite };

struct DiffResult {
  DiffMethod method = DiffMethod::ZTest;  ///< the method used (never Auto)
  bool pass = false;
  int width = 0, height = 0;
  long long total_pixels = 0;
  long long failing_pixels = 0;                     ///< includes the non-finite ones
  long long nonfinite_pixels = 0;                   ///< NaN or Inf in a value the test reads
  long long allowed_failures = 0;                   ///< tolerance method; 0 for the Z-test
  double abs_tolerance = 0.0, rel_tolerance = 0.0;  ///< tolerance method, as used
  double alpha = 0.0;                               ///< family-wise level (Z-test)
  double per_test_alpha = 0.0;                      ///< Sidak level alpha_1 of one channel test
  bool student_t = false;                           ///< sample counts known: Student's t used
  long long render_spp = 0, reference_spp = 0;      ///< as used (0: unknown)
  double mean_abs_error = 0.0;                      ///< mean over finite pixels and channels
  double max_abs_error = 0.0;
  int max_error_x = -1, max_error_y = -1;
  /// Set when DiffMethod::Auto fell back to the tolerance: why (which
  /// image lacks which layer). diff_verdict() prints it.
  std::string fallback;
  double max_z = 0.0;  ///< largest |z| (Z-test)
  int max_z_x = -1, max_z_y = -1;
  Image difference;  ///< RGB, render - reference (NaN where either is)
  Image z;           ///< RGB z per channel (Z-test; empty for Tolerance)
  /// One channel, > 1 where the pixel fails: log(p) / log(alpha_1) for the
  /// Z-test (smallest p of the channels), max |a - b| / threshold for the
  /// tolerance; 0 where non-finite (see status).
  Image score;
  std::vector<PixelStatus> status;  ///< per pixel, row-major
};

/// Compares `render` with `reference`. Throws pbls::Error if the colour
/// layers are empty, not RGB or of different sizes (the message gives both
/// sizes), if a variance layer does not match its colour layer or holds a
/// negative value (naming the pixel), if ZTest is asked for without any
/// variance layer, or if a parameter is out of range.
DiffResult compare_images(const RenderLayers& render, const RenderLayers& reference, const DiffParams& params = {});

/// The verdict in one line, e.g. "pbls diff: FAIL 37 of 76800 pixels differ
/// (alpha 0.01, Sidak), mean |err| 0.0031, max |err| 0.41, max z 9.2".
std::string diff_verdict(const DiffResult& result);

/// False-colour map of DiffResult::score, display-encoded RGB in [0, 1]:
/// passing pixels dark blue-grey rising with the score (their structure stays
/// visible), failing pixels from red at the threshold to yellow at 8 times
/// it, non-finite pixels magenta.
Image diff_heatmap(const DiffResult& result);

/// Writes the difference image, atomically: a name ending in .png gets the
/// heat map of diff_heatmap; .exr gets float channels R,G,B (render -
/// reference), z.R,z.G,z.B (Z-test only) and score.Y. Throws pbls::Error for
/// any other extension or on failure.
void write_diff_image(const std::string& path, const DiffResult& result);

/// Two-sided p-value of a standard normal statistic: P(|Z| >= |z|).
double normal_two_sided_p(double z);
/// Two-sided p-value of Student's t with nu > 0 degrees of freedom (real
/// nu, for Welch-Satterthwaite): P(|T| >= |t|) = I_{nu/(nu+t^2)}(nu/2, 1/2).
double student_two_sided_p(double t, double nu);
/// Sidak per-test level for family-wise level alpha over m tests.
double sidak_level(double alpha, double m);

}  // namespace pbls::render
