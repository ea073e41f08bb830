#include "firmware/device/device_config.hpp"

#include "base/toml_file.hpp"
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

namespace {

/// One key's value as the configuration needs it; its refusals name file, line and key.
class KeyReader {
 public:
  KeyReader(const std::string& path, std::string* err) : path_(path), err_(err) {}
  void at(const std::string& key, const toml::node& n) {
    key_ = key;
    n_ = &n;
  }
  const std::string& key() const { return key_; }
  long line() const { return static_cast<long>(n_->source().begin.line); }
  bool fail(const std::string& why) const {
    if (err_) *err_ = path_ + ":" + std::to_string(line()) + ": " + key_ + ": " + why;
    return false;
  }
  bool num(double& out, double lo, double hi) const {
    auto v = n_->value<double>();
    if (!v || !std::isfinite(*v) || *v < lo || *v > hi) return false;
    out = *v;
    return true;
  }
  bool integer(int& out, long lo, long hi) const {
    auto v = n_->value<int64_t>();
    if (!v || *v < lo || *v > hi || !n_->is_integer()) return false;
    out = static_cast<int>(*v);
    return true;
  }
  bool str(std::string& out) const {
    auto v = n_->value<std::string>();
    if (!v) return false;
    out = *v;
    return true;
  }
  bool boolean(bool& out) const {
    auto v = n_->value<bool>();
    if (!v) return false;
    out = *v;
    return true;
  }

