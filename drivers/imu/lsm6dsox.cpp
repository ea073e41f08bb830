#include "drivers/imu/lsm6dsox.hpp"

namespace hips::drivers::imu {
namespace {

using namespace lsm6dsox;

constexpr ChipIdentity kIdentity{
    "LSM6DSOX",         reg::WHO_AM_I, kWhoAmI, reg::CTRL3_C, bits::CTRL3_C_SW_RESET,
    50'000'000,  // reset: ST polls the bit with no stated bound; 50 ms is generous
    10'000'000,  // boot time after power-up (ST example BOOT_TIME 10 ms)
    bits::CTRL3_C_BOOT, 10'000'000};  // reboot of the trimming memory: the same 10 ms boot time

/// Words per sample set in the FIFO: timestamp, gyro, accel.
constexpr uint16_t kWordsPerSet = 3;

}  // namespace

uint16_t Lsm6dsox::fifo_watermark_words(const Lsm6dsoxConfig& cfg) {
  const uint16_t sets = cfg.fifo_watermark_samples == 0 ? 1 : cfg.fifo_watermark_samples;
  constexpr uint16_t kMaxSets = static_cast<uint16_t>(kFifoWords / 2 / kWordsPerSet);
  return static_cast<uint16_t>((sets > kMaxSets ? kMaxSets : sets) * kWordsPerSet);
}

ConfigTable Lsm6dsox::make_config(const Lsm6dsoxConfig& cfg) {
  ConfigTable t;
  // BDU first so the output registers never mix high and low bytes of two samples; IF_INC keeps
  // bursts incrementing (it is the chip's multi-byte rule, see AddressPolicy).
  t.add(reg::CTRL3_C, 0xFF, static_cast<uint8_t>(bits::CTRL3_C_BDU | bits::CTRL3_C_IF_INC));
  t.add(reg::CTRL9_XL, bits::CTRL9_XL_I3C_DISABLE, bits::CTRL9_XL_I3C_DISABLE);
  t.add(reg::INT1_CTRL, 0xFF, cfg.int1_watermark ? bits::INT1_FIFO_TH : uint8_t{0});
  t.add(reg::INT2_CTRL, 0xFF, 0x00);
  // DRDY_MASK: no data until the filters have settled after an ODR change.
  const uint8_t ctrl4 = static_cast<uint8_t>(bits::CTRL4_C_DRDY_MASK |
                                             (cfg.spi_only ? bits::CTRL4_C_I2C_DISABLE : 0));
  t.add(reg::CTRL4_C, static_cast<uint8_t>(bits::CTRL4_C_DRDY_MASK | bits::CTRL4_C_I2C_DISABLE),
        ctrl4);
  // High-performance mode on for both (the reset state; checked so a silent change is seen).
  t.add(reg::CTRL6_C, bits::CTRL6_C_XL_HM_MODE, 0x00);
  t.add(reg::CTRL7_G, bits::CTRL7_G_HM_MODE, 0x00);
  // FIFO: gyro and accel batched at the ODR, a timestamp word with every set, the temperature
  // now and then; continuous mode keeps the newest 416 words; the watermark drives INT1.
  t.add(reg::CTRL10_C, bits::CTRL10_C_TIMESTAMP_EN, bits::CTRL10_C_TIMESTAMP_EN);
  const uint16_t wtm = fifo_watermark_words(cfg);
  t.add(reg::FIFO_CTRL1, 0xFF, static_cast<uint8_t>(wtm & 0xFF));
  t.add(reg::FIFO_CTRL2, 0xFF, static_cast<uint8_t>((wtm >> 8) & bits::FIFO_CTRL2_WTM8));
  const auto bdr = static_cast<uint8_t>(cfg.odr);
  t.add(reg::FIFO_CTRL3, 0xFF, static_cast<uint8_t>((bdr << 4) | bdr));
  t.add(reg::FIFO_CTRL4, 0xFF,
        static_cast<uint8_t>(static_cast<uint8_t>(FifoMode::kContinuous) |
                             (static_cast<uint8_t>(cfg.temp_batch) << 4) |
                             (static_cast<uint8_t>(TsDecimation::k1) << 6)));
  // ODR last: the sensors start sampling only when fully configured.
  t.add(reg::CTRL1_XL, 0xFF, static_cast<uint8_t>(odr_bits(cfg.odr) | fs_xl_bits(cfg.accel_fs)));
  t.add(reg::CTRL2_G, 0xFF, static_cast<uint8_t>(odr_bits(cfg.odr) | fs_g_bits(cfg.gyro_fs)));
  return t;
}

Lsm6dsox::Lsm6dsox(hal::RegisterBus& bus, Timebase& tb, const Lsm6dsoxConfig& cfg)
    : ChipDriver(bus, tb, kIdentity, make_config(cfg)), cfg_(cfg) {}

namespace {
Vec3 scaled(const uint8_t* d, double scale) {
  return Vec3(le16(d) * scale, le16(d + 2) * scale, le16(d + 4) * scale);
}
}  // namespace

Vec3 Lsm6dsox::accel_si(const uint8_t* d, const Lsm6dsoxConfig& cfg) {
  return scaled(d, accel_mg_per_lsb(cfg.accel_fs) * 1e-3 * kGravity);
}

Vec3 Lsm6dsox::gyro_si(const uint8_t* d, const Lsm6dsoxConfig& cfg) {
  return scaled(d, gyro_mdps_per_lsb(cfg.gyro_fs) * 1e-3 * kDegToRad);
}

double Lsm6dsox::temp_c(const uint8_t* d) {
  return static_cast<double>(le16(d)) / kTempLsbPerC + kTempOffsetC;
}

Status Lsm6dsox::read_fifo_status(FifoStatus& out) {
  if (!running()) return Status::kNotReady;
  uint8_t b[2] = {};
  const Status s = read_data(reg::FIFO_STATUS1, b, 2);
  if (s != Status::kOk) return s;
  out.words = static_cast<uint16_t>(b[0] | ((b[1] & bits::FIFO_STATUS2_DIFF_MASK) << 8));
  out.watermark = (b[1] & bits::FIFO_STATUS2_WTM_IA) != 0;
  out.overrun = (b[1] & (bits::FIFO_STATUS2_OVR_IA | bits::FIFO_STATUS2_OVR_LATCHED)) != 0;
  if (out.words > kFifoWords) return Status::kBadValue;  // no such fill level: not the chip talking
  return Status::kOk;
}

Status Lsm6dsox::read_fifo(uint8_t* out, std::size_t words) {
  if (!running()) return Status::kNotReady;
  // Bursts wrap at FIFO_DATA_OUT_Z_H back to the tag register; keep each transfer modest.
  constexpr std::size_t kWordsPerTransfer = 64;
  for (std::size_t done = 0; done < words;) {
    const std::size_t n = words - done < kWordsPerTransfer ? words - done : kWordsPerTransfer;
    const Status s = read_data(reg::FIFO_DATA_OUT_TAG, out + done * kFifoWordLen, n * kFifoWordLen);
    if (s != Status::kOk) return s;
    done += n;
  }
  note_good_read();
  ++health_.samples;  // FIFO bursts read
  return Status::kOk;
}

Status Lsm6dsox::read_timestamp(uint32_t& ticks) {
  if (!running()) return Status::kNotReady;
  uint8_t b[4] = {};
  const Status s = read_data(reg::TIMESTAMP0, b, 4);
  if (s != Status::kOk) return s;
  ticks = le32(b);
  return Status::kOk;
}

Status Lsm6dsox::check_presence() {
  if (!running()) return Status::kNotReady;
  uint8_t who = 0;
  const Status s = read_data(reg::WHO_AM_I, &who, 1);
  if (s != Status::kOk) return s;
  if (who != kWhoAmI) {
    ++health_.whoami_mismatches;
    health_.last_bad_reg = reg::WHO_AM_I;
    health_.last_bad_value = who;
    request_reset();
    return Status::kNotFound;
  }
  return Status::kOk;
}

Status Lsm6dsox::quiesce() {
  // A reset (or reboot) samples INT1 to choose I3C: with the pin high the chip would answer
  // only I3C until power-off. So first nothing may drive INT1: no routing, no sensor running,
  // the FIFO in bypass (which also empties it), the outputs read (which lowers a latched DRDY).
  const RegSetting quiet[] = {
      {reg::CTRL3_C, 0xFF, static_cast<uint8_t>(bits::CTRL3_C_BDU | bits::CTRL3_C_IF_INC)},
      {reg::INT1_CTRL, 0xFF, 0x00},
      {reg::INT2_CTRL, 0xFF, 0x00},
      {reg::CTRL1_XL, 0xFF, 0x00},
      {reg::CTRL2_G, 0xFF, 0x00},
      {reg::FIFO_CTRL4, 0xFF, 0x00}};
  for (const RegSetting& q : quiet) {
    const Status s = write_setting(bus_, q);
    if (s != Status::kOk) return s;
  }
  return drain();
}

Status Lsm6dsox::drain() {
  std::array<uint8_t, 1 + kBurstLen> b{};
  Status s = bus_.read(reg::STATUS_REG, b.data(), 1);
  if (s != Status::kOk) return s;
  return bus_.read(reg::OUT_TEMP_L, b.data() + 1, kBurstLen);
}

}  // namespace hips::drivers::imu
