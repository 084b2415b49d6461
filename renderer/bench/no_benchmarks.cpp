#include "render/bench/benchmarks.h"

// The benchmark table of a build configured with PBLS_BENCHMARKS=OFF (CI's
// sanitizer leg, the debug-asan preset; renderer/bench/CMakeLists.txt): no
// benchmarks, so that build does not compile them (a quarter of its
// compile time). `pbls bench NAME` then finds no NAME.
namespace pbls::app {

std::span<const Benchmark> benchmarks() { return {}; }

}  // namespace pbls::app
