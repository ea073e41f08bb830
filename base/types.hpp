// The project's value types, shared by every layer: vectors and rotations, the physical
// constants, the samples (IMU, magnetometer), tag reads, annotations and the activity. Units are
// SI by contract: m, s, m/s^2, rad/s, uT. Time is integer microseconds of a monotonic clock
// (never float seconds since boot). Depends on Eigen alone.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>

namespace hips::base {

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec3 = Eigen::Matrix<double, 3, 1>;
using Mat2 = Eigen::Matrix<double, 2, 2>;
using Mat3 = Eigen::Matrix<double, 3, 3>;
using Quat = Eigen::Quaterniond;  ///< Hamilton, scalar first; q_ws rotates sensor -> world

inline constexpr double kGravity = 9.80665;  ///< m/s^2, standard gravity
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

/// One IMU sample. acc: specific force (m/s^2, sensor frame, +g up at rest); gyr: rad/s.
/// has_gyr is false for accelerometer-only recordings (phone logs).
struct ImuSample {
  int64_t t_us = 0;
  Vec3 acc = Vec3::Zero();
  Vec3 gyr = Vec3::Zero();
  bool has_acc = false;
  bool has_gyr = false;
};

/// One magnetometer sample, uT, sensor frame.
struct MagSample {
  int64_t t_us = 0;
  Vec3 mag = Vec3::Zero();
};

/// An EPC as upper-case hex, stored inline (no heap). Up to 496 bits (124 hex digits).
struct Epc {
  static constexpr std::size_t kMaxHex = 124;
  std::array<char, kMaxHex + 1> hex{};
  uint8_t len = 0;

  /// Sets from text; returns false (and stays empty) unless it is 1..124 hex digits.
  /// Lower-case digits are accepted and stored upper-case.
  bool assign(std::string_view text) {
    len = 0;
    hex[0] = '\0';
    if (text.empty() || text.size() > kMaxHex) return false;
    for (std::size_t i = 0; i < text.size(); ++i) {
      char c = text[i];
      if (c >= 'a' && c <= 'f') c = static_cast<char>(c - 'a' + 'A');
      const bool ok = (c >= '0' && c <= '9') || (c >= 'A' && c <= 'F');
      if (!ok) {
        hex[0] = '\0';
        return false;
      }
      hex[i] = c;
    }
    len = static_cast<uint8_t>(text.size());
    hex[len] = '\0';
    return true;
  }
  std::string_view view() const { return std::string_view(hex.data(), len); }
  bool operator==(const Epc& o) const { return view() == o.view(); }
  bool operator!=(const Epc& o) const { return !(*this == o); }
};

/// One read of one tag. rssi_dbm is NaN when the reader gave none; antenna -1 when unknown.
struct TagRead {
  int64_t t_us = 0;
  Epc epc;
  double rssi_dbm = std::nan("");
  int antenna = -1;
};

/// An annotation (`evt` row): a label such as a checkpoint button press.
struct Annotation {
  static constexpr std::size_t kMaxLabel = 63;
  int64_t t_us = 0;
  std::array<char, kMaxLabel + 1> label{};
  void set(std::string_view s) {
    const std::size_t n = s.size() < kMaxLabel ? s.size() : kMaxLabel;
    if (n > 0) std::memcpy(label.data(), s.data(), n);  // an empty view may hold a null pointer
    label[n] = '\0';
  }
  std::string_view view() const { return std::string_view(label.data()); }
};

/// What the wearer is doing: the estimator's classification (still or walking), as the track
/// records it; kUnknown where a track does not say (the estimator never gives it). The values
/// are those of the ULog `activity` field (0 unknown, 1 still, 2 walk).
enum class Activity : uint8_t { kUnknown, kStill, kWalk };

/// The track's spelling: "", "still", "walk".
inline const char* to_string(Activity a) {
  switch (a) {
    case Activity::kStill: return "still";
    case Activity::kWalk: return "walk";
    case Activity::kUnknown: break;
  }
  return "";
}

/// Wraps an angle to (-pi, pi].
inline double wrap_pi(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

/// Heading (rad, CCW from world +x) of the body x axis of attitude q_wb.
inline double heading_of(const Quat& q_wb) {
  const Vec3 x = q_wb * Vec3::UnitX();
  return std::atan2(x.y(), x.x());
}

}  // namespace hips::base

// The whole project names these as its vocabulary, hips::Vec3, hips::TagRead, ...
namespace hips {
using base::Activity;
using base::Annotation;
using base::Epc;
using base::heading_of;
using base::ImuSample;
using base::kDegToRad;
using base::kGravity;
using base::kPi;
using base::kRadToDeg;
using base::MagSample;
using base::Mat2;
using base::Mat3;
using base::Quat;
using base::TagRead;
using base::Vec2;
using base::Vec3;
using base::wrap_pi;
}  // namespace hips
