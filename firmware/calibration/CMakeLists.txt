# hips_calibration: calibration of the inertial platform and of the walker (docs/calibration.md).
add_library(hips_calibration
  calibration.cpp
  calibration_file.cpp
  static_segments.cpp
  imu_calibration.cpp
  mag_calibration.cpp
  walker_calibration.cpp
  commands.cpp)
hips_expose_headers(hips_calibration firmware/calibration)
if(NOT TOMLPP_INCLUDE_DIR)
  message(FATAL_ERROR "hips_calibration needs toml++ (Debian: libtomlplusplus-dev)")
endif()
# toml++ is used header-only (in calibration_file.cpp alone), as a system include: its own
# code is not held to the project's warning set.
target_include_directories(hips_calibration SYSTEM PRIVATE ${TOMLPP_INCLUDE_DIR})
target_link_libraries(hips_calibration PUBLIC hips_base hips_estimation hips_playback)
hips_set_warnings(hips_calibration)
