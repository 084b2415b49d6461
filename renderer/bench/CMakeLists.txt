# pbls::bench: the benchmarks behind `pbls bench NAME --json`, each printing
# one JSON object, and the in-run OpenVDB reference they compare against
# (openvdb_reference.cpp is the only file here that includes OpenVDB).
# PBLS_BENCHMARKS=OFF (the debug-asan preset, CI's sanitizer leg) builds
# the program with an empty benchmark table instead (no_benchmarks.cpp):
# under ASan the benchmarks are about a quarter of the compile time, and
# the sanitizer leg runs none of them.
option(PBLS_BENCHMARKS "Build the benchmarks into the program (pbls bench)" ON)
if(NOT PBLS_BENCHMARKS)
  add_library(pbls_bench STATIC no_benchmarks.cpp)
  add_library(pbls::bench ALIAS pbls_bench)
  target_include_directories(pbls_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(pbls_bench PRIVATE pbls_options)
  return()
endif()
add_library(pbls_bench STATIC
  benchmarks.cpp
  bench_claims.cpp
  bench_chapter7.cpp
  bench_convert.cpp
  bench_core.cpp
  bench_evolution.cpp
  bench_fluid.cpp
  bench_fluid_volume.cpp
  bench_poisson.cpp
  bench_chapter7_wcsph.cpp
  bench_chapter7_filter.cpp
  bench_frame.cpp
  bench_process.cpp
  bench_render.cpp
  bench_vs_openvdb.cpp
  openvdb_reference.cpp
)
add_library(pbls::bench ALIAS pbls_bench)
target_include_directories(pbls_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_bench
  PUBLIC pbls::cli
  PRIVATE pbls::core pbls::evolution pbls::mesh pbls::io pbls::fluids pbls::testing
          pbls::render pbls::imaging nlohmann_json::nlohmann_json TBB::tbb OpenVDB::openvdb pbls_options)
# bench frame runs Blender on this script (cycles_frame.py) when Blender is
# installed; --cycles-script overrides the path.
set_source_files_properties(bench_frame.cpp PROPERTIES
  COMPILE_DEFINITIONS "PBLS_CYCLES_SCRIPT=\"${CMAKE_CURRENT_SOURCE_DIR}/cycles_frame.py\"")
# bench fluid-dam-break --blender runs Blender's Mantaflow on this script
# when Blender is installed; --blender-script overrides the path.
set_source_files_properties(bench_fluid.cpp PROPERTIES
  COMPILE_DEFINITIONS "PBLS_MANTA_DAM_BREAK_SCRIPT=\"${PROJECT_SOURCE_DIR}/tests/fluids/blender_dam_break.py\"")
