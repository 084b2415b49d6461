// Interchange with OpenVDB: import of grids made by OpenVDB, export read
// back by OpenVDB and by a mesh library, and bad files.
#include "pbls/testing/accuracy.h"
#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/io/vdb.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <doctest/doctest.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cstdlib>
#include <cstring>
#include <iterator>
#include <filesystem>
#include <fstream>

using namespace pbls;
namespace fs = std::filesystem;

namespace {

std::string out_dir(const std::string& name) {
  const fs::path d = fs::path(PBLS_BINARY_DIR) / "test-output" / "vdb" / name;
  fs::create_directories(d);
  return d.string();
}

void write_grid(const std::string& path, openvdb::GridBase::Ptr g) {
  openvdb::io::File f(path);
  f.write({g});
  f.close();
}

// A level set of the unit sphere made by OpenVDB itself: with vdb_tool (its
// command-line program) when installed, else with its library.
std::string openvdb_sphere(const std::string& dir, double voxel) {
  const std::string path = dir + "/sphere.vdb";
  const std::string tool = PBLS_VDB_TOOL;
  if (!tool.empty() && tool.find("NOTFOUND") == std::string::npos) {
    const std::string cmd = tool + " -sphere r=1.0 voxel=" + std::to_string(voxel) + " -write " + path + " >/dev/null 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
  } else {
    openvdb::initialize();
    write_grid(path, openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(1.0f, openvdb::Vec3f(0), float(voxel)));
  }
  return path;
}

}  // namespace

TEST_CASE("import: an OpenVDB sphere becomes points whose Dolbow surface is the sphere") {
  const double h = 0.04;
  const std::string path = openvdb_sphere(out_dir("import"), h);
  VdbGridInfo info;
  PointCloud<3> cloud = read_vdb_level_set(path, "", &info);
  CHECK(info.voxel_size == doctest::Approx(h));
  CHECK(info.active_voxels == cloud.size());
  CHECK(info.active_tiles == 0);
  openvdb::initialize();
  {
    openvdb::io::File f(path);
    f.open();
    CHECK(size_t(f.getGrids()->front()->activeVoxelCount()) == cloud.size());
  }
  LevelSetParams lp;
  lp.radius = float(2 * h);
  const LevelSet<3> ls(std::move(cloud), lp);
  // OpenVDB stores exact distances at the voxel centres, so the quadratic
  // fits are exact to O(h^3) here: at h = 0.04 that is ~1e-4. We ask 2% of a
  // voxel for the value and 1 degree (0.0175) for the normal near the surface.
  const Sphere<3> sphere(Vec3d::Zero(), 1.0);
  const AccuracyReport acc = measure_accuracy<3>(ls, sphere, 2000, float(h));
  CHECK(acc.value.max < 0.02 * h);
  CHECK(acc.gradient.max < 0.0175);
}

TEST_CASE("export: OpenVDB reads the grid back with the surface within half a voxel") {
  const Torus torus(Vec3d::Zero(), 1.0, 0.35);
  SampleParams<3> sp;
  sp.spacing = 0.03f;
  sp.band = 0.2f;
  LevelSetParams lp;
  lp.radius = 0.06f;
  const LevelSet<3> ls(sample_shape<3>(torus, sp), lp);
  const std::string path = out_dir("export") + "/torus.vdb";
  VdbExportParams vp;
  vp.voxel_size = 0.03;
  const size_t n = write_vdb_level_set(path, ls, vp);
  CHECK(n > 10000);

  openvdb::initialize();
  openvdb::io::File f(path);
  f.open();
  auto grids = f.getGrids();
  REQUIRE(grids->size() == 1);
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(grids->front());
  REQUIRE(grid);
  CHECK(grid->getGridClass() == openvdb::GRID_LEVEL_SET);
  CHECK(grid->getName() == "level_set");
  CHECK(size_t(grid->activeVoxelCount()) == n);
  CHECK(grid->background() == doctest::Approx(3 * 0.03));
  // Points of the analytic surface: OpenVDB's trilinear sample there is the
  // distance to the grid's zero set (to first order), within half a voxel.
  openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(*grid);
  double worst = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double u = 2 * M_PI * (i * 0.618034 - std::floor(i * 0.618034)), v = 2 * M_PI * i / 2000.0;
    const openvdb::Vec3d p((1.0 + 0.35 * std::cos(v)) * std::cos(u), (1.0 + 0.35 * std::cos(v)) * std::sin(u),
                           0.35 * std::sin(v));
    worst = std::max(worst, std::abs(double(sampler.wsSample(p))));
  }
  CHECK(worst < 0.5 * 0.03);
  // Signed flood fill gave the inside its sign: the tube's centre is inside.
  CHECK(sampler.wsSample(openvdb::Vec3d(1, 0, 0)) < 0.0f);
  CHECK(sampler.wsSample(openvdb::Vec3d(0, 0, 0)) > 0.0f);

  // OpenVDB's own vdb_print accepts the file.
  const std::string print = PBLS_VDB_PRINT;
  if (!print.empty() && print.find("NOTFOUND") == std::string::npos)
    CHECK(std::system((print + " " + path + " >/dev/null 2>&1").c_str()) == 0);
}

