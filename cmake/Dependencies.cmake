# All dependencies come from Debian 12 packages (see README "Install").
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# CLI11 (libcli11-dev, header-only, found in /usr/share/cmake in cross builds too): the command line.
find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
if(HIPS_WITH_LINUX_HAL)
  pkg_check_modules(GPIOD IMPORTED_TARGET libgpiod>=1.6)
  pkg_check_modules(HIDAPI IMPORTED_TARGET hidapi-hidraw)
endif()
find_path(TOMLPP_INCLUDE_DIR toml++/toml.h)
if(HIPS_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# hips_add_subdirs(<dir>...): add the sub-folders that exist (each area owns its CMakeLists).
# HIPS_SKIP_AREAS: folders (relative to the repository root, e.g. "firmware/exports") to leave out
# of this build tree, for working on one area while another is being rebuilt.
set(HIPS_SKIP_AREAS "" CACHE STRING "Areas (folders) to leave out of the build")
macro(hips_add_existing_subdirs)
  foreach(_d ${ARGN})
    file(RELATIVE_PATH _rel ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${_d})
    if(_rel IN_LIST HIPS_SKIP_AREAS)
      message(STATUS "HIPS: leaving out ${_rel}")
    elseif(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_d}/CMakeLists.txt)
      add_subdirectory(${_d})
    endif()
  endforeach()
endmacro()
