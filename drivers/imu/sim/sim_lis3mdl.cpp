#include "drivers/imu/sim/sim_lis3mdl.hpp"

namespace hips::drivers::imu::sim {
namespace {

using namespace lis3mdl;

std::array<uint8_t, 256> reset_values() {
  std::array<uint8_t, 256> r{};
  r[reg::WHO_AM_I] = kWhoAmI;
  r[reg::CTRL_REG1] = kCtrlReg1Reset;
  r[reg::CTRL_REG3] = kCtrlReg3Reset;
  r[reg::INT_CFG] = kIntCfgReset;
  return r;
}

std::array<uint8_t, 256> writable() {
  std::array<uint8_t, 256> w{};
  for (uint8_t r = 0x05; r <= 0x0A; ++r) w[r] = 0xFF;  // OFFSET_X_REG_L_M .. OFFSET_Z_REG_H_M
  for (uint8_t r = reg::CTRL_REG1; r <= reg::CTRL_REG5; ++r) w[r] = 0xFF;
  w[reg::INT_CFG] = 0xFF;
  w[0x32] = 0xFF;  // INT_THS_L
  w[0x33] = 0x7F;  // INT_THS_H (bit7 reads 0)
  return w;
}

}  // namespace

SimLis3mdl::SimLis3mdl() : SimRegisterChip(reset_values(), writable()) {}

void SimLis3mdl::decode(hal::BusKind kind, uint8_t addr, uint8_t& r, bool& autoinc,
                        bool& spi_read) const {
  if (kind == hal::BusKind::kSpi) {
    spi_read = (addr & 0x80) != 0;
    autoinc = (addr & 0x40) != 0;  // MS bit
    r = static_cast<uint8_t>(addr & 0x3F);
  } else {
    autoinc = (addr & 0x80) != 0;  // sub-address MSB
    r = static_cast<uint8_t>(addr & 0x7F);
  }
}

void SimLis3mdl::on_write(uint8_t r, uint8_t value) {
  if (r == reg::CTRL_REG2 && (value & bits::CTRL_REG2_SOFT_RST) != 0) {
    reset_to_defaults();
    reset_reads_left_ = reset_busy_reads_;
    if (reset_reads_left_ != 0) regs_[reg::CTRL_REG2] |= bits::CTRL_REG2_SOFT_RST;
    return;
  }
  SimRegisterChip::on_write(r, value);
}

uint8_t SimLis3mdl::on_read(uint8_t r) {
  const uint8_t v = regs_[r];
  if (r == reg::CTRL_REG2 && (v & bits::CTRL_REG2_SOFT_RST) != 0 && reset_reads_left_ > 0) {
    if (--reset_reads_left_ == 0)
      regs_[r] = static_cast<uint8_t>(regs_[r] & ~bits::CTRL_REG2_SOFT_RST);
  }
  // Simplification: reading any output byte consumes the sample (status bits cleared); the
  // driver always reads all six in one burst.
  if (r >= reg::OUT_X_L && r <= reg::OUT_Z_H) {
    regs_[reg::STATUS_REG] = 0;
    drdy_high_ = false;
  }
  return v;
}

bool SimLis3mdl::push_sample(const Vec3& mag_ut, double temp_c, int64_t t_ns) {
  if (deaf() || (regs_[reg::CTRL_REG3] & bits::CTRL_REG3_MD_MASK) != 0)
    return false;  // not continuous
  if ((regs_[reg::CTRL_REG1] & bits::CTRL_REG1_TEMP_EN) != 0) {
    const auto u = static_cast<uint16_t>(to_counts((temp_c - kTempOffsetC) * kTempLsbPerC));
    regs_[reg::TEMP_OUT_L] = static_cast<uint8_t>(u & 0xFF);
    regs_[reg::TEMP_OUT_L + 1] = static_cast<uint8_t>(u >> 8);
  }
  const double lsb_per_ut = lsb_per_gauss(fs_from_ctrl2(regs_[reg::CTRL_REG2])) / kUtPerGauss;
  for (int i = 0; i < 3; ++i) {
    const auto u = static_cast<uint16_t>(to_counts(mag_ut[i] * lsb_per_ut));
    regs_[static_cast<uint8_t>(reg::OUT_X_L + 2 * i)] = static_cast<uint8_t>(u & 0xFF);
    regs_[static_cast<uint8_t>(reg::OUT_X_L + 2 * i + 1)] = static_cast<uint8_t>(u >> 8);
  }
  uint8_t& st = regs_[reg::STATUS_REG];
  const bool unread = (st & bits::STATUS_ZYXDA) != 0;
  st = static_cast<uint8_t>(0x0F | (unread ? 0xF0 : 0x00));
  if (!drdy_high_ && drdy_ != nullptr) drdy_->pulse(t_ns);
  drdy_high_ = true;
  return true;
}

}  // namespace hips::drivers::imu::sim
