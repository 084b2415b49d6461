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

constexpr const char* kUsage =
    "usage: pbls diff RENDER REFERENCE [--alpha A] [--out DIFF.png|DIFF.exr] [--quiet]\n"
    "       [--method auto|ztest|tolerance] [--render-spp N] [--reference-spp N]\n"
    "       [--abs-tol T] [--rel-tol T] [--max-fail-fraction F]";

int run_diff(int argc, char** argv) {
  Args args("pbls diff", argc, argv,
            {"alpha", "out", "method", "render-spp", "reference-spp", "abs-tol", "rel-tol", "max-fail-fraction"},
            {"quiet"});
  if (args.positional().size() != 2)
    throw Error("pbls diff: expected 2 images, got " + std::to_string(args.positional().size()) + "\n" + kUsage);
  render::DiffParams p;
  p.alpha = args.get_double("alpha", 1e-12, 0.5).value_or(p.alpha);
  if (const auto m = args.get("method")) {
    if (*m == "auto")
      p.method = render::DiffMethod::Auto;
    else if (*m == "ztest")
      p.method = render::DiffMethod::ZTest;
    else if (*m == "tolerance")
      p.method = render::DiffMethod::Tolerance;
    else
      throw Error("pbls diff: --method must be auto, ztest or tolerance, got '" + *m + "'");
  }
  p.render_spp = args.get_int("render-spp", 2, 1LL << 40).value_or(0);
  p.reference_spp = args.get_int("reference-spp", 2, 1LL << 40).value_or(0);
  p.abs_tolerance = args.get_double("abs-tol", 0.0, 1e30).value_or(p.abs_tolerance);
  p.rel_tolerance = args.get_double("rel-tol", 0.0, 1e30).value_or(p.rel_tolerance);
  p.max_failing_fraction = args.get_double("max-fail-fraction", 0.0, 1.0).value_or(p.max_failing_fraction);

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
  } catch (const Error& e) {
    throw CommandError(e.what(), 2);
  }
}

}  // namespace pbls::app
