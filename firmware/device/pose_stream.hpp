// The pose stream to incident command (docs/device.md "Pose stream"): one NMEA 0183 proprietary
// sentence per pose and per health report ('$P' + maker code "HIP" + sentence type), sent over a
// serial port (UART, Bluetooth SPP tty) or UDP.
//   $PHIPS,<unit>,<t_us>,<x>,<y>,<heading_deg>,<sigma_m>,<activity>,<steps>,<flags>*HH\r\n
//   $PHIPH,<unit>,<t_us>,<samples>,<missed>,<overruns>,<imu_errors>,<drdy_timeouts>,<polling>,
//          <tags>,<reader_down>,<log_rows>,<log_errors>,<flags>*HH\r\n
// HH: XOR of every byte between '$' and '*', two upper-case hex digits (as NMEA 0183).
// Older units sent "$HIPS"/"$HIPSH" (not valid NMEA): parse_pose() still reads "$HIPS" lines.
// Formatting and sending never allocate and never block.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "firmware/exports/cot_output.hpp"
#include "hal/byte_stream.hpp"

namespace hips::device {

/// Address fields (after the '$'): proprietary 'P', maker "HIP", type S (pose) / H (health).
inline constexpr const char* kPoseAddress = "PHIPS";
inline constexpr const char* kHealthAddress = "PHIPH";
inline constexpr const char* kLegacyPoseAddress = "HIPS";  ///< before NMEA; parse_pose() reads it

/// Bits of the <flags> field (hex, no prefix).
enum PoseFlag : uint32_t {
  kFlagResumed = 0x01,      ///< this run started from the pose saved before a restart
  kFlagImuFault = 0x02,     ///< no IMU sample in the last report period
  kFlagReaderDown = 0x04,   ///< the RFID reader is configured but not connected
  kFlagLogStopped = 0x08,   ///< recording stopped after a write failure
  kFlagAligning = 0x10,     ///< attitude not initialised yet (standing still at the start)
  kFlagSamplesLost = 0x20,  ///< missed IMU samples or overruns since the last report
};

struct PoseReport {
  int64_t t_us = 0;
  double x = 0.0, y = 0.0;   ///< m, world frame (ENU)
  double heading_deg = 0.0;  ///< CCW from +x, (-180, 180]
  double sigma_m = 0.0;      ///< 1-sigma horizontal position uncertainty
  bool walking = false;
  long steps = 0;
  uint32_t flags = 0;
  bool rfid_corrected = false;  ///< a tag has corrected the estimate (CoT how "m-f"); not sent
};

struct HealthReport {
  int64_t t_us = 0;
  uint64_t samples = 0, missed = 0, overruns = 0, imu_errors = 0, drdy_timeouts = 0;
  bool polling = false;
  uint64_t tags = 0;
  bool reader_down = false;
  uint64_t log_rows = 0, log_errors = 0;
  uint32_t flags = 0;
};

/// NMEA-style checksum of the bytes between '$' and '*' (or the end).
uint8_t sentence_checksum(const char* body, std::size_t n);

/// Formats one sentence (with "\r\n") into buf; returns its length, 0 when it does not fit.
/// unit_id must be [A-Za-z0-9_-]{1,16} (checked by the configuration).
std::size_t format_pose(const char* unit_id, const PoseReport& p, char* buf, std::size_t size);
std::size_t format_health(const char* unit_id, const HealthReport& h, char* buf, std::size_t size);

/// Parses a $PHIPS (or old $HIPS) pose line (trailing CR/LF optional). False with *err on a bad
/// checksum, wrong field count or malformed field (for receivers and tests).
bool parse_pose(const std::string& line, std::string* unit_id, PoseReport* out, std::string* err);

/// Where sentences go. send() is called from the loop: it must not block or allocate.
class PoseOutput {
 public:
  virtual ~PoseOutput() = default;
  /// True when the line was handed to the transport (counted inside either way).
  virtual bool send(const char* line, std::size_t n) = 0;
  /// A pose: its sentence and the report it was formatted from (outputs of another format, such
  /// as CoT, use the report). Default: the sentence.
  virtual bool send_pose(const PoseReport&, const char* line, std::size_t n) {
    return send(line, n);
  }
  virtual const char* name() const = 0;
  /// The loop's time before each send (for reopen back-off). Default: unused.
  virtual void set_now_us(int64_t) {}
  uint64_t sent() const { return sent_; }
  uint64_t errors() const { return errors_; }

 protected:
  uint64_t sent_ = 0, errors_ = 0;
};

/// Non-blocking UDP datagrams (one sentence each) to host:port.
class UdpPoseOutput final : public PoseOutput {
 public:
  UdpPoseOutput() = default;
  ~UdpPoseOutput() override;
  UdpPoseOutput(const UdpPoseOutput&) = delete;
  UdpPoseOutput& operator=(const UdpPoseOutput&) = delete;
  /// target: "host:port" (IPv4 address or name, resolved once here). False with *err.
  bool open(const std::string& target, std::string* err);
  bool send(const char* line, std::size_t n) override;
  const char* name() const override { return "udp"; }

 private:
  int fd_ = -1;
  unsigned char addr_[128] = {};  ///< sockaddr_storage bytes (kept OS-header free here)
  unsigned addr_len_ = 0;
};

/// A byte stream (hal::TermiosStream on a UART or /dev/rfcommN) opened with a zero write
/// timeout: a line that does not fit the output queue is dropped and counted, never waited for.
/// A vanished port is reopened at most once per reopen_period_us.
class StreamPoseOutput final : public PoseOutput {
 public:
  StreamPoseOutput(hal::ByteStream& stream, int64_t reopen_period_us = 2'000'000)
      : stream_(stream), reopen_period_us_(reopen_period_us) {}
  bool send(const char* line, std::size_t n) override;
  void set_now_us(int64_t t) override { now_us_ = t; }
  const char* name() const override { return "serial"; }

 private:
  hal::ByteStream& stream_;
  int64_t reopen_period_us_;
  int64_t now_us_ = 0;
  int64_t next_reopen_us_ = 0;
};

/// Cursor-on-Target events to incident command (exports::CotOutput: UDP multicast/unicast or a
/// TAK server's TCP input), one per pose; other sentences are not CoT's and are passed over.
class CotPoseOutput final : public PoseOutput {
 public:
  /// Opens the output (settings checked, names resolved). False with *err.
  bool open(const exports::CotOutputSettings& s, const std::string& unit_id, double pose_rate_hz,
            std::string* err) {
    return cot_.open(s, unit_id, pose_rate_hz, err);
  }
  bool send(const char*, std::size_t) override { return true; }
  bool send_pose(const PoseReport& p, const char* line, std::size_t n) override;
  void set_now_us(int64_t t) override { now_us_ = t; }
  const char* name() const override { return "cot"; }
  const exports::CotOutput& cot() const { return cot_; }

 private:
  exports::CotOutput cot_;
  int64_t now_us_ = 0;
  bool have_last_ = false;
  PoseReport last_;
};

}  // namespace hips::device
