# Rendering on a farm (README, "Rendering on a cluster"): the frame claims
# in-process (test_farm), concurrent local workers and the bad input of
# pbls farm (test_workers.sh, test_farm_cli.sh), and a real one-node Slurm
# cluster (test_slurm.sh: needs root and the Debian packages slurm-wlm and
# munge; skipped, with the reason, where its daemons cannot start).
pbls_add_test_suite(test_farm test_claims.cpp)
target_link_libraries(test_farm PRIVATE pbls::base)

foreach(script workers farm_cli slurm)
  add_test(NAME "farm: ${script}" COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_${script}.sh
                $<TARGET_FILE:pbls> ${PROJECT_SOURCE_DIR})
  set_tests_properties("farm: ${script}" PROPERTIES SKIP_RETURN_CODE 77
                       SKIP_REGULAR_EXPRESSION "skipping this test: " TIMEOUT 300
                       ENVIRONMENT "PBLS_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache")
endforeach()
# The cluster's tasks and the concurrent workers use both cores.
set_tests_properties("farm: slurm" "farm: workers" PROPERTIES PROCESSORS 2)
