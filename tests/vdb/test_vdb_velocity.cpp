// Velocity fields from OpenVDB vector grids and PLY points (pbls/io/velocity.h):
// a rigid rotation written as a .vdb (with OpenVDB here, independently of the
// reader) moves a ball as the analytic rotation does; bad files get located
// errors.
#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
#include "pbls/evolution/advection.h"
#include "pbls/evolution/simulation.h"
#include "pbls/io/ply.h"
#include "pbls/io/velocity.h"

#include <doctest/doctest.h>
#include <openvdb/openvdb.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

using namespace pbls;
namespace fs = std::filesystem;

namespace {

constexpr double kPeriod = 2.0;  // seconds per turn
const Vec3d kCenter(0.05, -0.03, 0.0);

// A linear field u = A (x - c); the rotation omega z x (x - c) by default.
MatD<3> rotation_matrix() {
  const double om = 2.0 * M_PI / kPeriod;
  MatD<3> A = MatD<3>::Zero();
  A(0, 1) = -om;
  A(1, 0) = om;
  return A;
}
MatD<3> g_field = rotation_matrix();
openvdb::Vec3f rotation_at(const openvdb::Vec3d& w) {
  const Vec3d u = g_field * (Vec3d(w[0], w[1], w[2]) - kCenter);
  return openvdb::Vec3f(float(u[0]), float(u[1]), float(u[2]));
}

// A vector grid over [-0.7, 0.7]^3 with voxel size `voxel` and a transform
// that is not a plain scale (an offset of a fraction of a voxel), so the
// reader must honour it. Staggered: component a of voxel ijk is sampled on
// the face at ijk - e_a / 2, as a MAC grid stores it.
openvdb::Vec3SGrid::Ptr rotation_grid(double voxel, bool staggered) {
  openvdb::initialize();
  auto g = openvdb::Vec3SGrid::create(openvdb::Vec3f(0.0f));
  auto xf = openvdb::math::Transform::createLinearTransform(voxel);
  xf->postTranslate(openvdb::Vec3d(0.37 * voxel, -0.21 * voxel, 0.11 * voxel));
  g->setTransform(xf);
  g->setName("vel");
  g->setGridClass(staggered ? openvdb::GRID_STAGGERED : openvdb::GRID_UNKNOWN);
  auto acc = g->getAccessor();
  const int n = int(std::ceil(0.7 / voxel));
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const openvdb::Coord c(i, j, k);
        openvdb::Vec3f v;
        if (staggered) {
          for (int a = 0; a < 3; ++a) {
            openvdb::Vec3d f(i, j, k);
            f[a] -= 0.5;
            v[a] = rotation_at(xf->indexToWorld(f))[a];
          }
        } else {
          v = rotation_at(xf->indexToWorld(c));
        }
        acc.setValue(c, v);
      }
  return g;
}

void write_grids(const std::string& path, openvdb::GridPtrVec grids) {
  openvdb::io::File f(path);
  f.write(grids);
  f.close();
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pbls_vdb_velocity_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Advects a ball r = 0.2 at (0.35, 0, 0) by `field` for a quarter turn and
// returns the largest distance of the carried surface samples from the
// exactly rotated ball.
double quarter_turn_error(const VelocityFieldPtr<3>& field) {
  const Vec3d c0(0.35, 0.0, 0.0);
  const Sphere<3> ball(c0, 0.2);
  SampleParams<3> sp;
  sp.spacing = 0.04f;
  sp.band = 0.24f;
  LevelSetParams lp;
  lp.radius = 0.08f;
  AdvectionParams ap;
  ap.spacing = 0.04f;
  Advector<3> adv(LevelSet<3>(sample_shape<3>(ball, sp), lp), field, ap);
  const double T = kPeriod / 4;
  adv.advance_to(T, 0.05);
  const double a = 2.0 * M_PI * T / kPeriod;
  const Vec3d d = c0 - kCenter;
  const Vec3d c1 = kCenter + Vec3d(std::cos(a) * d.x() - std::sin(a) * d.y(), std::sin(a) * d.x() + std::cos(a) * d.y(), d.z());
  const SurfaceSamples<3>& P = adv.surface();
  REQUIRE(P.size() > 100);
  double worst = 0.0;
  for (size_t i = 0; i < P.size(); ++i) worst = std::max(worst, std::abs((P.position(i).cast<double>() - c1).norm() - 0.2));
  return worst;
}

}  // namespace

