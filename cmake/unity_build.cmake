# Unity builds: CMake compiles a target's sources in batches of
# CMAKE_UNITY_BUILD_BATCH_SIZE (8 when unset), each batch one translation
# unit, so the heavy headers (Eigen, OpenVDB, OpenImageIO, doctest) are
# parsed once a batch instead of once a file. Every target is batched in the
# debug-asan preset (CMAKE_UNITY_BUILD); the test suites are batched in
# every build (tests/CMakeLists.txt, pbls_add_test_suite), the libraries and
# the program only there. Files whose file-local helpers (anonymous
# namespaces, statics) share a name with another file of their target
# cannot share a translation unit with it: those listed here are compiled
# on their own, and the targets where most files clash are not batched at
# all. The lists apply whether or not a build batches (the properties are
# inert on a target that does not). A new clash is a compile error, in the
# release build for a test suite and in CI's sanitizer leg for a library,
# fixed by a line here or a rename.
# target, the file compiled on its own; the clashing name (and the file it
# clashes with)
set(pbls_unity_alone
  pbls_base        pbls/base/claim.cpp                    # host_name (atomic_file.cpp)
  pbls_evolution   pbls/evolution/velocity_field.cpp      # kPi (fluid_surface.cpp)
  pbls_imaging     renderer/imaging/image_diff.cpp        # size_text (image_io.cpp)
  pbls_render      renderer/tracing/segment_dolbow.cpp    # kUndefined (level_set_geometry.cpp)
  test_imaging     tests/imaging/test_diff_cli.cpp        # slurp (test_atomic_write.cpp)
  test_render      tests/render/test_pipeline.cpp         # error_of (test_scene.cpp)
  test_render      tests/render/test_motion_blur.cpp      # kSpacing (test_intersection.cpp)
  test_fluids      tests/fluids/test_projection.cpp       # kPi (test_poisson.cpp)
  test_fluids      tests/fluids/test_boundaries.cpp       # kJitter, kRadius (test_poisson.cpp)
  test_fluids      tests/fluids/test_fluid_solver.cpp     # column (test_standing_column.cpp)
)
while(pbls_unity_alone)
  list(POP_FRONT pbls_unity_alone target file)
  if(TARGET ${target})
    set_source_files_properties(${PROJECT_SOURCE_DIR}/${file} TARGET_DIRECTORY ${target}
                                PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  endif()
endwhile()

# Most files of these share helpers (Json, render, run_pbls, slurp ...).
foreach(target pbls_bench test_cli)
  if(TARGET ${target})
    set_target_properties(${target} PROPERTIES UNITY_BUILD OFF)
  endif()
endforeach()