TEST_CASE("mesh export: read back by assimp, outward, within half a voxel, every format") {
  const Sphere<3> sphere(Vec3d::Zero(), 1.0);
  SampleParams<3> sp;
  sp.spacing = 0.04f;
  LevelSetParams lp;
  lp.radius = 0.08f;
  const LevelSet<3> ls(sample_shape<3>(sphere, sp), lp);
  VdbExportParams vp;
  vp.voxel_size = 0.04;
  const PolygonMesh m = zero_set_mesh(ls, vp);
  // Volume of the unit sphere: the polygonal surface is inscribed between
  // vertices on the sphere, which loses O(h^2) of volume: 1% at h = 0.04.
  CHECK(m.signed_volume() == doctest::Approx(4.0 / 3.0 * M_PI).epsilon(0.01));
  const std::string dir = out_dir("mesh");
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const std::string ext : {".obj", ".ply", ".stl"}) {
    const std::string path = dir + "/sphere" + ext;
    write_mesh(path, m);
    Assimp::Importer imp;
    const aiScene* sc = imp.ReadFile(path, aiProcess_JoinIdenticalVertices | aiProcess_Triangulate);
    REQUIRE_MESSAGE(sc != nullptr, imp.GetErrorString());
    REQUIRE(sc->mNumMeshes == 1);
    const aiMesh* am = sc->mMeshes[0];
    double worst = 0.0, vol = 0.0;
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
      const aiVector3D& v = am->mVertices[i];
      worst = std::max(worst, std::abs(std::sqrt(double(v.x * v.x + v.y * v.y + v.z * v.z)) - 1.0));
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      REQUIRE(face.mNumIndices == 3);
      const aiVector3D a = am->mVertices[face.mIndices[0]], b = am->mVertices[face.mIndices[1]],
                       c = am->mVertices[face.mIndices[2]];
      vol += double(a * (b ^ c)) / 6.0;
    }
    INFO("format " << ext);
    // The file is the only thing written: no side file (an OBJ's .mtl named
    // after the temporary) is left in the folder.
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(fs::path(path).parent_path()))
      files += e.path().filename().string().rfind("sphere", 0) == 0 ? 0 : 1;
    CHECK(files == 0);
    CHECK(worst < 0.5 * 0.04);
    CHECK(vol == doctest::Approx(m.signed_volume()).epsilon(1e-4));
  }
}

