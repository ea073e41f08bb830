#include "firmware/device/device_config.hpp"

#include <cmath>
#include <cstdio>
#include <utility>

#include "drivers/imu/imu_unit.hpp"
#include "firmware/device/pose_stream.hpp"

namespace hips::device {
namespace {

bool valid_unit_id(const std::string& s) {
  if (s.empty() || s.size() > 16) return false;
  for (char c : s)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
          c == '-'))
      return false;
  return true;
}

std::string gpio_chip_key(const std::string& name) {
  std::string s = name.rfind("/dev/", 0) == 0 ? name.substr(5) : name;
  const bool number = !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
  return number ? "gpiochip" + s : s;
}

/// The checks that involve more than one key. False with *err naming file, line and key.
bool check_wiring(const std::string& path, const KeyLines& at, DeviceConfig& cfg,
                  std::string* err) {
  auto fail = [&](long line, const std::string& why) {
    if (err) *err = path + ":" + std::to_string(line) + ": " + why;
    return false;
  };
  if (cfg.imu_bus == "spi" && cfg.mag_enabled && cfg.mag_device.empty())
    // One chip select per chip: the IMU's spidev node would talk to the IMU.
    return fail(at.bus,
                "mag.device: required when imu.bus = \"spi\" (the LIS3MDL's own chip "
                "select, e.g. /dev/spidev0.1), or set mag.enabled = false");
  if (cfg.mag_drdy_line >= 0 && cfg.mag_drdy_chip.empty())
    return fail(at.mag_drdy_line,
                "mag.drdy_line: needs mag.drdy_chip (the GPIO chip the LIS3MDL's "
                "DRDY is wired to, e.g. \"gpiochip0\")");
  if (!cfg.mag_drdy_chip.empty() && cfg.mag_drdy_line < 0)
    return fail(at.mag_drdy_chip,
                "mag.drdy_chip: needs mag.drdy_line (the GPIO line offset of the "
                "LIS3MDL's DRDY)");
  if (cfg.mag_drdy_line >= 0 && cfg.drdy_line >= 0 && cfg.mag_drdy_line == cfg.drdy_line &&
      same_gpio_chip(cfg.mag_drdy_chip, cfg.drdy_chip))
    return fail(at.mag_drdy_line, "mag.drdy_line: line " + std::to_string(cfg.mag_drdy_line) +
                                      " of " + cfg.mag_drdy_chip +
                                      " is the IMU's interrupt (imu.drdy_line): "
                                      "the LIS3MDL's DRDY needs its own line");
  const int most = drivers::imu::max_fifo_watermark(cfg.imu_odr_hz);
  if (cfg.imu_fifo_watermark > most) {
    char why[200];
    std::snprintf(why, sizeof why,
                  "imu.fifo_watermark: %d sets at %g Hz leave less than 100 ms of the FIFO for a "
                  "stalled process (at most %d at this odr_hz)",
                  cfg.imu_fifo_watermark, cfg.imu_odr_hz, most);
    return fail(at.fifo_watermark, why);
  }
  return true;
}

}  // namespace

bool same_gpio_chip(const std::string& a, const std::string& b) {
  return gpio_chip_key(a) == gpio_chip_key(b);
}

