// Writer of PX4 ULog files (version 1) holding the estimator's state, one 'D' message per row,
// so that PX4's tools (pyulog, PlotJuggler, Flight Review) can plot a HIPS run.
//
// File layout written: header (magic, version 1, start timestamp) | 'B' flag bits (all zero:
// no appended data) | 'I' info (sys_name, ver_sw, extra pairs) | 'P' float parameters |
// 'F' format of hips_estimator_state | 'A' subscription (msg_id 0) | 'D' data ... | 'L' text.
// All integers little-endian, fields packed in the order of the format (no padding).
//
// After open() nothing allocates: rows are serialised into a member buffer and written through
// a FILE buffer set up in open(). I/O failures are returned and counted, never thrown.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hips::exports {

/// One estimator state sample. The lead's pipeline fills it after each IMU sample (or at a
/// lower rate). Units and frames follow docs/math.md section 1; NaN where a value is not evaluated.
struct EstimatorStateRow {
  uint64_t t_us = 0;               ///< monotonic time of the sample (ULog "timestamp"), us
  float q[4] = {1, 0, 0, 0};       ///< attitude q_ws (w, x, y, z), sensor -> world ENU
  float gyro_bias[3] = {0, 0, 0};  ///< rad/s, sensor frame
  float pos[2] = {0, 0};           ///< m, world ENU x (east), y (north)
  float heading = 0;               ///< rad, CCW from +x, (-pi, pi]
  float att_var[3] = {0, 0, 0};    ///< rad^2, diagonal of the attitude error covariance
  float bias_var[3] = {0, 0, 0};   ///< (rad/s)^2, diagonal of the gyro bias covariance
  float pos_cov[3] = {0, 0, 0};    ///< m^2: var_x, cov_xy, var_y
  float acc_gate = 0;              ///< accelerometer test ratio (d^2 / threshold; > 1 rejected)
  float mag_gate = 0;              ///< magnetometer test ratio
  float tag_gate = 0;              ///< RFID correction test ratio (NaN when no tag this sample)
  float step_len = 0;              ///< m, length of the last step
  uint32_t steps = 0;              ///< cumulative steps
  uint8_t activity = 0;            ///< 0 unknown, 1 still, 2 walk
  uint8_t flags = 0;               ///< bit0 acc fused, bit1 mag fused, bit2 tag correction
};

inline constexpr const char* kEstimatorStateName = "hips_estimator_state";
inline constexpr std::size_t kEstimatorStateSize = 8 + 23 * 4 + 4 + 1 + 1;  ///< packed bytes

struct UlogOptions {
  std::string sys_name = "HIPS";
  std::string ver_sw;                                     ///< e.g. the git hash; empty: not written
  std::vector<std::pair<std::string, std::string>> info;  ///< extra 'I' string pairs
  std::vector<std::pair<std::string, float>> params;      ///< 'P' float parameters
};

enum class UlogStatus : uint8_t { kOk, kNotOpen, kIoError, kTooLong };

class UlogWriter {
 public:
  UlogWriter() = default;
  ~UlogWriter();
  UlogWriter(const UlogWriter&) = delete;
  UlogWriter& operator=(const UlogWriter&) = delete;

  /// Creates `path` and writes the header and definitions. start_us is the header timestamp
  /// (same clock as the rows).
  bool open(const std::string& path, uint64_t start_us, const UlogOptions& opt, std::string& error);
  UlogStatus write(const EstimatorStateRow& row);
  /// A logged string ('L'); level is the ASCII syslog digit '0'..'7' ('6' info).
  UlogStatus log_text(char level, uint64_t t_us, std::string_view text);
  /// Flushes and closes; false when anything failed since open().
  bool close();
  bool is_open() const { return f_ != nullptr; }

  long io_errors() const { return io_errors_; }

 private:
  bool put(const void* data, std::size_t n);
  bool message(char type, const uint8_t* payload, std::size_t n);

  std::FILE* f_ = nullptr;
  std::vector<char> file_buf_;
  std::array<uint8_t, 512> msg_{};
  long io_errors_ = 0;
};

}  // namespace hips::exports
