// `pbls diff`: exit codes and verdict line of the built program.
#include "render/imaging/image.h"
#include "test_util.h"

#include <doctest/doctest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <iterator>

using namespace pbls;
using namespace pbls::render;

namespace {

struct Run {
  int code = -1;
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

Run run_pbls(const test::TempDir& dir, const std::string& args) {
  const std::string out = dir.file("stdout.txt"), err = dir.file("stderr.txt");
  const std::string cmd = std::string("'") + PBLS_EXE + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  Run r;
  REQUIRE(WIFEXITED(status));
  r.code = WEXITSTATUS(status);
  r.out = slurp(out);
  r.err = slurp(err);
  MESSAGE("pbls " << args << " -> " << r.code << "\n" << r.out << r.err);
  return r;
}

}  // namespace

TEST_CASE("pbls diff: exit 0 and a PASS line for two renders of one image, 1 and FAIL for a brighter one") {
  test::TempDir dir("cli");
  const Image mean = test::pattern(96, 64);
  const std::string a = dir.file("a.exr"), b = dir.file("b.exr"), c = dir.file("c.exr");
  write_exr(a, test::noisy(mean, 0.002f, 1));
  write_exr(b, test::noisy(mean, 0.002f, 2));
  RenderLayers bright = test::noisy(mean, 0.002f, 3);
  for (float& v : bright.color.data()) v *= 1.05f;
  write_exr(c, bright);

  Run r = run_pbls(dir, "diff '" + a + "' '" + b + "'");
  CHECK(r.code == 0);
  CHECK(r.out.rfind("pbls diff: PASS 0 of 6144 pixels differ (alpha 0.01, Sidak), mean |err| ", 0) == 0);
  CHECK(r.err.empty());

  r = run_pbls(dir, "diff '" + c + "' '" + b + "' --alpha 0.001 --out '" + dir.file("heat.png") + "'");
  CHECK(r.code == 1);
  CHECK(r.out.rfind("pbls diff: FAIL ", 0) == 0);
  CHECK(r.out.find("(alpha 0.001, Sidak)") != std::string::npos);
  CHECK(read_layers(dir.file("heat.png")).color.width() == 96);

  // --quiet prints nothing; the tolerance options reach the comparison
  // (5% brighter is within rel 0.2).
  r = run_pbls(dir, "diff --quiet '" + c + "' '" + b + "' --method tolerance --rel-tol 0.2");
  CHECK(r.code == 0);
  CHECK(r.out.empty());
}

TEST_CASE("pbls diff: usage and input errors exit 2 with a message") {
  test::TempDir dir("cli-errors");
  const std::string a = dir.file("a.exr");
  write_exr(a, test::noisy(test::pattern(8, 8), 0.01f, 1));

  Run r = run_pbls(dir, "diff '" + a + "'");
  CHECK(r.code == 2);
  CHECK(r.err.find("usage: pbls diff") != std::string::npos);
  r = run_pbls(dir, "diff '" + a + "' '" + a + "' --alpah 0.1");
  CHECK(r.code == 2);
  CHECK(r.err.find("--alpha") != std::string::npos);
  // Unreadable input is trouble (2), not a difference (1).
  r = run_pbls(dir, "diff '" + a + "' '" + dir.file("missing.exr") + "'");
  CHECK(r.code == 2);
  CHECK(r.err.find("missing.exr") != std::string::npos);
  CHECK(r.out.empty());
}
