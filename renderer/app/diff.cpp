// pbls diff RENDER REFERENCE: the noise-aware image comparison of
// image_diff.h as a command for continuous integration. Exit codes follow
// diff(1) and cmp(1): 0 same, 1 different, 2 trouble (bad options,
// unreadable files, mismatched sizes).
#include "render/cli/args.h"
#include "commands.h"
#include "render/imaging/image.h"
#include "render/imaging/image_diff.h"

#include <cstdio>

namespace pbls::app {

namespace {

int run_diff(int argc, char** argv) {
  const render::DiffParams d;
  Args args("pbls diff",
            "Compares a render with a reference, allowing for Monte Carlo noise (render/imaging/image_diff.h), "
            "and prints one verdict line. Exit code 0: the same, 1: different, 2: trouble (bad options, "
            "unreadable images, different sizes).");
  args.add_positional("RENDER", "the image under test (EXR, with a variance layer for the Z-test; or HDR, PNG)");
  args.add_positional("REFERENCE", "the image it should match");
  args.add_option("--method", "NAME", "auto: ztest when either image has a variance layer, else tolerance; "
                  "ztest: per-channel Z-test of each pixel; tolerance: per-channel thresholds")
      .choices({"auto", "ztest", "tolerance"})
      .default_value("auto");
  args.add_option("--alpha", "A", "Z-test: chance of a false failure over the whole image (Sidak-corrected)")
      .number(1e-12, 0.5)
      .default_value(d.alpha);
  args.add_option("--render-spp", "N", "Z-test: samples per pixel of RENDER, for Student's t")
      .integer(2, 1LL << 40)
      .default_text("the image's spp metadata, else unknown (normal distribution)");
  args.add_option("--reference-spp", "N", "Z-test: samples per pixel of REFERENCE, for Student's t")
      .integer(2, 1LL << 40)
      .default_text("the image's spp metadata, else unknown (normal distribution)");
  args.add_option("--abs-tol", "T", "tolerance: a channel fails when |render - reference| > T + rel-tol |reference|")
      .number(0.0, 1e30)
      .default_value(d.abs_tolerance);
  args.add_option("--rel-tol", "T", "tolerance: the relative part of the threshold")
      .number(0.0, 1e30)
      .default_value(d.rel_tolerance);
  args.add_option("--max-fail-fraction", "F", "tolerance: fraction of the pixels that may fail")
      .number(0.0, 1.0)
      .default_value(d.max_failing_fraction);
  args.add_option("--out", "FILE", "write the difference: FILE.png a heat map; FILE.exr render - reference as "
                  "R, G, B, with z.R, z.G, z.B (Z-test) and score.Y")
      .default_text("none");
  args.add_flag("--quiet", "print nothing; the exit code is the verdict");
  args.parse(argc, argv);
  render::DiffParams p;
  const std::string m = args.value("method");
  p.method = m == "ztest" ? render::DiffMethod::ZTest : m == "tolerance" ? render::DiffMethod::Tolerance
                                                                          : render::DiffMethod::Auto;
  p.alpha = args.number("alpha");
  p.render_spp = args.get_int("render-spp").value_or(0);
  p.reference_spp = args.get_int("reference-spp").value_or(0);
  p.abs_tolerance = args.number("abs-tol");
  p.rel_tolerance = args.number("rel-tol");
  p.max_failing_fraction = args.number("max-fail-fraction");

  const render::RenderLayers a = render::read_layers(args.positional()[0]);
  const render::RenderLayers b = render::read_layers(args.positional()[1]);
  const render::DiffResult r = render::compare_images(a, b, p);
  if (const auto out = args.get("out")) render::write_diff_image(*out, r);
  if (!args.flag("quiet")) std::printf("%s\n", render::diff_verdict(r).c_str());
  return r.pass ? 0 : 1;
}

}  // namespace

int diff(int argc, char** argv) {
  try {
    return run_diff(argc, argv);
  } catch (const HelpRequested&) {
    throw;
  } catch (const Error& e) {
    throw CommandError(e.what(), 2);
  }
}

}  // namespace pbls::app
