#include "drivers/imu/sim/sim_lsm6dsox.hpp"

#include <cmath>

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
  for (uint8_t r :
       {reg::FUNC_CFG_ACCESS, uint8_t{0x02}, reg::FIFO_CTRL1, reg::FIFO_CTRL2, reg::FIFO_CTRL3,
        reg::FIFO_CTRL4, reg::COUNTER_BDR_REG1, uint8_t{0x0C}, reg::INT1_CTRL, reg::INT2_CTRL})
    w[r] = 0xFF;
  for (uint8_t r = reg::CTRL1_XL; r <= reg::CTRL10_C; ++r) w[r] = 0xFF;
  return w;
}

void put16(uint8_t* p, int16_t v) {
  const auto u = static_cast<uint16_t>(v);
  p[0] = static_cast<uint8_t>(u & 0xFF);
  p[1] = static_cast<uint8_t>(u >> 8);
}

/// Batching period of ODR_T_BATCH codes 1..3 (1.6, 12.5, 52 Hz), ns.
constexpr int64_t kTempBatchPeriodNs[4] = {0, 625'000'000, 80'000'000, 19'230'769};
/// DEC_TS_BATCH: one timestamp word every 1, 8 or 32 batch events.
constexpr uint32_t kTsDecimation[4] = {0, 1, 8, 32};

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

uint8_t SimLsm6dsox::next_register(uint8_t r) const {
  // The FIFO output port wraps so that one burst reads word after word.
  return r == reg::FIFO_DATA_OUT_Z_H ? reg::FIFO_DATA_OUT_TAG : static_cast<uint8_t>(r + 1);
}

uint32_t SimLsm6dsox::timestamp_at(int64_t t_ns) const {
  if (!ts_running_) return ts_base_;
  const double chip_ns = static_cast<double>(t_ns - ts_origin_ns_) * (1.0 + osc_ppm_ * 1e-6);
  const auto ticks =
      static_cast<int64_t>(std::floor(chip_ns / static_cast<double>(kTimestampLsbNs)));
  return static_cast<uint32_t>(static_cast<uint64_t>(ts_base_) + static_cast<uint64_t>(ticks));
}

void SimLsm6dsox::write_ctrl3(uint8_t value) {
  const bool reset = (value & bits::CTRL3_C_SW_RESET) != 0;
  const bool boot = (value & bits::CTRL3_C_BOOT) != 0;
  if ((reset || boot) && int1_high_) {
    // INT1 selects I3C when sampled high at reset/boot: from now on only I3C talks to the chip.
    // Over SPI the data-out pad is no longer driven; the board's pull-down reads as zeros.
    i3c_only_ = true;
    go_deaf_until_power_cycle(0x00);
    return;
  }
  if (reset) {
    // Software reset: every register back to default; the bit reads 1 for a while, then clears.
    reset_to_defaults();
    reset_reads_left_ = reset_busy_reads_;
    if (reset_reads_left_ != 0) regs_[reg::CTRL3_C] |= bits::CTRL3_C_SW_RESET;
    return;
  }
  SimRegisterChip::on_write(reg::CTRL3_C, static_cast<uint8_t>(value & ~bits::CTRL3_C_BOOT));
  if (boot) {
    // Reboot of the trimming memory: user registers keep their values; BOOT reads 1 meanwhile.
    boot_reads_left_ = reset_busy_reads_;
    if (boot_reads_left_ != 0) regs_[reg::CTRL3_C] |= bits::CTRL3_C_BOOT;
  }
}

void SimLsm6dsox::write_ctrl10(uint8_t value) {
  const bool on = (value & bits::CTRL10_C_TIMESTAMP_EN) != 0;
  const int64_t t = now();
  if (on && !ts_running_) ts_origin_ns_ = t;
  if (!on && ts_running_) ts_base_ = timestamp_at(t);
  ts_running_ = on;
  SimRegisterChip::on_write(reg::CTRL10_C, value);
}

