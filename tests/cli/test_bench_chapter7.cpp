// The chapter-7 benchmarks of this branch run end to end on small inputs:
// JSON with the reported fields, the PNGs of --plots, and a clear error
// (non-zero exit, no JSON) for a plot directory that cannot be made.
#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Run {
  int code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(PBLS_BINARY_DIR) / "test_tmp" / (name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

Run run_pbls(const std::string& args, const fs::path& dir) {
  const std::string cmd = std::string("'") + PBLS_EXE + "' " + args + " >'" + (dir / "out").string() + "' 2>'" +
                          (dir / "err").string() + "'";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  return {WEXITSTATUS(status), slurp(dir / "out"), slurp(dir / "err")};
}

}  // namespace

TEST_CASE("bench chapter7-filter: JSON errors raw and filtered, fig. 7.1 PNGs") {
  const fs::path d = scratch("ch7-filter");
  const Run r = run_pbls("bench chapter7-filter --json --seeds 2 --plots '" + (d / "plots").string() + "'", d);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["benchmark"] == "chapter7-filter");
  CHECK(j["headline"]["points"] == 200);
  CHECK(j["headline"]["runs"].size() == 2);
  CHECK(j["headline"]["median_filtered_near_max"].is_number());
  CHECK(j["sweep"].size() == 10);
  for (const char* f : {"fig7_1.png", "fig7_1_closeup.png", "fig7_1_error.png"})
    CHECK_MESSAGE(fs::file_size(d / "plots" / f) > 1000, f);
  // A plot directory under a regular file cannot be made: exit 1, the
  // directory named, nothing on stdout.
  std::ofstream(d / "file") << "x";
  const Run bad = run_pbls("bench chapter7-filter --json --seeds 1 --plots '" + (d / "file" / "sub").string() + "'", d);
  CHECK(bad.code != 0);
  CHECK(bad.out.empty());
  CHECK(bad.err.find("cannot create the plot directory") != std::string::npos);
  fs::remove_all(d);
}

TEST_CASE("bench chapter7-wcsph: JSON failure times and RMS velocities, column PNGs") {
  const fs::path d = scratch("ch7-wcsph");
  const Run r = run_pbls("bench chapter7-wcsph --json --spacing 0.1 --end-time 0.2 --plots '" +
                             (d / "plots").string() + "'",
                         d);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["benchmark"] == "chapter7-wcsph");
  REQUIRE(j["runs"].size() == 24);  // 6 cases x 4 sound speeds
  for (const auto& run : j["runs"]) {
    CHECK(run["particles"] == 50);
    CHECK(run["rms_velocity_at"]["0.01"].is_number());
  }
  CHECK(j["failure_time_vs_dt"].size() == 3);
  for (const char* f : {"column_rms.png", "column_height.png", "column_state.png", "column_velocity.png"})
    CHECK_MESSAGE(fs::file_size(d / "plots" / f) > 1000, f);
  const Run bad = run_pbls("bench chapter7-wcsph --spacing 0.5", d);
  CHECK(bad.code != 0);
  CHECK(bad.err.find("--spacing") != std::string::npos);
  fs::remove_all(d);
}