 private:
  const std::string& path_;
  std::string* err_;
  std::string key_;
  const toml::node* n_ = nullptr;
};

/// What one key parser made of its key: read, a bad value (the generic message follows), a
/// refusal already reported, or not one of its keys.
enum class Key : uint8_t { kRead, kBadValue, kReported, kUnknown };

Key checked(bool ok) { return ok ? Key::kRead : Key::kBadValue; }

Key refuse(const KeyReader& r, const std::string& why) {
  r.fail(why);
  return Key::kReported;
}

Key device_key(const KeyReader& r, const std::string& dir, DeviceConfig& cfg) {
  const std::string& k = r.key();
  auto rel = [&](std::string& p) { p = (!p.empty() && p[0] == '/') ? p : dir + p; };
  if (k == "device.unit_id") {
    if (!(r.str(cfg.unit_id) && valid_unit_id(cfg.unit_id)))
      return refuse(r, "expected 1 to 16 characters of A-Z a-z 0-9 _ -");
    return Key::kRead;
  }
  bool ok = true;
  if (k == "device.log_dir") {
    ok = r.str(cfg.log_dir) && !cfg.log_dir.empty();
    rel(cfg.log_dir);
  } else if (k == "device.state_file") {
    ok = r.str(cfg.state_file) && !cfg.state_file.empty();
    rel(cfg.state_file);
  } else if (k == "device.state_period_s") {
    ok = r.num(cfg.state_period_s, 0.1, 3600);
  } else if (k == "device.resume") {
    ok = r.boolean(cfg.resume);
  } else if (k == "device.walk_speed_mps") {
    ok = r.num(cfg.walk_speed_mps, 0.0, 10.0);
  } else if (k == "device.max_downtime_s") {
    ok = r.num(cfg.max_downtime_s, 0.0, 1e7);
  } else if (k == "device.realtime") {
    ok = r.boolean(cfg.realtime);
  } else if (k == "device.rt_priority") {
    ok = r.integer(cfg.rt_priority, 1, 99);
  } else if (k == "device.health_period_s") {
    ok = r.num(cfg.health_period_s, 0.1, 3600);
  } else if (k == "device.watchdog_imu_timeout_s") {
    ok = r.num(cfg.watchdog_imu_timeout_s, 0.0, 3600);
  } else if (k == "device.log_max_file_mb") {
    double mb = 0;
    ok = r.num(mb, 1, 1e6);
    cfg.log_policy.max_file_bytes = static_cast<int64_t>(mb * 1048576.0);
  } else if (k == "device.log_retention_days") {
    ok = r.num(cfg.log_policy.retention_days, 0, 36500);
  } else if (k == "device.log_min_free_mb") {
    double mb = 0;
    ok = r.num(mb, 0, 1e7);
    cfg.log_policy.min_free_bytes = static_cast<int64_t>(mb * 1048576.0);
  } else {
    return Key::kUnknown;
  }
  return checked(ok);
}

Key imu_key(const KeyReader& r, DeviceConfig& cfg, KeyLines& at) {
  const std::string& k = r.key();
  if (k == "imu.bus") {
    at.bus = r.line();
    if (!(r.str(cfg.imu_bus) && (cfg.imu_bus == "i2c" || cfg.imu_bus == "spi")))
      return refuse(r, "expected \"i2c\" or \"spi\"");
    return Key::kRead;
  }
  if (k == "imu.odr_hz") {
    int code = 0;
    if (!(r.num(cfg.imu_odr_hz, 1, 1000) && lsm6dsox_odr_from_hz(cfg.imu_odr_hz, &code)))
      return refuse(r, "expected one of 12.5, 26, 52, 104, 208, 417, 833");
    return Key::kRead;
  }
  if (k == "imu.fifo_watermark") {
    at.fifo_watermark = r.line();
    const int cap = drivers::imu::max_fifo_watermark(0.0, 0);
    if (!r.integer(cfg.imu_fifo_watermark, 1, cap))
      return refuse(r, "expected an integer number of sample sets, 1 to " + std::to_string(cap) + " (half the FIFO)");
    return Key::kRead;
  }
  if (k == "imu.device") return checked(r.str(cfg.imu_device) && !cfg.imu_device.empty());
  if (k == "imu.address") return checked(r.integer(cfg.imu_address, 0x08, 0x77));
  if (k == "imu.spi_hz") return checked(r.integer(cfg.imu_spi_hz, 10'000, 10'000'000));
  if (k == "imu.drdy_chip") return checked(r.str(cfg.drdy_chip) && !cfg.drdy_chip.empty());
  if (k == "imu.drdy_line") return checked(r.integer(cfg.drdy_line, -1, 1023));
  return Key::kUnknown;
}

Key mag_key(const KeyReader& r, DeviceConfig& cfg, KeyLines& at) {
  const std::string& k = r.key();
  if (k == "mag.enabled") return checked(r.boolean(cfg.mag_enabled));
  if (k == "mag.device") return checked(r.str(cfg.mag_device));
  if (k == "mag.address") return checked(r.integer(cfg.mag_address, 0x08, 0x77));
  if (k == "mag.drdy_chip") {
    at.mag_drdy_chip = r.line();
    return checked(r.str(cfg.mag_drdy_chip) && !cfg.mag_drdy_chip.empty());
  }
  if (k == "mag.drdy_line") {
    at.mag_drdy_line = r.line();
    return checked(r.integer(cfg.mag_drdy_line, -1, 1023));
  }
  return Key::kUnknown;
}

Key reader_key(const KeyReader& r, DeviceConfig& cfg) {
  const std::string& k = r.key();
  readers::ReaderSettings& rs = cfg.reader;
  if (k == "reader.enabled") return checked(r.boolean(cfg.reader_enabled));
  if (k == "reader.protocol") return checked(r.str(rs.protocol));
  if (k == "reader.device") return checked(r.str(cfg.reader_device));
  if (k == "reader.baud") return checked(r.integer(cfg.reader_baud, 1200, 4'000'000));
  if (k == "reader.region") return checked(r.str(rs.region));
  if (k == "reader.power_dbm") return checked(r.num(rs.power_dbm, -10, 33));
  if (k == "reader.antenna") return checked(r.integer(rs.antenna, -1, 64));
  if (k == "reader.chafon_variant") return checked(r.str(rs.chafon_variant));
  if (k == "reader.r2000_address") return checked(r.integer(rs.r2000_address, 0, 255));
  return Key::kUnknown;
}

Key output_key(const KeyReader& r, DeviceConfig& cfg) {
  const std::string& k = r.key();
  if (k == "output.track") return checked(r.boolean(cfg.track));
  if (k == "output.pose_rate_hz") return checked(r.num(cfg.pose_rate_hz, 0.0, 50.0));
  if (k == "output.udp") return checked(r.str(cfg.udp));
  if (k == "output.serial") return checked(r.str(cfg.serial));
  if (k == "output.serial_baud") return checked(r.integer(cfg.serial_baud, 1200, 4'000'000));
  if (k.rfind("output.cot", 0) == 0) return Key::kRead;  // load_cot_settings (pose_stream.hpp)
  return Key::kUnknown;
}

/// [mount] rpy_deg as written, when it is three numbers (errors are load_config's to report).
void read_mount(const toml::table& t, DeviceConfig& cfg) {
  const toml::node* v = t.get("rpy_deg");
  const toml::array* a = v ? v->as_array() : nullptr;
  if (!a || a->size() != 3) return;
  std::array<double, 3> r{};
  for (std::size_t i = 0; i < 3; ++i) {
    auto d = (*a)[i].value<double>();
    if (!d) return;
    r[i] = *d;
  }
  cfg.mount_rpy_deg = r;
}

}  // namespace

bool load_device_config(const std::string& path, DeviceConfig& cfg, std::string* err) {
  toml::table tbl;
  if (!base::load_toml_file(path, tbl, err)) return false;
  const std::string dir = base::folder_of(path);
  KeyReader r(path, err);
  KeyLines at;
  for (auto&& [section, node] : tbl) {
    const std::string sec(section.str());
    const toml::table* t = node.as_table();
    if (!t) continue;  // load_config reports it
    if (sec == "mount") read_mount(*t, cfg);
    if (sec != "device" && sec != "imu" && sec != "mag" && sec != "reader" && sec != "output") continue;
    for (auto&& [k, v] : *t) {
      r.at(sec + "." + std::string(k.str()), v);
      Key got = Key::kUnknown;
      if (sec == "device") got = device_key(r, dir, cfg);
      if (sec == "imu") got = imu_key(r, cfg, at);
      if (sec == "mag") got = mag_key(r, cfg, at);
      if (sec == "reader") got = reader_key(r, cfg);
      if (sec == "output") got = output_key(r, cfg);
      if (got == Key::kReported) return false;
      if (got == Key::kUnknown) return r.fail("unknown key");
      if (got == Key::kBadValue) return r.fail("bad value (see docs/device.md for the type and range)");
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