void SimLsm6dsox::on_write(uint8_t r, uint8_t value) {
  if (r == reg::CTRL3_C) {
    write_ctrl3(value);
  } else if (r == reg::CTRL10_C) {
    write_ctrl10(value);
  } else if (r == reg::TIMESTAMP2) {
    if (value == 0xAA) {  // the documented counter reset
      ts_base_ = 0;
      ts_origin_ns_ = now();
    }
  } else {
    SimRegisterChip::on_write(r, value);
    if (r == reg::FIFO_CTRL4 && !fifo_mode_batches()) fifo_clear();  // bypass empties the FIFO
  }
  update_int1(now());
}

uint8_t SimLsm6dsox::fifo_status2() {
  const auto wtm = static_cast<std::size_t>(
      regs_[reg::FIFO_CTRL1] | ((regs_[reg::FIFO_CTRL2] & bits::FIFO_CTRL2_WTM8) << 8));
  uint8_t v = static_cast<uint8_t>((fifo_n_ >> 8) & bits::FIFO_STATUS2_DIFF_MASK);
  if (ovr_latched_) v |= bits::FIFO_STATUS2_OVR_LATCHED;
  if (fifo_n_ == kFifoWords) v |= bits::FIFO_STATUS2_FULL_IA;
  if (ovr_ia_) v |= bits::FIFO_STATUS2_OVR_IA;
  if (wtm > 0 && fifo_n_ >= wtm) v |= bits::FIFO_STATUS2_WTM_IA;
  return v;
}

uint8_t SimLsm6dsox::read_fifo_port(uint8_t r) {
  if (fifo_n_ == 0) return 0x00;  // empty: tag 0 is no sensor
  const Word& w = fifo_[fifo_head_];
  const uint8_t v = w[static_cast<std::size_t>(r - reg::FIFO_DATA_OUT_TAG)];
  if (r == reg::FIFO_DATA_OUT_Z_H) {
    fifo_head_ = (fifo_head_ + 1) % kFifoWords;
    --fifo_n_;
    ovr_ia_ = false;
    update_int1(now());
  }
  return v;
}

uint8_t SimLsm6dsox::on_read(uint8_t r) {
  if (r >= reg::FIFO_DATA_OUT_TAG && r <= reg::FIFO_DATA_OUT_Z_H) return read_fifo_port(r);
  if (r == reg::FIFO_STATUS1) return static_cast<uint8_t>(fifo_n_ & 0xFF);
  if (r == reg::FIFO_STATUS2) {
    const uint8_t v = fifo_status2();
    ovr_latched_ = false;
    return v;
  }
  if (r >= reg::TIMESTAMP0 && r <= reg::TIMESTAMP0 + 3) {
    const uint32_t ts = timestamp_at(now());
    return static_cast<uint8_t>(ts >> (8 * (r - reg::TIMESTAMP0)));
  }
  const uint8_t v = regs_[r];
  if (r == reg::CTRL3_C) {
    if ((v & bits::CTRL3_C_SW_RESET) != 0 && reset_reads_left_ > 0 && --reset_reads_left_ == 0)
      regs_[r] = static_cast<uint8_t>(regs_[r] & ~bits::CTRL3_C_SW_RESET);
    if ((v & bits::CTRL3_C_BOOT) != 0 && boot_reads_left_ > 0 && --boot_reads_left_ == 0)
      regs_[r] = static_cast<uint8_t>(regs_[r] & ~bits::CTRL3_C_BOOT);
  }
  // Reading a sensor's outputs clears its data-available bit (and the latched DRDY level).
  auto& st = regs_[reg::STATUS_REG];
  if (r >= reg::OUT_TEMP_L && r < reg::OUTX_L_G) st = static_cast<uint8_t>(st & ~bits::STATUS_TDA);
  if (r >= reg::OUTX_L_G && r < reg::OUTX_L_A) {
    st = static_cast<uint8_t>(st & ~bits::STATUS_GDA);
    if ((regs_[reg::INT1_CTRL] & bits::INT1_DRDY_G) != 0) drdy_latched_high_ = false;
  }
  if (r >= reg::OUTX_L_A && r <= reg::OUTZ_H_A) {
    st = static_cast<uint8_t>(st & ~bits::STATUS_XLDA);
    if ((regs_[reg::INT1_CTRL] & bits::INT1_DRDY_XL) != 0) drdy_latched_high_ = false;
  }
  update_int1(now());
  return v;
}

