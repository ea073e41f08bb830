#include "firmware/app/config.hpp"

#include "base/parse.hpp"
#include "base/ranges.hpp"
#include "base/text_file.hpp"
#include "base/toml_file.hpp"

#include <sstream>

namespace hips::app {
namespace {

std::string where(const std::string& path, const toml::source_region& r) {
  std::ostringstream os;
  os << path << ":" << r.begin.line;
  return os.str();
}

bool get_number(const toml::node& n, double& out) {
  if (auto v = n.value<double>()) {
    out = *v;
    return std::isfinite(out);
  }
  return false;
}

}  // namespace

Quat mount_from_rpy_deg(double roll, double pitch, double yaw) {
  return (Quat(Eigen::AngleAxisd(yaw * kDegToRad, Vec3::UnitZ())) *
          Quat(Eigen::AngleAxisd(pitch * kDegToRad, Vec3::UnitY())) *
          Quat(Eigen::AngleAxisd(roll * kDegToRad, Vec3::UnitX())))
      .normalized();
}

bool load_config(const std::string& path, Config& cfg, std::string* err) {
  toml::table tbl;
  std::string text;
  if (!base::read_text_file(path, base::TextFileLimits{}, text, err)) return false;
  if (!base::parse_toml_text(text, path, tbl, err)) {
    if (err) base::clip_message(*err);
    return false;
  }
  cfg.source_path = path;
  const std::string dir = base::folder_of(path);
  auto fail = [&](const toml::node& n, const std::string& key, const char* why) {
    if (err) *err = where(path, n.source()) + ": " + key + ": " + why;
    return false;
  };
  for (auto&& [section, node] : tbl) {
    const std::string sec(section.str());
    const toml::table* t = node.as_table();
    if (!t) return fail(node, sec, "expected a [section]");
    for (auto&& [k, v] : *t) {
      const std::string key = sec + "." + std::string(k.str());
      double num = 0.0;
      if (key == "walker.step_k") {
        if (!get_number(v, num) || !base::in_range(base::ranges::kStepK, num)) return fail(v, key, "expected a number in (0, 2]");
        cfg.step_k = num;
      } else if (key == "walker.activity_threshold") {
        if (!get_number(v, num) || num <= 0.0) return fail(v, key, "expected a positive number (m^2/s^4)");
        cfg.activity_threshold = num;
      } else if (key == "estimator.attitude") {
        auto s = v.value<std::string>();
        if (!s || (*s != "ekf" && *s != "complementary"))
          return fail(v, key, "expected \"ekf\" or \"complementary\"");
        cfg.attitude = *s == "ekf" ? AttitudeKind::kEkf : AttitudeKind::kComplementary;
      } else if (key == "estimator.use_magnetometer") {
        auto b = v.value<bool>();
        if (!b) return fail(v, key, "expected true or false");
        cfg.nav.attitude.use_magnetometer = *b;
      } else if (key == "site.declination_deg") {
        if (!get_number(v, num) || !base::in_range(base::ranges::kDeclinationDeg, num)) return fail(v, key, "expected degrees in [-180, 180]");
        cfg.declination_deg = num;
      } else if (key == "site.tags") {
        auto s = v.value<std::string>();
        if (!s) return fail(v, key, "expected a file name");
        cfg.tags_path = (!s->empty() && (*s)[0] == '/') ? *s : dir + *s;
      } else if (key == "unit.calibration") {
        auto s = v.value<std::string>();
        if (!s) return fail(v, key, "expected a file name");
        cfg.calibration_path = (!s->empty() && (*s)[0] == '/') ? *s : dir + *s;
      } else if (key == "mount.rpy_deg") {
        const toml::array* a = v.as_array();
        double r[3];
        if (!a || a->size() != 3) return fail(v, key, "expected [roll, pitch, yaw] in degrees");
        for (std::size_t i = 0; i < 3; ++i)
          if (!get_number((*a)[i], r[i]) || !base::in_range(base::ranges::kHeadingDeg, r[i]))
            return fail(v, key, "expected [roll, pitch, yaw] in degrees, each in [-360, 360]");
        cfg.q_bs = mount_from_rpy_deg(r[0], r[1], r[2]);
        cfg.mount_set = true;
      } else if (key == "output.udp") {
        // Read by the device loop; the address is checked here, where the file is read, so a
        // port outside 1..65535 is an error with its line, not a silently wrapped port.
        auto s = v.value<std::string>();
        std::string host, why;
        uint16_t port = 0;
        if (!s) return fail(v, key, "expected \"HOST:PORT\"");
        if (!s->empty() && !base::parse_host_port(*s, host, port, &why))  // "" = off
          return fail(v, key, why.c_str());
      } else if (sec == "device" || sec == "reader" || sec == "output" || sec == "imu" || sec == "mag") {
        // Device-only sections (`hips run`): read by the device loop, ignored in playback.
      } else {
        return fail(v, key, "unknown key");
      }
    }
  }
  return true;
}

}  // namespace hips::app
