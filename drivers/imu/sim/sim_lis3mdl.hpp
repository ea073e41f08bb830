// Simulated LIS3MDL: reset values, WHO_AM_I, address-bit auto-increment (I2C bit7 / SPI bit6),
// SOFT_RST, STATUS_REG (ZYXDA, ZYXOR), outputs fed from uT samples with the configured scale,
// conversions only in continuous mode, TEMP_OUT when CTRL_REG1.TEMP_EN is set, and the DRDY pin
// (high while a new sample is unread, low once the outputs are read).
#pragma once

#include <cstdint>

#include "base/types.hpp"
#include "drivers/imu/lis3mdl_regs.hpp"
#include "drivers/imu/sim/sim_chip.hpp"

namespace hips::drivers::imu::sim {

class SimLis3mdl final : public SimRegisterChip {
 public:
  SimLis3mdl();

  /// Produces one sample (uT, sensor frame; die temperature °C) at t_ns if the chip is in
  /// continuous mode. An unread previous sample sets the overrun bits. Returns true when the
  /// outputs changed.
  bool push_sample(const Vec3& mag_ut, double temp_c = 25.0, int64_t t_ns = 0);
  /// Connects the DRDY pin to a simulated GPIO (nullptr = not wired).
  void attach_drdy(SimDataReadyLine* line) { drdy_ = line; }
  void set_reset_busy_reads(int n) { reset_busy_reads_ = n; }

 protected:
  void decode(hal::BusKind kind, uint8_t addr, uint8_t& reg, bool& autoinc,
              bool& spi_read) const override;
  void on_write(uint8_t reg, uint8_t value) override;
  uint8_t on_read(uint8_t reg) override;
  void on_reset() override {
    reset_reads_left_ = 0;
    drdy_high_ = false;
  }

 private:
  SimDataReadyLine* drdy_ = nullptr;
  bool drdy_high_ = false;
  int reset_busy_reads_ = 1;
  int reset_reads_left_ = 0;
};

}  // namespace hips::drivers::imu::sim