void SimLsm6dsox::on_reset() {
  if (!deaf()) i3c_only_ = false;  // only a power cycle leaves I3C-only mode
  drdy_latched_high_ = false;
  int1_high_ = false;
  reset_reads_left_ = 0;
  boot_reads_left_ = 0;
  fifo_clear();
  ts_running_ = false;
  ts_base_ = 0;
}

void SimLsm6dsox::fifo_clear() {
  fifo_head_ = fifo_n_ = 0;
  ovr_ia_ = false;
  slot_ = 0;
  odr_samples_ = 0;
  last_temp_batch_ns_ = INT64_MIN;
}

bool SimLsm6dsox::fifo_mode_batches() const {
  const auto mode = static_cast<FifoMode>(regs_[reg::FIFO_CTRL4] & bits::FIFO_MODE_MASK);
  // No trigger events are simulated: the event-driven modes stay in their first mode.
  return mode == FifoMode::kFifo || mode == FifoMode::kContinuous ||
         mode == FifoMode::kContinuousToFifo;
}

void SimLsm6dsox::fifo_push(uint8_t tag, const uint8_t* data6) {
  if (fifo_n_ == kFifoWords) {
    ++fifo_lost_;
    ovr_latched_ = ovr_ia_ = true;
    const auto mode = static_cast<FifoMode>(regs_[reg::FIFO_CTRL4] & bits::FIFO_MODE_MASK);
    if (mode == FifoMode::kFifo) return;         // FIFO mode stops when full
    fifo_head_ = (fifo_head_ + 1) % kFifoWords;  // continuous: the oldest word is overwritten
    --fifo_n_;
  }
  Word& w = fifo_[(fifo_head_ + fifo_n_) % kFifoWords];
  w[0] = static_cast<uint8_t>((static_cast<uint32_t>(tag) << 3) | ((slot_ & 0x3u) << 1));
  for (std::size_t i = 0; i < 6; ++i) w[i + 1] = data6[i];
  ++fifo_n_;
}

bool SimLsm6dsox::batch_this(uint8_t bdr_code, uint8_t odr_code) const {
  if (bdr_code == 0 || odr_code == 0) return false;
  if (bdr_code >= odr_code) return true;
  const uint32_t every = 1u << (odr_code - bdr_code);
  return odr_samples_ % every == 0;
}

void SimLsm6dsox::batch(int64_t t_ns, bool g_on, bool xl_on) {
  const uint8_t c3 = regs_[reg::FIFO_CTRL3], c4 = regs_[reg::FIFO_CTRL4];
  const auto odr_xl = static_cast<uint8_t>(regs_[reg::CTRL1_XL] >> 4);
  const auto odr_g = static_cast<uint8_t>(regs_[reg::CTRL2_G] >> 4);
  const bool g = g_on && batch_this(static_cast<uint8_t>(c3 >> 4), odr_g);
  const bool xl = xl_on && batch_this(static_cast<uint8_t>(c3 & 0x0F), odr_xl);
  ++odr_samples_;
  if (!g && !xl) return;
  const uint32_t dec = kTsDecimation[c4 >> 6];
  if (dec != 0 && ts_running_ && slot_ % dec == 0) {
    uint8_t d[6] = {};
    const uint32_t ts = timestamp_at(t_ns);
    for (int i = 0; i < 4; ++i) d[i] = static_cast<uint8_t>(ts >> (8 * i));
    fifo_push(tag::kTimestamp, d);
  }
  if (g) fifo_push(tag::kGyro, &regs_[reg::OUTX_L_G]);
  if (xl) fifo_push(tag::kAccel, &regs_[reg::OUTX_L_A]);
  const int64_t t_period = kTempBatchPeriodNs[(c4 >> 4) & 0x3];
  if (t_period > 0 &&
      (last_temp_batch_ns_ == INT64_MIN || t_ns - last_temp_batch_ns_ >= t_period)) {
    uint8_t d[6] = {regs_[reg::OUT_TEMP_L], regs_[reg::OUT_TEMP_L + 1], 0, 0, 0, 0};
    fifo_push(tag::kTemperature, d);
    last_temp_batch_ns_ = t_ns;
  }
  ++slot_;
}

