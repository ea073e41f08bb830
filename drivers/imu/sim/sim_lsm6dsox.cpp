#include "drivers/imu/sim/sim_lsm6dsox.hpp"

namespace hips::drivers::imu::sim {
namespace {

using namespace lsm6dsox;

std::array<uint8_t, 256> reset_values() {
  std::array<uint8_t, 256> r{};
  r[reg::WHO_AM_I] = kWhoAmI;
  r[reg::CTRL3_C] = kCtrl3CReset;
  r[reg::CTRL9_XL] = kCtrl9XlReset;
  return r;
}

std::array<uint8_t, 256> writable() {
  std::array<uint8_t, 256> w{};
  // Configuration registers (datasheet register map, R/W). WHO_AM_I, STATUS and outputs are RO.
  for (uint8_t r : {reg::FUNC_CFG_ACCESS, uint8_t{0x02}, uint8_t{0x07}, uint8_t{0x08}, uint8_t{0x09},
                    uint8_t{0x0A}, reg::COUNTER_BDR_REG1, uint8_t{0x0C}, reg::INT1_CTRL,
                    reg::INT2_CTRL})
    w[r] = 0xFF;
  for (uint8_t r = reg::CTRL1_XL; r <= reg::CTRL10_C; ++r) w[r] = 0xFF;
  return w;
}

void put16(std::array<uint8_t, 256>& regs, uint8_t at, int16_t v) {
  const auto u = static_cast<uint16_t>(v);
  regs[at] = static_cast<uint8_t>(u & 0xFF);
  regs[at + 1] = static_cast<uint8_t>(u >> 8);
}

}  // namespace

SimLsm6dsox::SimLsm6dsox() : SimRegisterChip(reset_values(), writable()) {}

void SimLsm6dsox::decode(hal::BusKind kind, uint8_t addr, uint8_t& r, bool& autoinc,
                         bool& spi_read) const {
  if (kind == hal::BusKind::kSpi) {
    spi_read = (addr & 0x80) != 0;
    r = static_cast<uint8_t>(addr & 0x7F);
  } else {
    r = addr;
  }
  // Multi-byte accesses increment only with IF_INC (set at reset).
  autoinc = (regs_[reg::CTRL3_C] & bits::CTRL3_C_IF_INC) != 0;
}

void SimLsm6dsox::on_write(uint8_t r, uint8_t value) {
  if (r == reg::CTRL3_C && (value & bits::CTRL3_C_SW_RESET) != 0) {
    // Software reset: every register back to default; the bit reads 1 for a while, then clears.
    reset_to_defaults();
    reset_reads_left_ = reset_busy_reads_;
    if (reset_reads_left_ != 0) regs_[reg::CTRL3_C] |= bits::CTRL3_C_SW_RESET;
    return;
  }
  SimRegisterChip::on_write(r, value);
}

uint8_t SimLsm6dsox::on_read(uint8_t r) {
  const uint8_t v = regs_[r];
  if (r == reg::CTRL3_C && (v & bits::CTRL3_C_SW_RESET) != 0 && reset_reads_left_ > 0) {
    if (--reset_reads_left_ == 0) regs_[r] = static_cast<uint8_t>(regs_[r] & ~bits::CTRL3_C_SW_RESET);
  }
  // Reading a sensor's outputs clears its data-available bit (and the latched INT1 level).
  auto& st = regs_[reg::STATUS_REG];
  if (r >= reg::OUT_TEMP_L && r < reg::OUTX_L_G) st = static_cast<uint8_t>(st & ~bits::STATUS_TDA);
  if (r >= reg::OUTX_L_G && r < reg::OUTX_L_A) {
    st = static_cast<uint8_t>(st & ~bits::STATUS_GDA);
    if ((regs_[reg::INT1_CTRL] & bits::INT1_DRDY_G) != 0) int1_level_ = false;
  }
  if (r >= reg::OUTX_L_A && r <= reg::OUTZ_H_A) {
    st = static_cast<uint8_t>(st & ~bits::STATUS_XLDA);
    if ((regs_[reg::INT1_CTRL] & bits::INT1_DRDY_XL) != 0) int1_level_ = false;
  }
  return v;
}

void SimLsm6dsox::on_reset() {
  int1_level_ = false;
  reset_reads_left_ = 0;
}

bool SimLsm6dsox::push_sample(int64_t t_ns, const Vec3& acc, const Vec3& gyr, double temp_c) {
  const uint8_t c1 = regs_[reg::CTRL1_XL], c2 = regs_[reg::CTRL2_G];
  const bool xl_on = (c1 & bits::ODR_MASK) != 0, g_on = (c2 & bits::ODR_MASK) != 0;
  if (!xl_on && !g_on) return false;
  uint8_t& st = regs_[reg::STATUS_REG];
  if (xl_on) {
    const double lsb = accel_mg_per_lsb(accel_fs_from_ctrl1(c1)) * 1e-3 * kGravity;
    for (int i = 0; i < 3; ++i)
      put16(regs_, static_cast<uint8_t>(reg::OUTX_L_A + 2 * i), to_counts(acc[i] / lsb));
    st |= bits::STATUS_XLDA;
  }
  if (g_on) {
    const double lsb = gyro_mdps_per_lsb(gyro_fs_from_ctrl2(c2)) * 1e-3 * kDegToRad;
    for (int i = 0; i < 3; ++i)
      put16(regs_, static_cast<uint8_t>(reg::OUTX_L_G + 2 * i), to_counts(gyr[i] / lsb));
    st |= bits::STATUS_GDA;
  }
  put16(regs_, reg::OUT_TEMP_L, to_counts((temp_c - kTempOffsetC) * kTempLsbPerC));
  st |= bits::STATUS_TDA;

  const uint8_t route = regs_[reg::INT1_CTRL];
  const bool drdy = ((route & bits::INT1_DRDY_G) != 0 && g_on) ||
                    ((route & bits::INT1_DRDY_XL) != 0 && xl_on);
  if (drdy && int1_ != nullptr) {
    const bool pulsed = (regs_[reg::COUNTER_BDR_REG1] & bits::COUNTER_BDR_REG1_DATAREADY_PULSED) != 0;
    // Latched mode: the pin rises once and stays high until the data is read, so an unread
    // sample means no further edge (the classic deadlock this simulation reproduces).
    if (pulsed || !int1_level_) int1_->pulse(t_ns);
    int1_level_ = !pulsed;
  }
  return true;
}

}  // namespace hips::drivers::imu::sim
