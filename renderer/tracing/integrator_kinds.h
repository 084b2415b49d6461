// Private to pbls_render: the registry of integrators. The table is held
// by the scene-file reader (scene_file.cpp), next to the other families of
// scene types, and read by make_integrator (path_tracer.cpp), so that a
// scene file's "type" and --integrator accept exactly the same names.
#pragma once

#include "render/tracing/integrator.h"

#include "pbls/base/type_table.h"

#include <memory>

namespace pbls::render {

class JsonValue;

struct IntegratorKind {
  /// Reads the kind's own keys of a scene file's "integrator" object.
  void (*read)(const JsonValue& v, IntegratorParams& params);
  /// Builds it; throws pbls::Error for parameters out of range.
  std::unique_ptr<Integrator> (*make)(const IntegratorParams& params, const Scene& scene);
};

const TypeTable<IntegratorKind>& integrator_table();

/// The integrators of path_tracer.cpp, for the table.
std::unique_ptr<Integrator> make_path_tracer(const IntegratorParams& params, const Scene& scene);
std::unique_ptr<Integrator> make_normals_integrator(const IntegratorParams& params, const Scene& scene);
std::unique_ptr<Integrator> make_depth_integrator(const IntegratorParams& params, const Scene& scene);

}  // namespace pbls::render
