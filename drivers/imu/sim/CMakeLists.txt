# hips_imu_sim: register-level simulated LSM6DSOX / LIS3MDL with fault injection (tests, playback).
add_library(hips_imu_sim sim_chip.cpp sim_lsm6dsox.cpp sim_lis3mdl.cpp sim_imu_rig.cpp)
target_link_libraries(hips_imu_sim PUBLIC hips_imu_drivers)
hips_expose_headers(hips_imu_sim drivers/imu/sim)
hips_set_warnings(hips_imu_sim)
