// pbls bench claims: what claiming costs a frame (pbls/base/claim.h): the
// claim (a listing of the key's folder, a read of its highest generation,
// an O_EXCL create, an fsync) and the release (another O_EXCL create),
// per frame, on the folder given (run it on the farm's shared file system:
// on NFS every step is a round trip to the server). The heartbeat thread's
// start and stop are included. Median and spread of several repeats.
#include "render/bench/benchmarks.h"
#include "render/cli/args.h"

#include "pbls/base/claim.h"
#include "pbls/base/error.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace pbls::app {

int bench_claims(int argc, char** argv) {
  Args args("pbls bench claims",
            "Claims and releases N frame keys in a fresh folder under DIR, as a worker does once per frame, "
            "and reports the time per frame (median of the repeats), then the same keys again from another "
            "generation (a second pass over released frames).");
  args.add_option("--dir", "DIR", "where the claim folder is made (the farm's shared folder, to measure it)")
      .default_value("/tmp");
  args.add_option("--frames", "N", "keys per repeat").integer(1, 1000000).default_value(200);
  args.add_option("--repeats", "R", "repeats; the median is reported").integer(1, 1000).default_value(3);
  args.add_flag("--json", "print JSON (else one line)");
  args.parse(argc, argv);
  const int n = int(args.integer("frames")), repeats = int(args.integer("repeats"));
  namespace fs = std::filesystem;
  const fs::path root = fs::path(args.value("dir")) / ("pbls-bench-claims." + std::to_string(getpid()));
  std::vector<double> first, again;
  for (int r = 0; r < repeats; ++r) {
    std::error_code ec;
    fs::remove_all(root, ec);
    const ClaimDirectory claims(root, 120.0);
    for (std::vector<double>* out : {&first, &again}) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < n; ++k) {
        auto c = claims.try_claim("frame." + std::to_string(k));
        if (!c) throw Error("pbls bench claims: a free key could not be claimed");
        c->release();
      }
      out->push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / n);
    }
  }
  std::error_code ec;
  fs::remove_all(root, ec);
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return (v[(v.size() - 1) / 2] + v[v.size() / 2]) / 2.0;
  };
  const double m1 = median(first), m2 = median(again);
  if (args.flag("json")) {
    const nlohmann::json j = {{"benchmark", "claims"},
                              {"dir", args.value("dir")},
                              {"frames", n},
                              {"repeats", repeats},
                              {"claim_release_us_per_frame", m1 * 1e6},
                              {"claim_release_us_per_frame_second_pass", m2 * 1e6},
                              {"min_us", *std::min_element(first.begin(), first.end()) * 1e6},
                              {"max_us", *std::max_element(first.begin(), first.end()) * 1e6}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("claim + release: %.1f us per frame (second pass %.1f us), %d frames x %d repeats in %s\n", m1 * 1e6,
                m2 * 1e6, n, repeats, args.value("dir").c_str());
  }
  return 0;
}

}  // namespace pbls::app
