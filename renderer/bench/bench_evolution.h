/// @file bench_evolution.h
/// @brief Our side of Enright's deformation test, shared by `pbls bench
/// enright` and `pbls bench vs-openvdb`.
#pragma once

#include "pbls/evolution/advection.h"

#include <nlohmann/json.hpp>

namespace pbls::app {

struct EnrightOptions {
  float spacing = 0.01f;       ///< h of the points near the interface (0.01: a 100^3 grid's spacing)
  double dt = 0.01;
  AdvectionParams advection;   ///< its spacing is set to `spacing`
  int threads = 0;             ///< 0: all
  bool diagnostics = true;     ///< also measure t = 1.5 at a finer quadrature and rebuilt at h / 2
};

/// Advects the sphere of radius 0.15 at (0.35, 0.35, 0.35) through
/// Enright's field (T = 3) to t = 1.5 and 3: the JSON of `pbls bench
/// enright` (volume losses, shape error, points, seconds, method, stats).
nlohmann::json run_enright(const EnrightOptions& options);

}  // namespace pbls::app