TEST_CASE("vdb velocity: a rotation written as a vector grid turns a ball as the analytic rotation does") {
  const fs::path dir = temp_dir("rotation");
  for (bool staggered : {false, true}) {
    const std::string kind = staggered ? "staggered" : "centred";
    const std::string path = (dir / (staggered ? "staggered.vdb" : "centred.vdb")).string();
    write_grids(path, {rotation_grid(0.05, staggered)});
    const VelocityFieldPtr<3> field = read_vdb_velocity(path);
    // The rotation is linear in x, which trilinear sampling (centred or
    // staggered) reproduces exactly: the field and its Jacobian match the
    // analytic ones to float rounding inside the grid.
    const RotationField<3> exact(kCenter, kPeriod);
    double du = 0, dJ = 0;
    for (const Vec3d x : {Vec3d(0.1, 0.2, -0.3), Vec3d(-0.41, 0.013, 0.27), Vec3d(0.5, -0.5, 0.5)}) {
      du = std::max(du, (field->velocity(x, 0.3) - exact.velocity(x, 0.3)).norm());
      dJ = std::max(dJ, (field->jacobian(x, 0.3) - exact.jacobian(x, 0.3)).norm());
    }
    INFO(kind << ": |du| " << du << ", |dJ| " << dJ);
    CHECK(du < 1e-5);
    CHECK(dJ < 1e-4);
    // A general linear field (a diagonal too: in a rotation no component
    // depends on its own coordinate, so sampling a staggered grid as if it
    // were centred would go unnoticed there).
    {
      MatD<3> A;
      A << 0.3, -1.0, 0.2, 1.0, -0.5, 0.1, 0.4, 0.2, 0.2;
      g_field = A;
      const std::string lin = (dir / ("linear_" + kind + ".vdb")).string();
      write_grids(lin, {rotation_grid(0.05, staggered)});
      g_field = rotation_matrix();
      const VelocityFieldPtr<3> f = read_vdb_velocity(lin);
      const Vec3d x(-0.41, 0.013, 0.27);
      CHECK((f->velocity(x, 0.0) - A * (x - kCenter)).norm() < 1e-5);
      CHECK((f->jacobian(x, 0.0) - A).norm() < 1e-4);
    }
    // Advected a quarter turn (RK4, max_dt 0.05, h = 0.04): the carried
    // samples stay on the rotated ball. Their distance from it, 1.5e-4, is
    // the initial projection's at this coarse h (R / r = 0.4) and the same
    // with the analytic field: the runs differ by 4e-9 (bound 1e-6). An
    // ignored transform (the 0.37-voxel offset) would move the centre by
    // 0.02 and the samples by 1e-2.
    const double err = quarter_turn_error(field);
    const double err_exact = quarter_turn_error(std::make_shared<RotationField<3>>(kCenter, kPeriod));
    MESSAGE(kind << ": quarter turn, largest distance from the rotated ball " << err
                                                   << " (analytic field: " << err_exact << ")");
    CHECK(std::abs(err - err_exact) < 1e-6);
    CHECK(err < 3e-4);
  }
  fs::remove_all(dir);
}