void SimLsm6dsox::update_int1(int64_t t_ns) {
  const uint8_t route = regs_[reg::INT1_CTRL];
  const uint8_t fs2 = fifo_status2();
  const bool latched =
      (regs_[reg::COUNTER_BDR_REG1] & bits::COUNTER_BDR_REG1_DATAREADY_PULSED) == 0;
  const bool high =
      (latched && drdy_latched_high_ && (route & (bits::INT1_DRDY_G | bits::INT1_DRDY_XL)) != 0) ||
      ((route & bits::INT1_FIFO_TH) != 0 && (fs2 & bits::FIFO_STATUS2_WTM_IA) != 0) ||
      ((route & bits::INT1_FIFO_OVR) != 0 && (fs2 & bits::FIFO_STATUS2_OVR_IA) != 0) ||
      ((route & bits::INT1_FIFO_FULL) != 0 && (fs2 & bits::FIFO_STATUS2_FULL_IA) != 0);
  if (high && !int1_high_ && int1_ != nullptr) int1_->pulse(t_ns);
  int1_high_ = high;
}

bool SimLsm6dsox::push_sample(int64_t t_ns, const Vec3& acc, const Vec3& gyr, double temp_c) {
  const uint8_t c1 = regs_[reg::CTRL1_XL], c2 = regs_[reg::CTRL2_G];
  const bool xl_on = (c1 & bits::ODR_MASK) != 0, g_on = (c2 & bits::ODR_MASK) != 0;
  if (deaf() || (!xl_on && !g_on)) return false;
  uint8_t& st = regs_[reg::STATUS_REG];
  if (xl_on) {
    const double lsb = accel_mg_per_lsb(accel_fs_from_ctrl1(c1)) * 1e-3 * kGravity;
    for (int i = 0; i < 3; ++i)
      put16(&regs_[static_cast<uint8_t>(reg::OUTX_L_A + 2 * i)], to_counts(acc[i] / lsb));
    st |= bits::STATUS_XLDA;
  }
  if (g_on) {
    const double lsb = gyro_mdps_per_lsb(gyro_fs_from_ctrl2(c2)) * 1e-3 * kDegToRad;
    for (int i = 0; i < 3; ++i)
      put16(&regs_[static_cast<uint8_t>(reg::OUTX_L_G + 2 * i)], to_counts(gyr[i] / lsb));
    st |= bits::STATUS_GDA;
  }
  put16(&regs_[reg::OUT_TEMP_L], to_counts((temp_c - kTempOffsetC) * kTempLsbPerC));
  st |= bits::STATUS_TDA;
  if (fifo_mode_batches()) batch(t_ns, g_on, xl_on);

  const uint8_t route = regs_[reg::INT1_CTRL];
  const bool drdy =
      ((route & bits::INT1_DRDY_G) != 0 && g_on) || ((route & bits::INT1_DRDY_XL) != 0 && xl_on);
  const bool pulsed = (regs_[reg::COUNTER_BDR_REG1] & bits::COUNTER_BDR_REG1_DATAREADY_PULSED) != 0;
  // Latched mode: the pin rises once and stays high until the data is read, so an unread
  // sample means no further edge (the classic deadlock this simulation reproduces).
  if (drdy && !pulsed) drdy_latched_high_ = true;
  update_int1(t_ns);
  if (drdy && pulsed && !int1_high_ && int1_ != nullptr)
    int1_->pulse(t_ns);  // a pulse on a low pin
  return true;
}

}  // namespace hips::drivers::imu::sim
