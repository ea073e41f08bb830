hips_add_test(test_calibration LABEL unit
  SOURCES test_calibration_file.cpp test_imu_calibration.cpp test_mag_walker.cpp test_commands.cpp
  LIBS hips_calibration_fitting hips_sim_calib hips_alloc_counter)
