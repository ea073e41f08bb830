#include "firmware/device/device_config.hpp"

#include "firmware/calibration/toml_file.hpp"
#include "drivers/imu/imu_unit.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace hips::device {
namespace {

bool valid_unit_id(const std::string& s) {
  if (s.empty() || s.size() > 16) return false;
  for (char c : s)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-'))
      return false;
  return true;
}

/// Where the keys checked against each other were set (0: not set).
struct KeyLines {
  long bus = 0, fifo_watermark = 0, mag_drdy_chip = 0, mag_drdy_line = 0;
};

std::string gpio_chip_key(const std::string& name) {
  std::string s = name.rfind("/dev/", 0) == 0 ? name.substr(5) : name;
  const bool number = !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
  return number ? "gpiochip" + s : s;
}

/// The checks that involve more than one key. False with *err naming file, line and key.
bool check_wiring(const std::string& path, const KeyLines& at, DeviceConfig& cfg, std::string* err) {
  auto fail = [&](long line, const std::string& why) {
    if (err) *err = path + ":" + std::to_string(line) + ": " + why;
    return false;
  };
  if (cfg.imu_bus == "spi" && cfg.mag_enabled && cfg.mag_device.empty())
    // One chip select per chip: the IMU's spidev node would talk to the IMU.
    return fail(at.bus, "mag.device: required when imu.bus = \"spi\" (the LIS3MDL's own chip "
                        "select, e.g. /dev/spidev0.1), or set mag.enabled = false");
  if (cfg.mag_drdy_line >= 0 && cfg.mag_drdy_chip.empty())
    return fail(at.mag_drdy_line, "mag.drdy_line: needs mag.drdy_chip (the GPIO chip the LIS3MDL's "
                                  "DRDY is wired to, e.g. \"gpiochip0\")");
  if (!cfg.mag_drdy_chip.empty() && cfg.mag_drdy_line < 0)
    return fail(at.mag_drdy_chip, "mag.drdy_chip: needs mag.drdy_line (the GPIO line offset of the "
                                  "LIS3MDL's DRDY)");
  if (cfg.mag_drdy_line >= 0 && cfg.drdy_line >= 0 && cfg.mag_drdy_line == cfg.drdy_line &&
      same_gpio_chip(cfg.mag_drdy_chip, cfg.drdy_chip))
    return fail(at.mag_drdy_line, "mag.drdy_line: line " + std::to_string(cfg.mag_drdy_line) + " of " +
                                      cfg.mag_drdy_chip + " is the IMU's interrupt (imu.drdy_line): "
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

bool same_gpio_chip(const std::string& a, const std::string& b) { return gpio_chip_key(a) == gpio_chip_key(b); }

int imu_fifo_watermark(const DeviceConfig& cfg) {
  if (cfg.imu_fifo_watermark > 0) return cfg.imu_fifo_watermark;
  drivers::imu::WatermarkBudget b;
  b.odr_hz = cfg.imu_odr_hz;
  // I2C taken at 400 kHz (9 clocks a byte), as docs/device.md has the Pi set up; SPI 8 clocks.
  b.byte_ns = cfg.imu_bus == "spi" ? (8'000'000'000LL + cfg.imu_spi_hz - 1) / cfg.imu_spi_hz : 22'500;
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

bool load_device_config(const std::string& path, DeviceConfig& cfg, std::string* err) {
  toml::table tbl;
  if (!calib::load_toml_file(path, tbl, err)) return false;
  const std::string dir = calib::folder_of(path);
  std::string key;
  KeyLines at;
  auto fail = [&](const toml::node& n, const char* why) {
    if (err) *err = path + ":" + std::to_string(n.source().begin.line) + ": " + key + ": " + why;
    return false;
  };
  auto num = [&](const toml::node& n, double& out, double lo, double hi) {
    auto v = n.value<double>();
    if (!v || !std::isfinite(*v) || *v < lo || *v > hi) return false;
    out = *v;
    return true;
  };
  auto integer = [&](const toml::node& n, int& out, long lo, long hi) {
    auto v = n.value<int64_t>();
    if (!v || *v < lo || *v > hi || !n.is_integer()) return false;
    out = static_cast<int>(*v);
    return true;
  };
  auto str = [&](const toml::node& n, std::string& out) {
    auto v = n.value<std::string>();
    if (!v) return false;
    out = *v;
    return true;
  };
  auto boolean = [&](const toml::node& n, bool& out) {
    auto v = n.value<bool>();
    if (!v) return false;
    out = *v;
    return true;
  };
  auto rel = [&](const std::string& p) { return (!p.empty() && p[0] == '/') ? p : dir + p; };

  for (auto&& [section, node] : tbl) {
    const std::string sec(section.str());
    const toml::table* t = node.as_table();
    if (!t) continue;  // load_config reports it
    if (sec == "mount") {
      if (const toml::node* v = t->get("rpy_deg")) {
        const toml::array* a = v->as_array();
        std::array<double, 3> r{};
        bool ok = a && a->size() == 3;
        for (std::size_t i = 0; ok && i < 3; ++i) {
          auto d = (*a)[i].value<double>();
          ok = d.has_value();
          if (ok) r[i] = *d;
        }
        if (ok) cfg.mount_rpy_deg = r;  // errors are load_config's to report
      }
      continue;
    }
    if (sec != "device" && sec != "imu" && sec != "mag" && sec != "reader" && sec != "output") continue;
    for (auto&& [k, v] : *t) {
      key = sec + "." + std::string(k.str());
      bool ok = true;
      if (key == "device.unit_id") {
        ok = str(v, cfg.unit_id) && valid_unit_id(cfg.unit_id);
        if (!ok) return fail(v, "expected 1 to 16 characters of A-Z a-z 0-9 _ -");
      } else if (key == "device.log_dir") {
        ok = str(v, cfg.log_dir) && !cfg.log_dir.empty();
        cfg.log_dir = rel(cfg.log_dir);
      } else if (key == "device.state_file") {
        ok = str(v, cfg.state_file) && !cfg.state_file.empty();
        cfg.state_file = rel(cfg.state_file);
      } else if (key == "device.state_period_s") {
        ok = num(v, cfg.state_period_s, 0.1, 3600);
      } else if (key == "device.resume") {
        ok = boolean(v, cfg.resume);
      } else if (key == "device.walk_speed_mps") {
        ok = num(v, cfg.walk_speed_mps, 0.0, 10.0);
      } else if (key == "device.max_downtime_s") {
        ok = num(v, cfg.max_downtime_s, 0.0, 1e7);
      } else if (key == "device.realtime") {
        ok = boolean(v, cfg.realtime);
      } else if (key == "device.rt_priority") {
        ok = integer(v, cfg.rt_priority, 1, 99);
      } else if (key == "device.health_period_s") {
        ok = num(v, cfg.health_period_s, 0.1, 3600);
      } else if (key == "device.watchdog_imu_timeout_s") {
        ok = num(v, cfg.watchdog_imu_timeout_s, 0.0, 3600);
      } else if (key == "device.log_max_file_mb") {
        double mb = 0;
        ok = num(v, mb, 1, 1e6);
        cfg.log_policy.max_file_bytes = static_cast<int64_t>(mb * 1048576.0);
      } else if (key == "device.log_retention_days") {
        ok = num(v, cfg.log_policy.retention_days, 0, 36500);
      } else if (key == "device.log_min_free_mb") {
        double mb = 0;
        ok = num(v, mb, 0, 1e7);
        cfg.log_policy.min_free_bytes = static_cast<int64_t>(mb * 1048576.0);
      } else if (key == "imu.bus") {
        ok = str(v, cfg.imu_bus) && (cfg.imu_bus == "i2c" || cfg.imu_bus == "spi");
        if (!ok) return fail(v, "expected \"i2c\" or \"spi\"");
        at.bus = v.source().begin.line;
      } else if (key == "imu.device") {
        ok = str(v, cfg.imu_device) && !cfg.imu_device.empty();
      } else if (key == "imu.address") {
        ok = integer(v, cfg.imu_address, 0x08, 0x77);
      } else if (key == "imu.spi_hz") {
        ok = integer(v, cfg.imu_spi_hz, 10'000, 10'000'000);
      } else if (key == "imu.odr_hz") {
        int code = 0;
        ok = num(v, cfg.imu_odr_hz, 1, 1000) && lsm6dsox_odr_from_hz(cfg.imu_odr_hz, &code);
        if (!ok) return fail(v, "expected one of 12.5, 26, 52, 104, 208, 417, 833");
      } else if (key == "imu.drdy_chip") {
        ok = str(v, cfg.drdy_chip) && !cfg.drdy_chip.empty();
      } else if (key == "imu.drdy_line") {
        ok = integer(v, cfg.drdy_line, -1, 1023);
      } else if (key == "imu.fifo_watermark") {
        const int cap = drivers::imu::max_fifo_watermark(0.0, 0);
        if (!integer(v, cfg.imu_fifo_watermark, 1, cap))
          return fail(v, ("expected an integer number of sample sets, 1 to " + std::to_string(cap) +
                          " (half the FIFO)").c_str());
        at.fifo_watermark = v.source().begin.line;
      } else if (key == "mag.enabled") {
        ok = boolean(v, cfg.mag_enabled);
      } else if (key == "mag.device") {
        ok = str(v, cfg.mag_device);
      } else if (key == "mag.address") {
        ok = integer(v, cfg.mag_address, 0x08, 0x77);
      } else if (key == "mag.drdy_chip") {
        ok = str(v, cfg.mag_drdy_chip) && !cfg.mag_drdy_chip.empty();
        at.mag_drdy_chip = v.source().begin.line;
      } else if (key == "mag.drdy_line") {
        ok = integer(v, cfg.mag_drdy_line, -1, 1023);
        at.mag_drdy_line = v.source().begin.line;
      } else if (key == "reader.enabled") {
        ok = boolean(v, cfg.reader_enabled);
      } else if (key == "reader.protocol") {
        ok = str(v, cfg.reader.protocol);
      } else if (key == "reader.device") {
        ok = str(v, cfg.reader_device);
      } else if (key == "reader.baud") {
        ok = integer(v, cfg.reader_baud, 1200, 4'000'000);
      } else if (key == "reader.region") {
        ok = str(v, cfg.reader.region);
      } else if (key == "reader.power_dbm") {
        ok = num(v, cfg.reader.power_dbm, -10, 33);
      } else if (key == "reader.antenna") {
        ok = integer(v, cfg.reader.antenna, -1, 64);
      } else if (key == "reader.chafon_variant") {
        ok = str(v, cfg.reader.chafon_variant);
      } else if (key == "reader.r2000_address") {
        ok = integer(v, cfg.reader.r2000_address, 0, 255);
      } else if (key == "output.track") {
        ok = boolean(v, cfg.track);
      } else if (key == "output.pose_rate_hz") {
        ok = num(v, cfg.pose_rate_hz, 0.0, 50.0);
      } else if (key == "output.udp") {
        ok = str(v, cfg.udp);
      } else if (key == "output.serial") {
        ok = str(v, cfg.serial);
      } else if (key == "output.serial_baud") {
        ok = integer(v, cfg.serial_baud, 1200, 4'000'000);
      } else if (key.rfind("output.cot", 0) == 0) {  // load_cot_settings (pose_stream.hpp)
      } else {
        return fail(v, "unknown key");
      }
      if (!ok) return fail(v, "bad value (see docs/device.md for the type and range)");
    }
  }
  if (cfg.reader_enabled && (cfg.reader.protocol.empty() || cfg.reader_device.empty())) {
    if (err) *err = path + ": reader: enabled needs protocol and device";
    return false;
  }
  if (cfg.state_file.empty()) cfg.state_file = cfg.log_dir + "/state.txt";
  if (!check_wiring(path, at, cfg, err)) return false;
  if (cfg.mag_device.empty()) cfg.mag_device = cfg.imu_device;
  return true;
}

}  // namespace hips::device