TEST_CASE("vdb velocity: frames of a pattern are interpolated in time") {
  const fs::path dir = temp_dir("frames");
  // Frame f holds the uniform field (f, 0, 0): halfway between frames 1
  // and 2 (t = 1.5 / fps after first_frame 0) the velocity is 1.5.
  for (int f = 0; f < 3; ++f) {
    auto g = openvdb::Vec3SGrid::create(openvdb::Vec3f(float(f), 0, 0));
    g->setName("vel");
    g->tree().setValueOn(openvdb::Coord(0, 0, 0), openvdb::Vec3f(float(f), 0, 0));
    write_grids((dir / ("v." + std::string(f < 10 ? "000" : "00") + std::to_string(f) + ".vdb")).string(), {g});
  }
  VdbVelocityParams vp;
  vp.fps = 10;
  const VelocityFieldPtr<3> field = read_vdb_velocity((dir / "v.####.vdb").string(), vp);
  CHECK(field->velocity(Vec3d(0, 0, 0), 0.15).x() == doctest::Approx(1.5).epsilon(1e-6));
  CHECK(field->velocity(Vec3d(3, 3, 3), 0.2).x() == doctest::Approx(2.0).epsilon(1e-6));
  // Frame 3 does not exist: a located error.
  try {
    field->velocity(Vec3d(0, 0, 0), 0.25);
    FAIL("no error for a missing frame");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("needs frame 3 (" + (dir / "v.0003.vdb").string() + "), which is missing") !=
          std::string::npos);
  }
  vp.first_frame = 7;
  CHECK_THROWS_WITH_AS(read_vdb_velocity((dir / "v.####.vdb").string(), vp),
                       ((dir / "v.####.vdb").string() + ": the first frame, 7 (" + (dir / "v.0007.vdb").string() +
                        "), is missing")
                           .c_str(),
                       Error);
  fs::remove_all(dir);
}

TEST_CASE("vdb velocity: bad grids get located errors") {
  const fs::path dir = temp_dir("bad");
  openvdb::initialize();
  const std::string scalar = (dir / "scalar.vdb").string();
  auto sdf = openvdb::FloatGrid::create(0.1f);
  sdf->setName("surface");
  sdf->setGridClass(openvdb::GRID_LEVEL_SET);
  write_grids(scalar, {sdf});
  CHECK_THROWS_WITH_AS(read_vdb_velocity(scalar), (scalar + ": no float vector grid; grids: 'surface' (float)").c_str(), Error);
  VdbVelocityParams vp;
  vp.grid = "surface";
  CHECK_THROWS_WITH_AS(read_vdb_velocity(scalar, vp),
                       (scalar + ": grid 'surface' holds float (class level set), not a float vector (vec3s) velocity grid").c_str(),
                       Error);
  vp.grid = "vel";
  CHECK_THROWS_WITH_AS(read_vdb_velocity(scalar, vp), (scalar + ": no grid 'vel'; grids: 'surface' (float)").c_str(), Error);

  const std::string nan = (dir / "nan.vdb").string();
  auto g = openvdb::Vec3SGrid::create(openvdb::Vec3f(0.0f));
  g->setName("vel");
  g->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
  g->tree().setValueOn(openvdb::Coord(1, 2, 3), openvdb::Vec3f(0, std::numeric_limits<float>::quiet_NaN(), 0));
  write_grids(nan, {g});
  CHECK_THROWS_WITH_AS(read_vdb_velocity(nan),
                       (nan + ": grid 'vel': non-finite velocity at voxel (1, 2, 3), world (0.5, 1, 1.5)").c_str(), Error);
  CHECK_THROWS_WITH_AS(read_vdb_velocity((dir / "none.vdb").string()), ((dir / "none.vdb").string() + ": no such file").c_str(),
                       Error);
  fs::remove_all(dir);
}

