// USB HID vendor-report device (hidapi 0.13, hidraw backend) as a message-oriented ByteStream:
// one read() = one input report, one write() = one output report.
#pragma once

#include <cstdint>
#include <string>

#include "hal/byte_stream.hpp"

struct hid_device_;  // hidapi's opaque handle (hid_device)

namespace hips::hal {

/// Which device to open and how its reports look.
struct HidSettings {
  std::string path;               ///< "/dev/hidrawN" (hid_open_path); if empty, vid:pid is used
  uint16_t vid = 0;               ///< e.g. 0x0E6A (Fongwah UHF-U1-CU-71)
  uint16_t pid = 0;               ///< e.g. 0x0317
  std::size_t report_size = 64;   ///< payload bytes of one report, without the report ID
  bool numbered_reports = false;  ///< true if the descriptor uses report IDs
  uint8_t report_id = 0;  ///< output report ID when numbered (0x00 is sent for unnumbered ones)
};

/// Counters of one HID stream.
struct HidCounters {
  uint64_t opens = 0;
  uint64_t open_failures = 0;
  uint64_t hangups = 0;  ///< hid_read/hid_write returned -1 (the hidraw node is gone or broken)
  uint64_t reports_in = 0;
  uint64_t reports_out = 0;
};

/// hidapi device. read() returns the report payload (report ID stripped for numbered reports);
/// write() prefixes the report ID and zero-pads to report_size. Constructor does no I/O.
class HidapiStream final : public ByteStream {
 public:
  explicit HidapiStream(HidSettings settings);
  ~HidapiStream() override;
  HidapiStream(const HidapiStream&) = delete;
  HidapiStream& operator=(const HidapiStream&) = delete;

  [[nodiscard]] IoResult read(uint8_t* buf, std::size_t max, int timeout_ms) override;
  /// len must be <= report_size (longer messages are split by the codec): kError otherwise.
  [[nodiscard]] IoResult write(const uint8_t* buf, std::size_t len) override;
  bool is_open() const override { return dev_ != nullptr; }
  bool reopen() override;
  void close() override;
  const char* last_error() const override { return error_.c_str(); }

  const HidSettings& settings() const { return settings_; }
  const HidCounters& counters() const { return counters_; }

 private:
  IoResult hang_up(const char* what);
  std::string describe() const;

  HidSettings settings_;
  HidCounters counters_;
  hid_device_* dev_ = nullptr;
  std::string error_;
};

}  // namespace hips::hal
