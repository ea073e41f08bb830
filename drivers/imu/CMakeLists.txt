# hips_imu_drivers: LSM6DSOX + LIS3MDL drivers over hal::RegisterBus, and ImuUnit combining them.
# Depends on interfaces only (hips_hal); the Linux buses are wired in by the composition root.
add_library(hips_imu_drivers timebase.cpp register_config.cpp chip_driver.cpp chip_clock.cpp lsm6dsox.cpp
            lis3mdl.cpp imu_unit.cpp)
target_link_libraries(hips_imu_drivers PUBLIC hips_hal)
hips_expose_headers(hips_imu_drivers drivers/imu)
hips_set_warnings(hips_imu_drivers)

add_subdirectory(sim)
