hips_add_test(test_imu_drivers LABEL unit
  SOURCES test_lsm6dsox.cpp test_lis3mdl.cpp test_imu_unit.cpp test_imu_fifo.cpp test_imu_watermark.cpp
          test_mag_stamps.cpp test_sim_chips.cpp
  LIBS hips_imu_sim hips_imu_drivers hips_alloc_counter)
if(TARGET hips_linux_bus)
  hips_add_test(test_linux_bus LABEL unit SOURCES test_linux_bus.cpp
    LIBS hips_linux_bus hips_imu_sim hips_imu_drivers)
endif()
hips_add_test(test_imu_replay_data LABEL data SOURCES test_imu_replay_data.cpp
  LIBS hips_imu_sim hips_imu_drivers)
