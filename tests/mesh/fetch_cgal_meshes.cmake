# Puts the real meshes that the mesh tests, the shipped mesh scenes and the
# benchmarks use (CGAL's demo data) in the `cgal/` folder of the default data
# folder, where the data search path finds them as "cgal/<name>.off" from any
# build (pbls/base/data_path.h). They come from Debian's libcgal-demo
# package: `apt-get download` and `dpkg -x` into a scratch folder beside the
# target (nothing is installed), then only the listed files are taken out of
# the package's data.tar.gz and renamed into place one by one, so a reader,
# or a build of another tree fetching at the same time, never sees a
# truncated mesh. When every mesh is there already, nothing is downloaded.
# The outcome, also "unavailable (...)" when the package could not be had
# (offline; the tests then use generated meshes), goes to STAMP if given,
# and the next run tries again.
#   cmake [-DOUT_DIR=<dir>] [-DSTAMP=<file>] -P fetch_cgal_meshes.cmake
#   cmake -DPRINT_DIR=ON -P fetch_cgal_meshes.cmake   (prints the default OUT_DIR)
set(meshes fandisk.off knot1.off elephant.off armadillo.off bunny00.off
           elephant-with-holes.off mech-holes-shark.off)

# The default data folder, by the rules of default_data_dir() in
# pbls/base/data_path.cpp (tests/render/test_data_path.cpp checks that the
# two agree): $XDG_DATA_HOME/pbls when XDG_DATA_HOME is absolute, else
# $HOME/.local/share/pbls.
if(NOT OUT_DIR)
  if(NOT "$ENV{XDG_DATA_HOME}" STREQUAL "" AND IS_ABSOLUTE "$ENV{XDG_DATA_HOME}")
    set(OUT_DIR "$ENV{XDG_DATA_HOME}/pbls/cgal")
  elseif(NOT "$ENV{HOME}" STREQUAL "")
    set(OUT_DIR "$ENV{HOME}/.local/share/pbls/cgal")
  endif()
endif()
if(PRINT_DIR)
  execute_process(COMMAND "${CMAKE_COMMAND}" -E echo "${OUT_DIR}")
  return()
endif()

# Records the outcome in STAMP and prints it, except that a build finding
# the meshes where the last one put them stays quiet; a failure is printed
# every time.
set(old "")
if(STAMP AND EXISTS "${STAMP}")
  file(READ "${STAMP}" old)
  string(STRIP "${old}" old)
endif()
function(finish status)
  if(status STREQUAL "present in ${OUT_DIR}" AND
     (old STREQUAL "present in ${OUT_DIR}" OR old STREQUAL "fetched into ${OUT_DIR}"))
    return()
  endif()
  message(STATUS "CGAL meshes: ${status}")
  if(STAMP)
    file(WRITE "${STAMP}" "${status}\n")
  endif()
endfunction()

set(retry "the tests use generated meshes, the shipped mesh scenes cannot be rendered, and the next build tries again")
if(NOT OUT_DIR)
  finish("unavailable (no default data folder: neither XDG_DATA_HOME nor HOME is set); ${retry}")
  return()
endif()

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
  finish("unavailable (no apt-get, dpkg or tar); ${retry}")
  return()
endif()

# The scratch folder is a sibling of OUT_DIR, on the same file system, so
# the final renames are atomic (POSIX rename(2)); its name is unique to this
# run. A folder that cannot be made (a read-only home) is an outcome, not a
# build error.
get_filename_component(parent "${OUT_DIR}" DIRECTORY)
string(RANDOM LENGTH 12 tag)
set(work "${parent}/.cgal-fetch-${tag}")
execute_process(COMMAND "${CMAKE_COMMAND}" -E make_directory "${work}" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  string(STRIP "${err}" err)
  finish("unavailable (cannot create a folder in ${parent}: ${err}); ${retry}")
  return()
endif()

function(fail status)
  file(REMOVE_RECURSE "${work}")
  finish("unavailable (${status}); ${retry}")
endfunction()

# Short timeouts and no retries: an offline machine fails in seconds.
execute_process(
  COMMAND "${APT_GET}" download -q -o Acquire::http::Timeout=10 -o Acquire::Retries=0 libcgal-demo
  WORKING_DIRECTORY "${work}" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err TIMEOUT 180)
file(GLOB deb "${work}/libcgal-demo_*.deb")
if(NOT rc EQUAL 0 OR NOT deb)
  string(STRIP "${err}" err)
  fail("apt-get download libcgal-demo failed: ${err}")
  return()
endif()
execute_process(COMMAND "${DPKG}" -x "${deb}" "${work}/root" RESULT_VARIABLE rc ERROR_VARIABLE err)
set(data "${work}/root/usr/share/doc/libcgal-dev/data.tar.gz")
if(NOT rc EQUAL 0 OR NOT EXISTS "${data}")
  fail("dpkg -x failed or no data.tar.gz: ${err}")
  return()
endif()
set(members "")
foreach(m IN LISTS meshes)
  list(APPEND members "data/meshes/${m}")
endforeach()
execute_process(COMMAND "${TAR}" xzf "${data}" -C "${work}" ${members} RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("data.tar.gz lacks a mesh: ${err}")
  return()
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" -E make_directory "${OUT_DIR}" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  string(STRIP "${err}" err)
  fail("cannot create ${OUT_DIR}: ${err}")
  return()
endif()
foreach(m IN LISTS meshes)
  file(RENAME "${work}/data/meshes/${m}" "${OUT_DIR}/${m}" RESULT rc)
  if(NOT rc EQUAL 0)
    fail("cannot move ${m} into ${OUT_DIR}: ${rc}")
    return()
  endif()
endforeach()
file(REMOVE_RECURSE "${work}")
finish("fetched into ${OUT_DIR}")
