# The one version of HIPS (hips --version, the recording metadata, the ULog ver_sw, the Debian
# package): the project version of the root CMakeLists.txt, plus the git description when the
# source is a git checkout:
#   0.1.0                       a release tag v0.1.0 at HEAD (or no git at all)
#   0.1.0+git12.gb9eebd1        12 commits after tag v0.1.0 (no tag: the commit count of HEAD)
#   0.1.0+git12.gb9eebd1.dirty  uncommitted changes at configure time
# Every character is valid in a Debian version and the commit count keeps dpkg's ordering.
# Result: HIPS_VERSION, and ${PROJECT_BINARY_DIR}/generated/firmware/version.hpp with
# hips::kVersion (target hips_version: link it and #include "firmware/version.hpp").
# CMake re-runs when HEAD moves (a commit, a checkout), so the header follows the source.

find_package(Git QUIET)
set(HIPS_VERSION "${PROJECT_VERSION}")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --absolute-git-dir
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _hips_git_dir
                  RESULT_VARIABLE _hips_git_rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
if(GIT_FOUND AND _hips_git_rc EQUAL 0)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --tags --match "v[0-9]*" --long --dirty --always
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _hips_describe
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  set(_hips_dirty "")
  if(_hips_describe MATCHES "-dirty$")
    set(_hips_dirty ".dirty")
    string(REGEX REPLACE "-dirty$" "" _hips_describe "${_hips_describe}")
  endif()
  if(_hips_describe MATCHES "^v([0-9.]+)-([0-9]+)-g([0-9a-f]+)$")
    set(_hips_tag "${CMAKE_MATCH_1}")
    set(_hips_count "${CMAKE_MATCH_2}")
    set(_hips_hash "${CMAKE_MATCH_3}")
    if(NOT _hips_tag VERSION_EQUAL PROJECT_VERSION)
      message(WARNING "git tag v${_hips_tag} differs from the project version ${PROJECT_VERSION}")
    endif()
  else()  # no release tag yet: count every commit
    set(_hips_hash "${_hips_describe}")
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-list --count HEAD
                    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _hips_count
                    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  endif()
  if(_hips_count STREQUAL "0" AND _hips_dirty STREQUAL "")
    set(HIPS_VERSION "${PROJECT_VERSION}")
  elseif(_hips_hash MATCHES "^[0-9a-f]+$")
    set(HIPS_VERSION "${PROJECT_VERSION}+git${_hips_count}.g${_hips_hash}${_hips_dirty}")
  endif()
  # Re-configure when HEAD moves: logs/HEAD grows on every commit, checkout and reset.
  foreach(_f "${_hips_git_dir}/logs/HEAD" "${_hips_git_dir}/HEAD")
    if(EXISTS "${_f}")
      set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_f}")
    endif()
  endforeach()
endif()
message(STATUS "HIPS version ${HIPS_VERSION}")

configure_file(${CMAKE_CURRENT_LIST_DIR}/Version.hpp.in
               ${PROJECT_BINARY_DIR}/generated/firmware/version.hpp @ONLY)
add_library(hips_version INTERFACE)
target_include_directories(hips_version INTERFACE ${PROJECT_BINARY_DIR}/generated)
