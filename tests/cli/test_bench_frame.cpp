// pbls bench frame end to end on a tiny frame: the JSON names the three
// renderers' times and ratios, the Cycles entry says why it was skipped,
// and the triangle and level-set frames show the same picture (their mean
// colours agree), so the times compare the same work.
#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

struct Run {
  int code = -1;
  std::string out, err;
};

Run run_pbls(const std::string& args, const fs::path& dir) {
  const std::string cmd = std::string("'") + PBLS_EXE + "' " + args + " >'" + (dir / "out").string() + "' 2>'" +
                          (dir / "err").string() + "'";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  return {WEXITSTATUS(status), slurp(dir / "out"), slurp(dir / "err")};
}

}  // namespace

TEST_CASE("bench frame: triangles and level set render the same frame, Cycles skipped when Blender is absent") {
  const fs::path d = fs::path(PBLS_BINARY_DIR) / "test_tmp" / ("bench-frame-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const Run r = run_pbls("bench frame --json --spp 4 --resolution 64x48 --segments 64 --spacing 0.02 --threads 2 "
                         "--blender /nonexistent/blender --dir '" + (d / "work").string() + "'",
                         d);
  REQUIRE_MESSAGE(r.code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["benchmark"] == "frame");
  CHECK(j["spp"] == 4);
  CHECK(j["max_depth"] == 8);
  CHECK(j["russian_roulette_from"] == 8);
  CHECK(j["triangles"]["wall_seconds"].get<double>() > 0.0);
  CHECK(j["level_set"]["wall_seconds"].get<double>() > 0.0);
  CHECK(j["triangles"]["sphere_triangles"] == 64 * 31 * 2);
  CHECK(j["level_set"]["points"].get<double>() > 1000);
  CHECK(j["level_set_over_triangles"].get<double>() > 0.0);
  CHECK(j["cycles"]["skipped"].get<std::string>().find("/nonexistent/blender") != std::string::npos);
  CHECK(!j.contains("triangles_over_cycles"));
  // The sphere covers about a quarter of the frame at albedo 0.5 against a
  // floor and sky of mean about 0.6, so a sphere 10% too small or misplaced
  // by a tenth of its radius moves the mean colour by more than 0.005. The
  // two renders share seed and sample pattern; what is left is the faceting
  // of 64 x 32 segments (chordal error 6e-4) and the level set's error at
  // spacing 0.02, far below that.
  for (int c = 0; c < 3; ++c) {
    const double a = j["triangles"]["mean_color"][size_t(c)], b = j["level_set"]["mean_color"][size_t(c)];
    CHECK(a > 0.3);
    CHECK(a < 1.0);
    CHECK(std::abs(a - b) < 0.005);
  }
  // The scene files the frames came from are kept with --dir.
  CHECK(fs::exists(d / "work" / "triangles.json"));
  CHECK(fs::exists(d / "work" / "level_set.json"));
  CHECK(fs::exists(d / "work" / "sphere.obj"));
  fs::remove_all(d);
}

TEST_CASE("bench frame: --compare-block-after renders the level set again with PBLS_BLOCK_AFTER in its environment") {
  const fs::path d = fs::path(PBLS_BINARY_DIR) / "test_tmp" / ("bench-frame-cmp-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const Run r = run_pbls("bench frame --json --spp 2 --resolution 48x36 --segments 32 --spacing 0.02 --threads 2 "
                         "--no-cycles --compare-block-after 0 --dir '" + (d / "work").string() + "'",
                         d);
  REQUIRE_MESSAGE(r.code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  REQUIRE(j.contains("level_set_block_after_0"));
  const auto& c = j["level_set_block_after_0"];
  CHECK(c["wall_seconds"].get<double>() > 0.0);
  CHECK(c["render_seconds"].get<double>() > 0.0);
  CHECK(j["level_set_over_block_after_0"].get<double>() > 0.0);
  // The variable reached the child: with block_after = 0 no sample inside a
  // brick comes from the core, by default (16) the bounce rays' do. (Not
  // the block builds: they depend on which thread traced what, and on a
  // frame this small every brick fits in the cache either way.)
  CHECK(c["core_samples"].get<double>() == 0.0);
  CHECK(j["level_set"]["core_samples"].get<double>() > 1000.0);
  // The same interpolant summed in another order: the same picture up to
  // float rounding of a few paths (the means agreed to 1e-13 at 8 spp).
  for (int k = 0; k < 3; ++k)
    CHECK(std::abs(c["mean_color"][size_t(k)].get<double>() - j["level_set"]["mean_color"][size_t(k)].get<double>()) <
          1e-4);
  fs::remove_all(d);
}
