#include "firmware/app/config.hpp"

#include "base/parse.hpp"
#include "base/ranges.hpp"

#include <limits>

namespace hips::app {
namespace {

Interval of(const base::Range& r) { return {r.lo, r.hi, r.lo_open}; }

KeySpec attitude_key(Config& cfg) {
  return {"attitude",
          ValueKind::kText,
          {},
          "expected \"ekf\" or \"complementary\"",
          [&cfg](const ConfigValue& v, std::string*) {
            if (v.text != "ekf" && v.text != "complementary") return false;
            cfg.attitude = v.text == "ekf" ? AttitudeKind::kEkf : AttitudeKind::kComplementary;
            return true;
          }};
}

KeySpec mount_key(Config& cfg) {
  return {"rpy_deg",
          ValueKind::kNumbers,
          {},
          "expected [roll, pitch, yaw] in degrees",
          [&cfg](const ConfigValue& v, std::string* why) {
            if (v.numbers.size() != 3) return false;
            for (double d : v.numbers)
              if (!base::in_range(base::ranges::kHeadingDeg, d)) {
                *why = "expected [roll, pitch, yaw] in degrees, each in [-360, 360]";
                return false;
              }
            cfg.mount_rpy_deg = std::array<double, 3>{v.numbers[0], v.numbers[1], v.numbers[2]};
            cfg.q_bs = mount_from_rpy_deg(v.numbers[0], v.numbers[1], v.numbers[2]);
            cfg.mount_set = true;
            return true;
          }};
}

/// [output] udp: used by the device loop, checked wherever the file is read, so a port outside
/// 1..65535 is an error with its line, not a silently wrapped port.
KeySpec udp_key(Config& cfg) {
  return {"udp",
          ValueKind::kText,
          {},
          "expected \"HOST:PORT\"",
          [&cfg](const ConfigValue& v, std::string* why) {
            std::string host;
            uint16_t port = 0;
            if (!v.text.empty() && !base::parse_host_port(v.text, host, port, why))
              return false;  // "" = off
            cfg.pose_udp = v.text;
            return true;
          }};
}

KeySpec optional_number_key(const char* name, Interval range, std::optional<double>& to,
                            const char* expected) {
  return {name, ValueKind::kNumber, range, expected, [&to](const ConfigValue& v, std::string*) {
            to = v.number;
            return true;
          }};
}

}  // namespace

Quat mount_from_rpy_deg(double roll, double pitch, double yaw) {
  return (Quat(Eigen::AngleAxisd(yaw * kDegToRad, Vec3::UnitZ())) *
          Quat(Eigen::AngleAxisd(pitch * kDegToRad, Vec3::UnitY())) *
          Quat(Eigen::AngleAxisd(roll * kDegToRad, Vec3::UnitX())))
      .normalized();
}

std::vector<SectionSpec> config_sections(Config& cfg) {
  const Interval positive{0.0, std::numeric_limits<double>::max(), true};
  return {
      {"walker",
       {optional_number_key("step_k", of(base::ranges::kStepK), cfg.step_k,
                            "expected a number in (0, 2]"),
        optional_number_key("activity_threshold", positive, cfg.activity_threshold,
                            "expected a positive number (m^2/s^4)")}},
      {"estimator",
       {attitude_key(cfg),
        bool_key("use_magnetometer", cfg.nav.attitude.use_magnetometer, "expected true or false")}},
      {"site",
       {optional_number_key("declination_deg", of(base::ranges::kDeclinationDeg),
                            cfg.declination_deg, "expected degrees in [-180, 180]"),
        path_key("tags", cfg.tags_path, "expected a file name")}},
      {"unit", {path_key("calibration", cfg.calibration_path, "expected a file name")}},
      {"mount", {mount_key(cfg)}},
      {"output", {udp_key(cfg)}},
  };
}

bool load_config(const std::string& path, Config& cfg, std::string* err,
                 const std::vector<std::string>& skipped) {
  cfg.source_path = path;
  return load_config_file(path, {config_sections(cfg), skipped}, err);
}

}  // namespace hips::app