int imu_fifo_watermark(const DeviceConfig& cfg) {
  if (cfg.imu_fifo_watermark > 0) return cfg.imu_fifo_watermark;
  drivers::imu::WatermarkBudget b;
  b.odr_hz = cfg.imu_odr_hz;
  // I2C taken at 400 kHz (9 clocks a byte), as docs/device.md has the Pi set up; SPI 8 clocks.
  b.byte_ns =
      cfg.imu_bus == "spi" ? (8'000'000'000LL + cfg.imu_spi_hz - 1) / cfg.imu_spi_hz : 22'500;
  return drivers::imu::fifo_watermark_for(b);
}

bool lsm6dsox_odr_from_hz(double hz, int* code) {
  static constexpr double kRates[] = {12.5, 26, 52, 104, 208, 417, 833};
  for (int i = 0; i < 7; ++i)
    if (std::fabs(hz - kRates[i]) < 0.5) {
      *code = i + 1;
      return true;
    }
  return false;
}

namespace {

using app::ConfigValue;
using app::KeySpec;
using app::SectionSpec;

/// The refusal of every device key whose value is of the wrong type or outside its range.
constexpr const char* kBadValue = "bad value (see docs/device.md for the type and range)";

KeySpec number(const char* name, double lo, double hi, double& to) {
  return app::number_key(name, {lo, hi}, to, kBadValue);
}
KeySpec integer(const char* name, double lo, double hi, int& to) {
  return app::integer_key(name, {lo, hi}, to, kBadValue);
}
KeySpec flag(const char* name, bool& to) { return app::bool_key(name, to, kBadValue); }
KeySpec text(const char* name, std::string& to, bool non_empty = false) {
  return app::text_key(name, to, kBadValue, non_empty);
}
/// A size in MiB, stored in bytes.
KeySpec mebibytes(const char* name, double lo, double hi, int64_t& to) {
  return {name,
          app::ValueKind::kNumber,
          {lo, hi},
          kBadValue,
          [&to](const ConfigValue& v, std::string*) {
            to = static_cast<int64_t>(v.number * 1048576.0);
            return true;
          }};
}
/// Records the line of a key the wiring checks refer to, then stores it through `inner`.
KeySpec at_line(KeySpec inner, long& line) {
  auto store = std::move(inner.store);
  inner.store = [store, &line](const ConfigValue& v, std::string* why) {
    line = v.line;
    return store(v, why);
  };
  return inner;
}

SectionSpec device_section(DeviceConfig& c) {
  KeySpec unit_id = text("unit_id", c.unit_id);
  unit_id.expected = "expected 1 to 16 characters of A-Z a-z 0-9 _ -";
  unit_id.store = [&c](const ConfigValue& v, std::string*) {
    c.unit_id = v.text;
    return valid_unit_id(c.unit_id);
  };
  return {"device",
          {unit_id, app::path_key("log_dir", c.log_dir, kBadValue, true),
           app::path_key("state_file", c.state_file, kBadValue, true),
           number("state_period_s", 0.1, 3600, c.state_period_s), flag("resume", c.resume),
           number("walk_speed_mps", 0.0, 10.0, c.walk_speed_mps),
           number("max_downtime_s", 0.0, 1e7, c.max_downtime_s), flag("realtime", c.realtime),
           integer("rt_priority", 1, 99, c.rt_priority),
           number("health_period_s", 0.1, 3600, c.health_period_s),
           number("watchdog_imu_timeout_s", 0.0, 3600, c.watchdog_imu_timeout_s),
           mebibytes("log_max_file_mb", 1, 1e6, c.log_policy.max_file_bytes),
           number("log_retention_days", 0, 36500, c.log_policy.retention_days),
           mebibytes("log_min_free_mb", 0, 1e7, c.log_policy.min_free_bytes)}};
}

SectionSpec imu_section(DeviceConfig& c, KeyLines& at) {
  KeySpec bus = text("bus", c.imu_bus);
  bus.expected = "expected \"i2c\" or \"spi\"";
  bus.store = [&c](const ConfigValue& v, std::string*) {
    c.imu_bus = v.text;
    return c.imu_bus == "i2c" || c.imu_bus == "spi";
  };
  KeySpec odr = number("odr_hz", 1, 1000, c.imu_odr_hz);
  odr.expected = "expected one of 12.5, 26, 52, 104, 208, 417, 833";
  odr.store = [&c](const ConfigValue& v, std::string*) {
    int code = 0;
    c.imu_odr_hz = v.number;
    return lsm6dsox_odr_from_hz(c.imu_odr_hz, &code);
  };
  const int cap = drivers::imu::max_fifo_watermark(0.0, 0);
  KeySpec watermark = integer("fifo_watermark", 1, cap, c.imu_fifo_watermark);
  watermark.expected =
      "expected an integer number of sample sets, 1 to " + std::to_string(cap) + " (half the FIFO)";
  return {"imu",
          {at_line(bus, at.bus), odr, at_line(watermark, at.fifo_watermark),
           text("device", c.imu_device, true), integer("address", 0x08, 0x77, c.imu_address),
           integer("spi_hz", 10'000, 10'000'000, c.imu_spi_hz),
           text("drdy_chip", c.drdy_chip, true), integer("drdy_line", -1, 1023, c.drdy_line)}};
}

SectionSpec mag_section(DeviceConfig& c, KeyLines& at) {
  return {"mag",
          {flag("enabled", c.mag_enabled), text("device", c.mag_device),
           integer("address", 0x08, 0x77, c.mag_address),
           at_line(text("drdy_chip", c.mag_drdy_chip, true), at.mag_drdy_chip),
           at_line(integer("drdy_line", -1, 1023, c.mag_drdy_line), at.mag_drdy_line)}};
}

SectionSpec reader_section(DeviceConfig& c) {
  drivers::rfid::ReaderSettings& rs = c.reader;
  return {"reader",
          {flag("enabled", c.reader_enabled), text("protocol", rs.protocol),
           text("device", c.reader_device), integer("baud", 1200, 4'000'000, c.reader_baud),
           text("region", rs.region), number("power_dbm", -10, 33, rs.power_dbm),
           integer("antenna", -1, 64, rs.antenna), text("chafon_variant", rs.chafon_variant),
           integer("r2000_address", 0, 255, rs.r2000_address)}};
}

/// [output] cot_origin = [lat, lon] or [lat, lon, hae]: the site frame's WGS-84 origin.
KeySpec cot_origin(exports::Geodetic& to) {
  return {"cot_origin",
          app::ValueKind::kNumbers,
          {},
          kBadValue,
          [&to](const ConfigValue& v, std::string*) {
            if (v.numbers.size() < 2 || v.numbers.size() > 3) return false;
            to = exports::Geodetic{v.numbers[0], v.numbers[1],
                                   v.numbers.size() > 2 ? v.numbers[2] : 0.0};
            return true;
          }};
}

SectionSpec output_section(DeviceConfig& c, exports::CotOutputSettings& cot) {
  return {"output",
          {flag("track", c.track), number("pose_rate_hz", 0.0, 50.0, c.pose_rate_hz),
           text("serial", c.serial), integer("serial_baud", 1200, 4'000'000, c.serial_baud),
           text("cot", cot.target), text("cot_uid", cot.uid), text("cot_callsign", cot.callsign),
           text("cot_type", cot.type), text("cot_team", cot.team), text("cot_role", cot.role),
           cot_origin(cot.origin), integer("cot_ttl", 1, 255, cot.multicast_ttl)}};
}

/// The CoT keys together (exports::check_cot_settings): false with *err naming the file.
bool check_cot(const std::string& path, const exports::CotOutputSettings& cot, std::string* err) {
  std::string why;
  if (exports::check_cot_settings(cot, &why)) return true;
  if (err) *err = path + ": " + why;
  return false;
}

/// The checks after every key is read. False with *err naming file, line and key.
bool check_device(const std::string& path, const KeyLines& at, DeviceConfig& cfg,
                  std::string* err) {
  if (cfg.reader_enabled && (cfg.reader.protocol.empty() || cfg.reader_device.empty())) {
    if (err) *err = path + ": reader: enabled needs protocol and device";
    return false;
  }
  if (cfg.state_file.empty()) cfg.state_file = cfg.log_dir + "/state.txt";
  if (!check_wiring(path, at, cfg, err)) return false;
  if (cfg.mag_device.empty()) cfg.mag_device = cfg.imu_device;
  return true;
}

}  // namespace

std::vector<SectionSpec> device_sections(DeviceConfig& cfg, KeyLines& at,
                                         exports::CotOutputSettings& cot) {
  return {device_section(cfg), imu_section(cfg, at), mag_section(cfg, at), reader_section(cfg),
          output_section(cfg, cot)};
}

bool load_unit_config(const std::string& path, UnitConfig& cfg, std::string* err) {
  KeyLines at;
  app::ConfigSchema schema{app::config_sections(cfg.app), {}};
  for (SectionSpec& s : device_sections(cfg.device, at, cfg.cot))
    schema.read.push_back(std::move(s));
  cfg.app.source_path = path;
  return app::load_config_file(path, schema, err) && check_device(path, at, cfg.device, err) &&
         check_cot(path, cfg.cot, err);
}

bool load_replay_config(const std::string& path, app::Config& cfg, std::string* err) {
  DeviceConfig unused;
  KeyLines at;
  exports::CotOutputSettings unused_cot;
  return app::load_config(path, cfg, err,
                          app::section_names(device_sections(unused, at, unused_cot)));
}

}  // namespace hips::device
