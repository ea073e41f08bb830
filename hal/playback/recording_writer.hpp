// Writer of the recording format (shared/spec/formats.md section 1).
// Values are written with fixed decimals (acc 1e-5 m/s^2, gyr 1e-6 rad/s, mag 1e-3 uT).
// quantize() applies exactly that rounding, so a live loop can feed the estimator the very values
// it logged and a replay of the log reproduces the live track byte for byte.
#pragma once

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "firmware/estimation/types.hpp"

namespace hips::hal {

class RecordingWriter {
 public:
  RecordingWriter() = default;
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Creates `path` and writes the header with the given metadata. False (with *err) on failure.
  bool open(const std::string& path, const std::vector<std::pair<std::string, std::string>>& meta,
            std::string* err);
  /// Writes to an already open stream (not closed by this object).
  bool attach(std::FILE* f, const std::vector<std::pair<std::string, std::string>>& meta);

  bool write_imu(const ImuSample& s);
  bool write_mag(const MagSample& s);
  bool write_tag(const TagRead& r);
  bool write_note(const Annotation& n);
  /// fflush (and fsync when `durable`); false once any write failed (disk full, I/O error).
  bool flush(bool durable);
  void close();
  bool failed() const { return failed_; }
  long rows() const { return rows_; }

  /// Rounds a sample to what the writer stores, so that live and replayed inputs agree.
  static ImuSample quantize(const ImuSample& s);
  static MagSample quantize(const MagSample& s);

 private:
  bool put(const char* buf, int n);
  std::FILE* f_ = nullptr;
  bool owned_ = false;
  bool failed_ = false;
  long rows_ = 0;
};

}  // namespace hips::hal
