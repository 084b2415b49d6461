// The Simulation driver: every operation is validated before anything
// runs; steps hand the state between advection and value flows.
#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/evolution/simulation.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls;

namespace {

LevelSet<2> disk() {
  SampleParams<2> sp;
  sp.spacing = 0.01f;
  sp.fill = SampleFill::Inside;
  LevelSetParams lp;
  lp.radius = 0.02f;
  return LevelSet<2>(sample_shape<2>(Sphere<2>(VecD<2>(0.5, 0.5), 0.2), sp), lp);
}

OperationSpec rotate() {
  OperationSpec op;
  op.kind = "advect";
  op.params = {{"field", "rotation"}, {"period", "1"}, {"center", "0.5,0.5"}, {"spacing", "0.01"}, {"max_dt", "0.01"}};
  return op;
}

std::string error_of(std::vector<OperationSpec> ops) {
  try {
    Simulation<2> sim(disk(), std::move(ops));
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

// Mean distance of the projected zero set from (0.5, 0.5).
double radius_of(const LevelSet<2>& ls) {
  const SurfaceSamples<2> P = project_near_interface(ls);
  double s = 0.0;
  for (size_t i = 0; i < P.size(); ++i) s += (P.position(i).cast<double>() - VecD<2>(0.5, 0.5)).norm();
  return s / double(P.size());
}

}  // namespace

TEST_CASE("simulation: bad operations are refused before anything runs, with the operation named") {
  OperationSpec op = rotate();
  op.kind = "advekt";
  CHECK(error_of({op}) == "simulation: operation 0 (advekt): unknown operation; valid: advect, mean_curvature, normal_motion");
  op = rotate();
  op.params["field"] = "swirl";
  CHECK(error_of({rotate(), op}) ==
        "simulation: operation 1 (advect): unknown velocity field 'swirl'; valid: rotation, vortex");
  op = rotate();
  op.params["fild"] = "vortex";
  CHECK(error_of({op}).find("unknown parameter 'fild'; valid: ") != std::string::npos);
  op = rotate();
  op.params.erase("max_dt");
  CHECK(error_of({op}) == "simulation: operation 0 (advect): parameter 'max_dt' is required");
  op = rotate();
  op.params["max_dt"] = "-0.01";
  CHECK(error_of({op}).find("'max_dt' must be in [0") != std::string::npos);
  op = rotate();
  op.params["spacing"] = "fine";
  CHECK(error_of({op}) == "simulation: operation 0 (advect): parameter 'spacing' must be a finite number, got 'fine'");
  op = rotate();
  op.params["integrator"] = "rk5";
  CHECK(error_of({op}).find("unknown time integrator 'rk5'") != std::string::npos);
  op = rotate();
  op.params["period"] = "nan";
  CHECK(error_of({op}).find("must be a finite number") != std::string::npos);
  op = rotate();
  op.start = 1.0;
  op.end = 0.5;
  CHECK(error_of({op}) == "simulation: operation 0 (advect): needs a finite start before its end");
  OperationSpec mc;
  mc.kind = "mean_curvature";
  mc.params = {{"dt", "-1e-5"}};
  CHECK(error_of({mc}).find("'dt' must be in [0") != std::string::npos);
  mc.params = {{"remarch_interval", "2.5"}};
  CHECK(error_of({mc}).find("must be an integer") != std::string::npos);
  OperationSpec nm;
  nm.kind = "normal_motion";
  CHECK(error_of({nm}) == "simulation: operation 0 (normal_motion): parameter 'speed' is required");

  Simulation<2> sim(disk(), {rotate()});
  CHECK_THROWS_WITH_AS(sim.step(-0.1), "simulation: time step must be positive and finite, got -0.1", Error);
  CHECK_THROWS_AS(sim.step(std::nan("")), Error);
}

TEST_CASE("simulation: a rotation then a curvature flow, frame by frame") {
  OperationSpec mc;
  mc.kind = "mean_curvature";
  mc.start = 0.1;
  OperationSpec op = rotate();
  op.end = 0.1;
  Simulation<2> sim(disk(), {op, mc});
  const double r0 = radius_of(sim.level_set());
  for (int frame = 0; frame < 4; ++frame) sim.step(0.025);
  CHECK(sim.time() == doctest::Approx(0.1));
  // Rotated by 36 degrees: the disk (centred on the axis) is unchanged.
  CHECK(std::abs(radius_of(sim.level_set()) - r0) < 1e-4);
  for (int frame = 0; frame < 2; ++frame) sim.step(0.0025);
  // r^2 = r0^2 - 2t: 0.04 - 0.01 after t = 0.005.
  CHECK(std::abs(radius_of(sim.level_set()) - std::sqrt(r0 * r0 - 0.01)) < 5e-4);
}