TEST_CASE("ply velocity: points with velocities are interpolated by MLS fits") {
  const fs::path dir = temp_dir("ply");
  // The rotation sampled at jittered lattice points: a quadratic fit per
  // component reproduces a linear field exactly (to float rounding).
  SampleParams<3> sp;
  sp.spacing = 0.05f;
  sp.band = 0.2f;
  PointCloud<3> cloud = sample_shape<3>(Sphere<3>(Vec3d(0, 0, 0), 0.4), sp);
  cloud.enable_velocity();
  const RotationField<3> exact(kCenter, kPeriod);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Vec3d u = exact.velocity(cloud.position(i).cast<double>(), 0.0);
    for (int a = 0; a < 3; ++a) cloud.velocity[size_t(a)][i] = float(u[a]);
  }
  const std::string path = (dir / "vel.ply").string();
  PlyInfo info;
  info.comments["kernel_radius"] = "0.1";
  write_ply<3>(path, cloud, info);
  const VelocityFieldPtr<3> field = read_ply_velocity(path);
  const Vec3d x(0.31, 0.07, -0.12);  // within the sampled band
  CHECK((field->velocity(x, 0.0) - exact.velocity(x, 0.0)).norm() < 1e-4);
  CHECK((field->jacobian(x, 0.0) - exact.jacobian(x, 0.0)).norm() < 1e-3);
  // A file without velocities.
  PointCloud<3> plain = sample_shape<3>(Sphere<3>(Vec3d(0, 0, 0), 0.4), sp);
  const std::string no_vel = (dir / "plain.ply").string();
  write_ply<3>(no_vel, plain, info);
  CHECK_THROWS_WITH_AS(read_ply_velocity(no_vel), (no_vel + ": vertex element lacks vx, vy, vz properties (a velocity point file)").c_str(), Error);
  write_ply<3>(no_vel, cloud);
  CHECK_THROWS_WITH_AS(read_ply_velocity(no_vel),
                       (no_vel + ": no kernel radius: give one, or a 'comment kernel_radius R' in the header").c_str(), Error);
  fs::remove_all(dir);
}

TEST_CASE("vdb velocity: a simulation's advect operation reads field vdb") {
  const fs::path dir = temp_dir("simulation");
  const std::string path = (dir / "rot.vdb").string();
  write_grids(path, {rotation_grid(0.05, false)});
  install_velocity_readers();
  SampleParams<3> sp;
  sp.spacing = 0.04f;
  sp.band = 0.24f;
  LevelSetParams lp;
  lp.radius = 0.08f;
  const Sphere<3> ball(Vec3d(0.35, 0, 0), 0.2);
  // Through the operation's text parameters, as a scene file passes them.
  Simulation<3> sim(LevelSet<3>(sample_shape<3>(ball, sp), lp),
                    {OperationSpec{"advect", 0.0, INFINITY, {{"field", "vdb"}, {"file", path}, {"spacing", "0.04"}, {"max_dt", "0.05"}}}});
  sim.step(kPeriod / 4);
  // A quarter turn about kCenter: the ball's centre goes to c + R90 (c0 - c).
  const Vec3d d = Vec3d(0.35, 0, 0) - kCenter;
  const Vec3d c1 = kCenter + Vec3d(-d.y(), d.x(), d.z());
  // The zero set of the resulting level set against the rotated ball.
  // Bound: a tenth of the spacing (the field is exact; the carried samples
  // are 1.5e-4 off, above).
  const SurfaceSamples<3> P = project_near_interface(sim.level_set());
  REQUIRE(P.size() > 100);
  double worst = 0.0;
  for (size_t i = 0; i < P.size(); ++i) worst = std::max(worst, std::abs((P.position(i).cast<double>() - c1).norm() - 0.2));
  MESSAGE("simulation: zero set within " << worst << " of the rotated ball");
  CHECK(worst < 0.004);
  // Parameters of the file fields are errors on the analytic ones.
  CHECK_THROWS_WITH_AS(Simulation<3>(LevelSet<3>(sample_shape<3>(ball, sp), lp),
                                     {OperationSpec{"advect", 0.0, INFINITY, {{"field", "enright"}, {"file", path}, {"spacing", "0.04"}, {"max_dt", "0.05"}}}}),
                       "simulation: operation 0 (advect): velocity field 'enright': parameters 'file', 'grid', 'fps', "
                       "'first_frame' and 'points_radius' apply to the vdb and points fields only",
                       Error);
  CHECK_THROWS_WITH_AS(Simulation<3>(LevelSet<3>(sample_shape<3>(ball, sp), lp),
                                     {OperationSpec{"advect", 0.0, INFINITY, {{"field", "vdb"}, {"file", (dir / "nope.vdb").string()}, {"spacing", "0.04"}, {"max_dt", "0.05"}}}}),
                       ("simulation: operation 0 (advect): " + (dir / "nope.vdb").string() + ": no such file").c_str(), Error);
  fs::remove_all(dir);
}
