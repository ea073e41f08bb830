# End-to-end calibration: uncalibrated walk + the unit's calibration file vs. perfect sensors.
if(TARGET hips_sim AND TARGET hips_sim_calib AND TARGET hips_cli_lib)
  hips_add_test(test_calibration_e2e LABEL accuracy
    SOURCES test_calibration_e2e.cpp
    LIBS hips_cli_lib hips_sim hips_sim_calib hips_calibration_fitting)
endif()
