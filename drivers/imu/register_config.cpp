#include "drivers/imu/register_config.hpp"

namespace hips::drivers::imu {

Status write_setting(hal::RegisterBus& bus, const RegSetting& s) {
  uint8_t v = s.value;
  if (s.mask != 0xFF) {
    uint8_t cur = 0;
    const Status r = bus.read(s.reg, &cur, 1);
    if (r != Status::kOk) return r;
    v = static_cast<uint8_t>((cur & static_cast<uint8_t>(~s.mask)) | (s.value & s.mask));
  }
  return bus.write(s.reg, &v, 1);
}

Status verify_setting(hal::RegisterBus& bus, const RegSetting& s, uint8_t* got) {
  uint8_t v = 0;
  const Status r = bus.read(s.reg, &v, 1);
  if (r != Status::kOk) return r;
  if (got != nullptr) *got = v;
  return (v & s.mask) == (s.value & s.mask) ? Status::kOk : Status::kBadValue;
}

Status apply_config(hal::RegisterBus& bus, const RegSetting* table, std::size_t n,
                    DriverHealth& health) {
  for (std::size_t i = 0; i < n; ++i) {
    const Status s = write_setting(bus, table[i]);
    if (s != Status::kOk) {
      ++health.bus_errors;
      return s;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    uint8_t got = 0;
    const Status s = verify_setting(bus, table[i], &got);
    if (s == Status::kBadValue) {
      ++health.readback_mismatches;
      health.last_bad_reg = table[i].reg;
      health.last_bad_value = got;
      return s;
    }
    if (s != Status::kOk) {
      ++health.bus_errors;
      return s;
    }
  }
  return Status::kOk;
}

}  // namespace hips::drivers::imu
