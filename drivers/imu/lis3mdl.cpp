#include "drivers/imu/lis3mdl.hpp"

namespace hips::drivers::imu {
namespace {

using namespace lis3mdl;

constexpr ChipIdentity kIdentity{
    "LIS3MDL",  reg::WHO_AM_I, kWhoAmI, reg::CTRL_REG2, bits::CTRL_REG2_SOFT_RST,
    50'000'000,   // the datasheet gives no bound for SOFT_RST; 50 ms like the LSM6DSOX
    10'000'000};  // boot time after power-up (datasheet: verify; LSM6DSOX's 10 ms reused)

}  // namespace

ConfigTable Lis3mdl::make_config(const Lis3mdlConfig& cfg) {
  ConfigTable t;
  const auto om = static_cast<uint8_t>(cfg.mode);
  // Order of the ST example: mode/ODR, Z mode, scale, BDU, then continuous mode (which starts
  // the conversions once everything else is set).
  t.add(reg::CTRL_REG1, 0xFF,
        static_cast<uint8_t>((cfg.temperature ? bits::CTRL_REG1_TEMP_EN : 0) | (om << 5) |
                             (static_cast<uint8_t>(cfg.odr) << 2)));
  t.add(reg::CTRL_REG4, 0xFF, static_cast<uint8_t>(om << 2));  // BLE = 0: little-endian
  t.add(reg::CTRL_REG2, 0xFF, static_cast<uint8_t>(static_cast<uint8_t>(cfg.fs) << 5));
  t.add(reg::CTRL_REG5, 0xFF, bits::CTRL_REG5_BDU);
  t.add(reg::CTRL_REG3, 0xFF, 0x00);  // continuous conversion, 4-wire SPI, LP off
  return t;
}

Lis3mdl::Lis3mdl(hal::RegisterBus& bus, Timebase& tb, const Lis3mdlConfig& cfg)
    : ChipDriver(bus, tb, kIdentity, make_config(cfg)), cfg_(cfg) {}

void Lis3mdl::decode(const uint8_t* b, const Lis3mdlConfig& cfg, Lis3mdlSample& out) {
  out.status = b[0];
  out.overrun = (b[0] & bits::STATUS_ZYXOR) != 0;
  const double scale = kUtPerGauss / lsb_per_gauss(cfg.fs);
  for (std::size_t i = 0; i < 3; ++i) {
    out.raw[i] = le16(b + 1 + 2 * i);
    out.mag_ut[static_cast<Eigen::Index>(i)] = static_cast<double>(out.raw[i]) * scale;
  }
  out.temp_c = static_cast<double>(le16(b + 7)) / kTempLsbPerC + kTempOffsetC;
}

int64_t Lis3mdl::period_ns() const {
  return static_cast<int64_t>(1e9 / odr_hz_of_code(static_cast<uint8_t>(cfg_.odr)));
}

Status Lis3mdl::read(Lis3mdlSample& out, bool& fresh) {
  fresh = false;
  if (!running()) return Status::kNotReady;
  std::array<uint8_t, kBurstLen> b{};
  const Status s = read_data(reg::STATUS_REG, b.data(), b.size());
  if (s != Status::kOk) return s;
  note_good_read();
  decode(b.data(), cfg_, out);
  fresh = (out.status & bits::STATUS_ZYXDA) != 0;
  if (fresh) {
    ++health_.samples;
  } else {
    ++health_.not_ready;
  }
  return Status::kOk;
}

Status Lis3mdl::drain() {
  std::array<uint8_t, kBurstLen> b{};
  return bus_.read(reg::STATUS_REG, b.data(), b.size());
}

}  // namespace hips::drivers::imu
