// PLY point caches: round trips, foreign dialects, and bad files.
#include "pbls/base/error.h"
#include "pbls/io/ply.h"
#include "pbls/base/rng.h"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace pbls;
namespace fs = std::filesystem;

namespace {
// Each test case writes into its own directory: ctest runs them in parallel.
std::string temp_path(const std::string& name) {
  const fs::path dir = fs::path(PBLS_BINARY_DIR) / "test-output" / "ply" / fs::path(name).stem();
  fs::create_directories(dir);
  return (dir / name).string();
}
void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}
}  // namespace

TEST_CASE("PLY: binary round trip keeps every array bit for bit") {
  PointCloud<3> c;
  c.enable_radius(0.1f);
  c.enable_velocity();
  Rng rng(1);
  for (int i = 0; i < 1000; ++i)
    c.push_back(Vec3f(rng.uniform(), rng.uniform(), rng.uniform()), rng.uniform(-1, 1), rng.uniform(0.05f, 0.1f),
                Vec3f(rng.uniform(), rng.uniform(), rng.uniform()));
  const std::string p = temp_path("roundtrip.ply");
  PlyInfo info;
  info.comments["kernel_radius"] = "0.1";
  write_ply(p, c, info);
  PlyInfo back_info;
  const PointCloud<3> b = read_ply<3>(p, &back_info);
  REQUIRE(b.size() == c.size());
  REQUIRE(c.radius.size() == c.size());
  REQUIRE(c.velocity[2].size() == c.size());
  REQUIRE(b.has_radius());
  REQUIRE(b.has_velocity());
  CHECK(b.pos == c.pos);
  CHECK(b.value == c.value);
  CHECK(b.radius == c.radius);
  CHECK(b.velocity == c.velocity);
  CHECK(back_info.comments.at("kernel_radius") == "0.1");
  CHECK(back_info.comments.at("dimension") == "3");
  // No temporary left beside the file.
  int files = 0;
  for (const auto& e : fs::directory_iterator(fs::path(p).parent_path()))
    files += e.path().filename().string().find("pbls-tmp") != std::string::npos;
  CHECK(files == 0);
}

TEST_CASE("PLY: 2D clouds round trip with z = 0") {
  PointCloud<2> c;
  c.push_back(Vec2f(1, 2), -0.5f);
  c.push_back(Vec2f(3, 4), 0.25f);
  const std::string p = temp_path("two_d.ply");
  write_ply(p, c);
  const PointCloud<2> b = read_ply<2>(p);
  CHECK(b.pos == c.pos);
  CHECK(b.value == c.value);
  const PointCloud<3> as3 = read_ply<3>(p);
  CHECK(as3.pos[2] == std::vector<float>{0.0f, 0.0f});
}

TEST_CASE("PLY: ascii and big-endian files, other names for the value, extra elements") {
  const std::string a = temp_path("ascii.ply");
  write_text(a,
             "ply\nformat ascii 1.0\ncomment made by hand\nelement camera 1\nproperty float fov\n"
             "element vertex 2\nproperty double x\nproperty double y\nproperty double z\n"
             "property uchar red\nproperty float sdf\nelement face 1\nproperty list uchar int vertex_indices\n"
             "end_header\n45\n0 0 0 255 -0.5\n1 2 3 0 0.75\n3 0 1 1\n");
  const PointCloud<3> c = read_ply<3>(a);
  REQUIRE(c.size() == 2);
  CHECK(c.position(1) == Vec3f(1, 2, 3));
  CHECK(c.value[0] == -0.5f);
  CHECK(c.value[1] == 0.75f);

  const std::string be = temp_path("big_endian.ply");
  {
    std::ofstream f(be, std::ios::binary);
    f << "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
         "property float z\nproperty float phi\nend_header\n";
    for (float v : {1.0f, 2.0f, 3.0f, -4.0f}) {
      uint32_t u;
      std::memcpy(&u, &v, 4);
      const unsigned char bytes[4] = {uint8_t(u >> 24), uint8_t(u >> 16), uint8_t(u >> 8), uint8_t(u)};
      f.write(reinterpret_cast<const char*>(bytes), 4);
    }
  }
  const PointCloud<3> d = read_ply<3>(be);
  REQUIRE(d.size() == 1);
  CHECK(d.position(0) == Vec3f(1, 2, 3));
  CHECK(d.value[0] == -4.0f);
}

