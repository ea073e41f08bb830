// Writer of the recording format (docs/formats.md section 1).
// Values are written with fixed decimals (acc 1e-5 m/s^2, gyr 1e-6 rad/s, mag 1e-3 uT), each
// formatted once (std::to_chars, lengths checked). The row formatters also return the value the
// text denotes, so a live loop feeds the estimator the very values it logged and a replay of the
// log reproduces the live track byte for byte. Any finite double is written exactly to its
// decimals (|x| up to 1.8e308); NaN and infinity are refused (nothing is written).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "base/types.hpp"

namespace hips::hal {

/// The longest row (or acc+gyr pair of rows) a format_*_row function writes.
inline constexpr std::size_t kMaxRowBytes = 2048;

/// Writes v with `decimals` (0..9) fixed decimals into [out, out+room); returns the length or 0
/// when v is not finite or the text does not fit. *denoted: the double the text reads back as.
std::size_t format_fixed(double v, int decimals, char* out, std::size_t room, double* denoted);

/// The acc and gyr rows of s (the ones it has). *as_written: s with the values the text denotes.
/// 0 (nothing usable) when a value is not finite or buf is too small.
std::size_t format_imu_rows(const ImuSample& s, char* buf, std::size_t size, ImuSample* as_written);
std::size_t format_mag_row(const MagSample& s, char* buf, std::size_t size, MagSample* as_written);
std::size_t format_tag_row(const TagRead& r, char* buf, std::size_t size, TagRead* as_written);
std::size_t format_note_row(const Annotation& a, char* buf, std::size_t size);
/// `t_us,tmp,<chip>,<celsius>,` (chip "imu" or "mag", 2 decimals); 0 when not finite.
std::size_t format_temperature_row(int64_t t_us, const char* chip, double celsius, char* buf,
                                   std::size_t size);
/// The header: magic line, one `# key: value` line per entry, the column line.
std::string recording_header(const std::vector<std::pair<std::string, std::string>>& meta);

/// The rows above on a stdio stream (tools, tests; the unit writes through firmware/device).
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

  /// False when the stream failed or a value is not finite (then nothing is written).
  bool write_imu(const ImuSample& s);
  bool write_mag(const MagSample& s);
  bool write_tag(const TagRead& r);
  bool write_note(const Annotation& n);
  /// fflush (and fsync when `durable`); false once any write failed (disk full, I/O error).
  bool flush(bool durable);
  void close();
  bool failed() const { return failed_; }
  long rows() const { return rows_; }

  /// Rounds a sample to what the writer stores, so that live and replayed inputs agree
  /// (a value that cannot be written is returned unchanged).
  static ImuSample quantize(const ImuSample& s);
  static MagSample quantize(const MagSample& s);

 private:
  bool put(const char* buf, std::size_t n);
  bool put_row(const char* buf, std::size_t n);
  std::FILE* f_ = nullptr;
  bool owned_ = false;
  bool failed_ = false;
  long rows_ = 0;
};

}  // namespace hips::hal
