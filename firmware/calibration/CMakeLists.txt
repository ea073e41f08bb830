# Calibration (docs/calibration.md), as two libraries:
# hips_calibration: the runtime part the unit links -- the per-sample correction
# (calibration.hpp) and the calibration file (calibration_file.hpp). Over the basic layer and the
# estimator's types only; toml++ (header-only, through base/toml_file.hpp) stays private.
add_library(hips_calibration calibration.cpp calibration_file.cpp)
hips_expose_headers(hips_calibration firmware/calibration)
if(NOT TOMLPP_INCLUDE_DIR)
  message(FATAL_ERROR "hips_calibration needs toml++ (Debian: libtomlplusplus-dev)")
endif()
# toml++ as a system include: its own code is not held to the project's warning set.
target_include_directories(hips_calibration SYSTEM PRIVATE ${TOMLPP_INCLUDE_DIR})
target_link_libraries(hips_calibration PUBLIC hips_base hips_estimation)
hips_set_warnings(hips_calibration)

# hips_calibration_fitting: the offline tools -- static segments, the IMU, magnetometer and
# walker fits from recordings (hence hips_playback), and the calibrate-* subcommands.
add_library(hips_calibration_fitting
  static_segments.cpp
  imu_calibration.cpp
  mag_calibration.cpp
  walker_calibration.cpp
  commands.cpp)
target_link_libraries(hips_calibration_fitting PUBLIC hips_calibration hips_playback PRIVATE hips_command_line)
hips_set_warnings(hips_calibration_fitting)
