#include "drivers/imu/lsm6dsox.hpp"

namespace hips::drivers::imu {
namespace {

using namespace lsm6dsox;

constexpr ChipIdentity kIdentity{
    "LSM6DSOX",   reg::WHO_AM_I, kWhoAmI, reg::CTRL3_C, bits::CTRL3_C_SW_RESET,
    50'000'000,   // reset: ST polls the bit with no stated bound; 50 ms is generous
    10'000'000};  // boot time after power-up (ST example BOOT_TIME 10 ms)

}  // namespace

ConfigTable Lsm6dsox::make_config(const Lsm6dsoxConfig& cfg) {
  ConfigTable t;
  // BDU first so the output registers never mix high and low bytes of two samples; IF_INC keeps
  // bursts incrementing (it is the chip's multi-byte rule, see AddressPolicy).
  t.add(reg::CTRL3_C, 0xFF, static_cast<uint8_t>(bits::CTRL3_C_BDU | bits::CTRL3_C_IF_INC));
  t.add(reg::CTRL9_XL, bits::CTRL9_XL_I3C_DISABLE, bits::CTRL9_XL_I3C_DISABLE);
  // Pulsed DRDY: in latched mode a single missed read leaves the pin high and no edge ever comes
  // again (the edge-waiting loop would stall).
  t.add(reg::COUNTER_BDR_REG1, bits::COUNTER_BDR_REG1_DATAREADY_PULSED,
            bits::COUNTER_BDR_REG1_DATAREADY_PULSED);
  t.add(reg::INT1_CTRL, 0xFF, cfg.drdy_on_int1 ? bits::INT1_DRDY_G : uint8_t{0});
  t.add(reg::INT2_CTRL, 0xFF, 0x00);
  // DRDY_MASK: no data-ready until the filters have settled after an ODR change.
  const uint8_t ctrl4 = static_cast<uint8_t>(bits::CTRL4_C_DRDY_MASK |
                                             (cfg.spi_only ? bits::CTRL4_C_I2C_DISABLE : 0));
  t.add(reg::CTRL4_C, static_cast<uint8_t>(bits::CTRL4_C_DRDY_MASK | bits::CTRL4_C_I2C_DISABLE),
            ctrl4);
  // High-performance mode on for both (the reset state; checked so a silent change is seen).
  t.add(reg::CTRL6_C, bits::CTRL6_C_XL_HM_MODE, 0x00);
  t.add(reg::CTRL7_G, bits::CTRL7_G_HM_MODE, 0x00);
  // ODR last: the sensors start sampling only when fully configured.
  t.add(reg::CTRL1_XL, 0xFF, static_cast<uint8_t>(odr_bits(cfg.odr) | fs_xl_bits(cfg.accel_fs)));
  t.add(reg::CTRL2_G, 0xFF, static_cast<uint8_t>(odr_bits(cfg.odr) | fs_g_bits(cfg.gyro_fs)));
  return t;
}

Lsm6dsox::Lsm6dsox(hal::RegisterBus& bus, Timebase& tb, const Lsm6dsoxConfig& cfg)
    : ChipDriver(bus, tb, kIdentity, make_config(cfg)), cfg_(cfg) {}

void Lsm6dsox::decode(const uint8_t* b, const Lsm6dsoxConfig& cfg, Lsm6dsoxSample& out) {
  out.raw_temp = le16(b);
  for (std::size_t i = 0; i < 3; ++i) {
    out.raw_gyr[i] = le16(b + 2 + 2 * i);
    out.raw_acc[i] = le16(b + 8 + 2 * i);
  }
  const double acc_scale = accel_mg_per_lsb(cfg.accel_fs) * 1e-3 * kGravity;
  const double gyr_scale = gyro_mdps_per_lsb(cfg.gyro_fs) * 1e-3 * kDegToRad;
  for (Eigen::Index i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    out.acc_mps2[i] = static_cast<double>(out.raw_acc[k]) * acc_scale;
    out.gyr_rads[i] = static_cast<double>(out.raw_gyr[k]) * gyr_scale;
  }
  out.temp_c = static_cast<double>(out.raw_temp) / kTempLsbPerC + kTempOffsetC;
}

Status Lsm6dsox::read(Lsm6dsoxSample& out) {
  if (!running()) return Status::kNotReady;
  std::array<uint8_t, kBurstLen> b{};
  const Status s = read_data(reg::OUT_TEMP_L, b.data(), b.size());
  if (s != Status::kOk) return s;
  note_good_read();
  ++health_.samples;
  decode(b.data(), cfg_, out);
  return Status::kOk;
}

Status Lsm6dsox::read_status(uint8_t& status) {
  if (!running()) return Status::kNotReady;
  const Status s = read_data(reg::STATUS_REG, &status, 1);
  if (s == Status::kOk) note_good_read();
  return s;
}

Status Lsm6dsox::drain() {
  std::array<uint8_t, 1 + kBurstLen> b{};
  Status s = bus_.read(reg::STATUS_REG, b.data(), 1);
  if (s != Status::kOk) return s;
  return bus_.read(reg::OUT_TEMP_L, b.data() + 1, kBurstLen);
}

}  // namespace hips::drivers::imu