TEST_CASE("bad OpenVDB input and export parameters") {
  const std::string dir = out_dir("bad");
  CHECK_THROWS_WITH_AS(read_vdb_level_set(dir + "/missing.vdb"), doctest::Contains("no such file"), Error);
  {
    std::ofstream(dir + "/garbage.vdb") << "not a vdb file at all";
  }
  CHECK_THROWS_WITH_AS(read_vdb_level_set(dir + "/garbage.vdb"), doctest::Contains("cannot read as an OpenVDB file"),
                       Error);
  openvdb::initialize();
  auto fog = openvdb::FloatGrid::create(0.0f);
  fog->setName("density");
  fog->setGridClass(openvdb::GRID_FOG_VOLUME);
  fog->tree().setValue(openvdb::Coord(0, 0, 0), 1.0f);
  write_grid(dir + "/fog.vdb", fog);
  CHECK_THROWS_WITH_AS(read_vdb_level_set(dir + "/fog.vdb"),
                       doctest::Contains("no float level-set grid; grids: 'density' (float, class fog volume)"), Error);
  CHECK_THROWS_WITH_AS(read_vdb_level_set(dir + "/fog.vdb", "density"), doctest::Contains("is not a level set"), Error);
  CHECK_THROWS_WITH_AS(read_vdb_level_set(dir + "/fog.vdb", "surface"), doctest::Contains("no grid named 'surface'"),
                       Error);
  auto stretched = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(1.0f, openvdb::Vec3f(0), 0.1f);
  openvdb::math::Mat4d scale = openvdb::math::Mat4d::identity();
  scale.setToScale(openvdb::Vec3d(0.1, 0.2, 0.1));
  stretched->setTransform(openvdb::math::Transform::createLinearTransform(scale));
  write_grid(dir + "/stretched.vdb", stretched);
  CHECK_THROWS_WITH_AS(read_vdb_level_set(dir + "/stretched.vdb"), doctest::Contains("non-uniform"), Error);

  PointCloud<3> c;
  c.push_back(Vec3f::Zero(), 0.0f);
  LevelSetParams lp;
  lp.radius = 0.1f;
  const LevelSet<3> ls(c, lp);
  VdbExportParams vp;
  vp.voxel_size = 0.0;
  CHECK_THROWS_WITH_AS(write_vdb_level_set(dir + "/x.vdb", ls, vp), doctest::Contains("voxel size must be positive"),
                       Error);
  CHECK_FALSE(fs::exists(dir + "/x.vdb"));
  // A level set released for rendering has no values for the band test:
  // refused with a message, nothing written (not a read past an empty array).
  LevelSet<3> released(c, lp);
  released.release_refit_data();
  vp.voxel_size = 0.05;
  CHECK_THROWS_WITH_AS(write_vdb_level_set(dir + "/released.vdb", released, vp),
                       doctest::Contains("values were released for rendering"), Error);
  CHECK_FALSE(fs::exists(dir + "/released.vdb"));
  PolygonMesh m;
  m.vertices = {Vec3f::Zero(), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
  m.faces = {{0, 1, 2}};
  CHECK_THROWS_WITH_AS(write_mesh(dir + "/x.fbx", m), doctest::Contains("unknown mesh format '.fbx'"), Error);
  m.faces = {{0, 1, 7}};
  CHECK_THROWS_WITH_AS(write_mesh(dir + "/x.obj", m), doctest::Contains("face refers to vertex 7 of 3"), Error);
  CHECK_FALSE(fs::exists(dir + "/x.obj"));
}

// Damaged .vdb files are refused by our walk over the layout before OpenVDB
// reads them (pbls/io/vdb_check.h): OpenVDB sized an allocation from a
// damaged name length (8 GB and 46 s, then a 1.1 GB error message; found by
// fuzz_vdb, tests/fuzz/regressions/vdb/). Each damage is made at an offset
// the format fixes, in a file OpenVDB itself wrote.
TEST_CASE("bad OpenVDB input: damaged lengths and offsets are refused with the byte offset") {
  const std::string dir = out_dir("damaged");
  openvdb::initialize();
  auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(1.0f, openvdb::Vec3f(0), 0.2f);
  sphere->setName("ls");
  write_grid(dir + "/good.vdb", sphere);
  std::string good;
  {
    std::ifstream in(dir + "/good.vdb", std::ios::binary);
    good.assign(std::istreambuf_iterator<char>(in), {});
  }
  REQUIRE(good.size() > 200);
  CHECK(read_vdb_level_set(dir + "/good.vdb").size() > 0);
  // Offsets in a version-224 file: magic 0, version 8, library 12, offsets
  // flag 20, uuid 21-56, file metadata count 57, grid count 61, grid 0's
  // name length 65.
  auto put32 = [](std::string s, size_t at, uint32_t v) {
    std::memcpy(s.data() + at, &v, 4);
    return s;
  };
  uint32_t version, meta_count, grid_count, name_length;
  std::memcpy(&version, good.data() + 8, 4);
  std::memcpy(&meta_count, good.data() + 57, 4);
  std::memcpy(&grid_count, good.data() + 61, 4);
  std::memcpy(&name_length, good.data() + 65, 4);
  REQUIRE(version == 224);
  REQUIRE(meta_count == 0);
  REQUIRE(grid_count == 1);
  REQUIRE(name_length == 2);  // "ls"
  const size_t left_after_name = good.size() - 69;
  struct Case {
    std::string bytes;
    std::string message;
  };
  const Case cases[] = {
      {put32(good, 0, 0x12345678), "byte 0: not a .vdb file (no OpenVDB magic number)"},
      {put32(good, 8, 300), "byte 8: file format version 300; this build reads 211 to 224"},
      {put32(good, 57, 0x7fffffff), "byte 57: the file declares 2147483647 metadata entries, which do not fit in the " +
                                        std::to_string(good.size() - 61) + " bytes left"},
      {good.substr(0, 20) + '\0' + good.substr(21), "byte 20: a .vdb stream without grid offsets (io::Stream's format) is not "
                                                      "supported"},
      {put32(good, 61, 0xffffffff), "byte 61: the file declares -1 grids, which is negative"},
      {put32(good, 65, 0x44000009), "byte 65: grid 0's name declares 1140850697 bytes, but only " +
                                        std::to_string(left_after_name) + " are left in the file"},
      {good.substr(0, good.size() - 10), "byte 95: grid 0's offsets (grid 119, "},
  };
  int n = 0;
  for (const Case& c : cases) {
    const std::string path = dir + "/damaged" + std::to_string(n++) + ".vdb";
    std::ofstream(path, std::ios::binary) << c.bytes;
    CAPTURE(c.message);
    std::string message;
    try {
      read_vdb_level_set(path);
    } catch (const Error& e) {
      message = e.what();
    }
    CHECK(message.find(path + ": cannot read as an OpenVDB file: " + c.message) == 0);
  }
}
