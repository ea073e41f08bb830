// Simulated LSM6DSOX: reset values, WHO_AM_I, CTRL3_C.IF_INC auto-increment, SW_RESET that clears
// after a configurable number of reads, STATUS_REG XLDA/GDA/TDA, output registers fed from SI
// samples with the full scale the registers currently select, INT1 data-ready (pulsed/latched).
#pragma once

#include <cstdint>

#include "drivers/imu/lsm6dsox_regs.hpp"
#include "drivers/imu/sim/sim_chip.hpp"
#include "firmware/estimation/types.hpp"

namespace hips::drivers::imu::sim {

class SimLsm6dsox final : public SimRegisterChip {
 public:
  SimLsm6dsox();

  /// Produces one sample at t_ns from SI values (sensor frame): acc m/s^2, gyr rad/s, °C.
  /// Sensors in power-down (ODR = 0) produce nothing. Pulses INT1 when routed. Returns true when
  /// any output register changed.
  bool push_sample(int64_t t_ns, const Vec3& acc_mps2, const Vec3& gyr_rads, double temp_c = 25.0);

  /// Connects INT1 to a simulated GPIO (nullptr = not wired).
  void attach_int1(SimDataReadyLine* line) { int1_ = line; }
  /// Reads of CTRL3_C during which SW_RESET still reads 1 (-1: never clears, for timeout tests).
  void set_reset_busy_reads(int n) { reset_busy_reads_ = n; }
  bool int1_level() const { return int1_level_; }

 protected:
  void decode(hal::BusKind kind, uint8_t addr, uint8_t& reg, bool& autoinc,
              bool& spi_read) const override;
  void on_write(uint8_t reg, uint8_t value) override;
  uint8_t on_read(uint8_t reg) override;
  void on_reset() override;

 private:
  SimDataReadyLine* int1_ = nullptr;
  int reset_busy_reads_ = 2;
  int reset_reads_left_ = 0;
  bool int1_level_ = false;
};

}  // namespace hips::drivers::imu::sim
