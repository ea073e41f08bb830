# The `hips` executable of the host build: file playback + the device's estimator.
add_library(hips_cli_lib replay_session.cpp cmd_replay.cpp cmd_calibrate_step.cpp cmd_eval.cpp
  live_feed.cpp)
target_link_libraries(hips_cli_lib PUBLIC hips_app hips_playback hips_export hips_device hips_command_line
                      PRIVATE hips_version)
hips_expose_headers(hips_cli_lib firmware/cli)
hips_set_warnings(hips_cli_lib)

add_executable(hips main.cpp)
target_link_libraries(hips PRIVATE hips_cli_lib hips_calibration_fitting hips_export hips_device_sim hips_version)
hips_set_warnings(hips)
install(TARGETS hips RUNTIME DESTINATION bin)
