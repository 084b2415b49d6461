// Atomic writes (atomic_file.h): a failed or interrupted write never leaves
// a partial file under the final name, nor a temporary behind.
#include "pbls/base/atomic_file.h"
#include "render/imaging/color.h"
#include "render/imaging/image.h"
#include "test_util.h"

#include "pbls/base/error.h"

#include <doctest/doctest.h>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iterator>

using namespace pbls;
using namespace pbls::render;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

RenderLayers small_layers() {
  RenderLayers l;
  l.color = test::pattern(16, 8);
  l.variance = Image(16, 8, 3, 0.01f);
  return l;
}

// Clears the hook however the test case ends.
struct HookGuard {
  ~HookGuard() { pbls::detail::set_atomic_write_hook({}); }
};

}  // namespace

TEST_CASE("atomic write: success renames the temporary over the target") {
  test::TempDir dir("atomic-ok");
  const std::string path = dir.file("frame.exr");
  std::ofstream(path) << "old";
  HookGuard guard;
  std::string seen_tmp;
  pbls::detail::set_atomic_write_hook([&](const std::string& tmp) {
    // While the new file is being committed, the target still holds the old
    // content and the temporary is complete, beside it.
    seen_tmp = tmp;
    CHECK(slurp(path) == "old");
    CHECK(std::filesystem::path(tmp).parent_path() == dir.path());
    CHECK(std::filesystem::file_size(tmp) > 1000);
  });
  write_exr(path, small_layers());
  CHECK(!seen_tmp.empty());
  CHECK(dir.entries() == std::vector<std::string>{"frame.exr"});
  CHECK(read_layers(path).color.data() == small_layers().color.data());
  // A new file gets the usual permissions (0666 minus the umask), not the
  // 0600 of mkstemp.
  const mode_t mask = ::umask(022);
  ::umask(mask);
  struct stat st {};
  REQUIRE(::stat(path.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == (0666 & ~mask));
}

TEST_CASE("atomic write: stale temporaries of dead processes of this host are removed, no others") {
  test::TempDir dir("atomic-stale");
  // A pid that is gone: a child that has exited and been reaped.
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) ::_exit(0);
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  const std::string mine = temporary_mark(long(::getpid()));
  CHECK(mine.find(".pbls-tmp.") == 0);
  auto touch = [&](const std::string& name) { std::ofstream(dir.file(name)) << "partial"; };
  // What a render killed by SIGKILL left: its EXR's and its PNG's.
  touch(".frame.exr" + temporary_mark(child) + "0");
  touch(".frame.png" + temporary_mark(child) + "1");
  touch(".other.ply" + temporary_mark(child) + "7");
  // Kept: a live process's (pid 1 and this one), another host's, not ours.
  touch(".frame.exr" + temporary_mark(1) + "0");
  touch(".frame.exr" + mine + "999");
  touch(".frame.exr.pbls-tmp.other-host." + std::to_string(child) + ".0");
  touch("notes" + temporary_mark(child) + "0");
  touch(".frame.exr" + temporary_mark(child) + "x");
  write_exr(dir.file("frame.exr"), small_layers());
  std::vector<std::string> kept = {".frame.exr" + temporary_mark(1) + "0",
                                   ".frame.exr" + mine + "999",
                                   ".frame.exr" + temporary_mark(child) + "x",
                                   ".frame.exr.pbls-tmp.other-host." + std::to_string(child) + ".0",
                                   "frame.exr",
                                   "notes" + temporary_mark(child) + "0"};
  std::sort(kept.begin(), kept.end());
  CHECK(dir.entries() == kept);
  CHECK(read_layers(dir.file("frame.exr")).color.data() == small_layers().color.data());
}

