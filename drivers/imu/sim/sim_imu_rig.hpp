// Both simulated chips on simulated buses, a simulated INT1 line and a manual clock: what a test or
// a playback run needs to push recorded (or synthetic) SI samples through the real drivers.
#pragma once

#include "base/types.hpp"
#include "drivers/imu/sim/sim_lis3mdl.hpp"
#include "drivers/imu/sim/sim_lsm6dsox.hpp"

namespace hips::drivers::imu::sim {

class SimImuRig {
 public:
  /// kind selects the wire encoding (both chips on one I2C bus, or both on SPI) and the time
  /// each transfer takes on the clock (400 kHz I2C, 10 MHz SPI).
  explicit SimImuRig(hal::BusKind kind = hal::BusKind::kI2c, int64_t start_ns = 0);

  /// Moves the clock to the sample's time and loads it into the LSM6DSOX (pulsing INT1).
  /// Requires has_acc and has_gyr (a missing gyro is fed as zero).
  void feed(const ImuSample& s);
  /// Loads a magnetometer sample (the clock is moved forward to its time if behind; the die
  /// temperature is the IMU's last one).
  void feed(const MagSample& s);

  SimLsm6dsox lsm;
  SimLis3mdl lis;
  ManualTimebase clock;
  SimDataReadyLine int1;
  /// The LIS3MDL's DRDY pin; wired to the chip, for a unit to use only if its board wires it.
  SimDataReadyLine mag_drdy;
  SimBus lsm_bus;
  SimBus lis_bus;
};

}  // namespace hips::drivers::imu::sim