TEST_CASE("PLY: from a stream as from a file, an empty element of any count takes no bytes (found by fuzz_ply)") {
  // An element with no properties before the vertices, counted 2^63 - 1:
  // skipped at once (the reader used to count through it, a hang).
  const std::string text =
      "ply\nformat ascii 1.0\nelement nothing 9223372036854775807\nelement vertex 2\nproperty float x\n"
      "property float y\nproperty float z\nproperty float value\nend_header\n0 0 0 -1\n1 2 3 0.5\n";
  std::istringstream in(text, std::ios::binary);
  const PointCloud<3> c = read_ply<3>(in, "memory.ply");
  REQUIRE(c.size() == 2);
  CHECK(c.position(1) == Vec3f(1, 2, 3));
  CHECK(c.value[0] == -1.0f);
  const std::string p = temp_path("empty_element.ply");
  write_text(p, text);
  const PointCloud<3> f = read_ply<3>(p);
  REQUIRE(f.size() == 2);
  CHECK(f.value[1] == 0.5f);
  // One past 2^63 - 1 is not a count (operator>> fails and stores the max).
  std::istringstream over("ply\nformat ascii 1.0\nelement nothing 9223372036854775808\nend_header\n",
                          std::ios::binary);
  CHECK_THROWS_WITH_AS(read_ply<3>(over, "memory.ply"),
                       doctest::Contains("memory.ply:3: malformed element line 'element nothing 9223372036854775808'"),
                       Error);
}

TEST_CASE("PLY: bad files say what and where") {
  const std::string p = temp_path("bad.ply");
  write_text(p, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n");
  CHECK_THROWS_WITH_AS(read_ply<3>(p), doctest::Contains("no signed distance property"), Error);

  write_text(p, "ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\nend_header\n");
  CHECK_THROWS_WITH_AS(read_ply<3>(p), doctest::Contains("bad.ply:4: unknown property type 'flot'"), Error);

  write_text(p, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                "property float value\nend_header\n0 0 0 0\n1 1 1 nan\n2 2 2 0\n");
  CHECK_THROWS_WITH_AS(read_ply<3>(p), doctest::Contains("point 1: non-finite signed distance"), Error);

  write_text(p, "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
                "property float z\nproperty float value\nend_header\n0123456789abcdef");
  CHECK_THROWS_WITH_AS(read_ply<3>(p), doctest::Contains("truncated) at vertex 1 of 5"), Error);

  // List lengths are whole numbers: a float length type is refused in the
  // header, and an ascii length that is negative, fractional, NaN or huge at
  // the vertex (a float length of 4.5e30 was undefined behaviour, found by
  // fuzz_ply: regressions/ply/list-count-float-4e30).
  write_text(p, "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
                "property list float int idx\nend_header\n");
  CHECK_THROWS_WITH_AS(read_ply<3>(p), doctest::Contains("bad.ply:5: a list's length type must be an integer type, not 'float'"),
                       Error);
  for (const char* length : {"-1", "2.5", "nan", "1e30"}) {
    CAPTURE(length);
    write_text(p, std::string("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                              "property float z\nproperty float value\nproperty list int int idx\nend_header\n"
                              "0 0 0 0 ") + length + " 1 2\n");
    CHECK_THROWS_WITH_AS(read_ply<3>(p), doctest::Contains("bad list length"), Error);
  }

  write_text(p, "solid cube\n");
  CHECK_THROWS_WITH_AS(read_ply<3>(p), doctest::Contains("not a PLY file"), Error);

  CHECK_THROWS_WITH_AS(read_ply<3>(temp_path("missing.ply")), doctest::Contains("cannot open"), Error);

  // A write into a directory that does not exist fails and leaves nothing.
  PointCloud<3> c;
  c.push_back(Vec3f::Zero(), 0.0f);
  CHECK_THROWS_WITH_AS(write_ply(temp_path("no/such/dir/x.ply"), c), doctest::Contains("cannot create a temporary file"), Error);
  CHECK_FALSE(fs::exists(temp_path("no/such/dir/x.ply")));
}
