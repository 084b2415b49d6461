# Fetches the real meshes the mesh tests use from Debian's libcgal-demo package:
# `apt-get download` and `dpkg -x` into the build tree (nothing is installed),
# then only the listed files are taken out of the package's data.tar.gz. Runs
# once per build tree: the stamp records the outcome, also when the package
# could not be had (offline; then the tests use generated meshes). Delete
# the stamp to try again.
#   cmake -DOUT_DIR=<dir> -DSTAMP=<file> -P fetch_cgal_meshes.cmake
set(meshes fandisk.off knot1.off elephant.off armadillo.off bunny00.off
           elephant-with-holes.off mech-holes-shark.off)

function(finish status)
  file(WRITE "${STAMP}" "${status}\n")
  message(STATUS "CGAL test meshes: ${status}")
endfunction()

set(have TRUE)
foreach(m IN LISTS meshes)
  if(NOT EXISTS "${OUT_DIR}/${m}")
    set(have FALSE)
  endif()
endforeach()
if(have)
  finish("present in ${OUT_DIR}")
  return()
endif()

find_program(APT_GET apt-get)
find_program(DPKG dpkg)
find_program(TAR tar)
if(NOT APT_GET OR NOT DPKG OR NOT TAR)
  finish("unavailable (no apt-get, dpkg or tar); the tests use generated meshes")
  return()
endif()

set(work "${OUT_DIR}/../cgal-download")
file(REMOVE_RECURSE "${work}")
file(MAKE_DIRECTORY "${work}")
# Short timeouts and no retries: an offline machine fails in seconds.
execute_process(
  COMMAND "${APT_GET}" download -q -o Acquire::http::Timeout=10 -o Acquire::Retries=0 libcgal-demo
  WORKING_DIRECTORY "${work}" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err TIMEOUT 180)
file(GLOB deb "${work}/libcgal-demo_*.deb")
if(NOT rc EQUAL 0 OR NOT deb)
  string(STRIP "${err}" err)
  finish("unavailable (apt-get download libcgal-demo failed: ${err}); the tests use generated meshes")
  file(REMOVE_RECURSE "${work}")
  return()
endif()
execute_process(COMMAND "${DPKG}" -x "${deb}" "${work}/root" RESULT_VARIABLE rc ERROR_VARIABLE err)
set(data "${work}/root/usr/share/doc/libcgal-dev/data.tar.gz")
if(NOT rc EQUAL 0 OR NOT EXISTS "${data}")
  finish("unavailable (dpkg -x failed or no data.tar.gz: ${err}); the tests use generated meshes")
  file(REMOVE_RECURSE "${work}")
  return()
endif()
set(members "")
foreach(m IN LISTS meshes)
  list(APPEND members "data/meshes/${m}")
endforeach()
execute_process(COMMAND "${TAR}" xzf "${data}" -C "${work}" ${members} RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  finish("unavailable (data.tar.gz lacks a mesh: ${err}); the tests use generated meshes")
  file(REMOVE_RECURSE "${work}")
  return()
endif()
file(MAKE_DIRECTORY "${OUT_DIR}")
foreach(m IN LISTS meshes)
  file(COPY "${work}/data/meshes/${m}" DESTINATION "${OUT_DIR}")
endforeach()
file(REMOVE_RECURSE "${work}")
finish("fetched into ${OUT_DIR}")