TEST_CASE("atomic write: failures leave the old file and no temporary") {
  SUBCASE("a failure just before the rename") {
    test::TempDir dir("atomic-fail");
    const std::string exr = dir.file("frame.exr"), png = dir.file("frame.png");
    std::ofstream(exr) << "previous frame";
    std::ofstream(png) << "previous png";
    HookGuard guard;
    pbls::detail::set_atomic_write_hook([](const std::string&) { throw Error("forced failure"); });
    try {
      write_exr(exr, small_layers());
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find(exr) != std::string::npos);
      CHECK(std::string(e.what()).find("forced failure") != std::string::npos);
    }
    CHECK_THROWS_AS(write_display_png(png, test::pattern(4, 4), {}), Error);
    CHECK(slurp(exr) == "previous frame");
    CHECK(slurp(png) == "previous png");
    CHECK(dir.entries() == std::vector<std::string>{"frame.exr", "frame.png"});
    // No old file: nothing at all appears.
    CHECK_THROWS_AS(write_exr(dir.file("new.exr"), small_layers()), Error);
    CHECK(dir.entries() == std::vector<std::string>{"frame.exr", "frame.png"});
  }
  SUBCASE("a writer interrupted half-way") {
    test::TempDir dir("atomic-partial");
    const std::string path = dir.file("data.bin");
    std::ofstream(path) << "complete old file";
    try {
      pbls::write_atomically(path, [](const std::string& tmp) {
        std::ofstream(tmp) << "half of the new";
        throw std::runtime_error("disk full");
      });
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find("data.bin") != std::string::npos);
      CHECK(std::string(e.what()).find("disk full") != std::string::npos);
    }
    CHECK(slurp(path) == "complete old file");
    CHECK(dir.entries() == std::vector<std::string>{"data.bin"});
  }
}

TEST_CASE("atomic write: real failures (missing directory, target is a directory) name the path") {
  test::TempDir dir("atomic-real");
  const std::string missing = dir.file("no/such/dir/frame.exr");
  try {
    write_exr(missing, small_layers());
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find(missing) != std::string::npos);
  }
  // The EXR is written completely and only the rename fails (EISDIR): the
  // temporary must still go.
  std::filesystem::create_directory(dir.path() / "taken");
  std::ofstream(dir.file("taken/keep")) << "x";
  try {
    write_exr(dir.file("taken"), small_layers());
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("rename") != std::string::npos);
  }
  CHECK(dir.entries() == std::vector<std::string>{"taken"});
}

TEST_CASE("atomic batch: files appear together at commit, and a failure before it changes nothing") {
  SUBCASE("staged files wait for the commit") {
    test::TempDir dir("batch-ok");
    const std::string exr = dir.file("frame.exr"), png = dir.file("frame.png");
    std::ofstream(exr) << "old exr";
    AtomicBatch batch;
    write_exr(exr, small_layers(), &batch);
    write_png_8bit(png, 4, 4, 3, std::vector<std::uint8_t>(4 * 4 * 3, 128), &batch);
    // Both complete temporaries are beside their targets; the old EXR is
    // still there and the PNG does not exist yet.
    CHECK(slurp(exr) == "old exr");
    CHECK_FALSE(std::filesystem::exists(png));
    CHECK(dir.entries().size() == 3);
    batch.commit();
    CHECK(dir.entries() == std::vector<std::string>{"frame.exr", "frame.png"});
    CHECK(read_layers(exr).color.data() == small_layers().color.data());
    CHECK(read_layers(png).color.width() == 4);
    batch.commit();  // nothing left to commit
    CHECK(dir.entries() == std::vector<std::string>{"frame.exr", "frame.png"});
  }
  SUBCASE("a later file fails: the earlier one is not committed") {
    test::TempDir dir("batch-fail");
    const std::string exr = dir.file("frame.exr"), png = dir.file("frame.png");
    std::ofstream(exr) << "old exr";
    std::ofstream(png) << "old png";
    {
      AtomicBatch batch;
      write_exr(exr, small_layers(), &batch);
      CHECK_THROWS_AS(pbls::write_atomically(
                          png, [](const std::string&) { throw std::runtime_error("disk full"); }, &batch),
                      Error);
    }  // destroyed uncommitted, as when the error propagates
    CHECK(slurp(exr) == "old exr");
    CHECK(slurp(png) == "old png");
    CHECK(dir.entries() == std::vector<std::string>{"frame.exr", "frame.png"});
  }
  SUBCASE("a target that is a directory fails the commit before any rename") {
    test::TempDir dir("batch-dir");
    const std::string exr = dir.file("frame.exr"), png = dir.file("frame.png");
    std::filesystem::create_directory(png);
    {
      AtomicBatch batch;
      write_exr(exr, small_layers(), &batch);
      write_png_8bit(png, 4, 4, 3, std::vector<std::uint8_t>(4 * 4 * 3, 128), &batch);
      try {
        batch.commit();
        FAIL("no error");
      } catch (const Error& e) {
        CHECK(std::string(e.what()).find(png) != std::string::npos);
        CHECK(std::string(e.what()).find("rename") != std::string::npos);
      }
      CHECK_FALSE(std::filesystem::exists(exr));
    }
    CHECK(dir.entries() == std::vector<std::string>{"frame.png"});  // the temporaries went with the batch
  }
}
