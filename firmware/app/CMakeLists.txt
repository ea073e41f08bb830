# hips_app: the navigator (estimator wiring), the track output and the configuration file.
add_library(hips_app navigator.cpp track.cpp config_file.cpp config.cpp rfid_link.cpp nav_setup.cpp)
target_link_libraries(hips_app PUBLIC hips_base hips_estimation hips_rfid hips_calibration hips_export hips_hal)
hips_expose_headers(hips_app firmware/app)
target_include_directories(hips_app PRIVATE ${TOMLPP_INCLUDE_DIR})
hips_set_warnings(hips_app)
