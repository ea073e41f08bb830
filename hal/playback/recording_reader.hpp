// Reader of the recording format (shared/spec/formats.md section 1).
// Streams the file row by row with a fixed line buffer; a damaged row is reported with its line
// number and skipped, never fatal. acc and gyr rows of one timestamp are merged into one
// ImuSample. The reader fails (ok() == false after open) only when the file cannot be read or
// declares an unsupported version; "nothing usable" is judged by the caller from the counters.
#pragma once

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "hal/input_event.hpp"

namespace hips::hal {

/// Counters of what the reader met. Every row of the file lands in exactly one of them
/// (besides comments and the column line).
struct RecordingStats {
  long rows_ok = 0;          ///< data rows accepted
  long rows_bad = 0;         ///< malformed rows (reported and skipped)
  long rows_backwards = 0;   ///< rows whose t_us is earlier than the previous accepted row
  long rows_unknown_kind = 0;///< rows of a kind this reader does not know (skipped)
  long imu_samples = 0, acc_rows = 0, gyr_rows = 0, mag_rows = 0, tag_rows = 0, evt_rows = 0;
  int64_t first_t_us = 0, last_t_us = 0;
  bool truncated_last_line = false;  ///< the file ended in the middle of a row (power cut)
};

class RecordingReader final : public EventSource {
 public:
  /// Opens `path`. Problems are written to `diag` (may be nullptr) as "path:line: reason".
  /// max_reported limits the per-row messages (the counters always count everything).
  explicit RecordingReader(std::string path, std::FILE* diag = stderr, int max_reported = 20);
  ~RecordingReader() override;
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;

  /// False when the file could not be opened or is not a hips recording of a known version;
  /// error() then says why, naming the file.
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }

  /// Metadata from the `# key: value` lines of the header, in file order.
  const std::vector<std::pair<std::string, std::string>>& metadata() const { return meta_; }
  /// The value of a metadata key, or nullptr.
  const std::string* meta(const std::string& key) const;

  bool next(InputEvent& out) override;
  const RecordingStats& stats() const { return stats_; }
  const std::string& path() const { return path_; }
  /// Fraction of the file read so far (0..1), for a progress indicator.
  double progress() const;

  /// Writes the end-of-file summary of skipped rows to diag (called once by the user).
  void report_summary() const;

 private:
  enum class Kind : uint8_t { kAcc, kGyr, kMag, kTag, kEvt };
  struct Row {
    Kind kind;
    int64_t t_us;
    Vec3 v;
    TagRead tag;
    Annotation note;
    long line = 0;
  };
  bool read_header();
  bool read_row(Row& row);  ///< next accepted data row (time order checked); false at the end
  bool raw_next(Row& row);  ///< next well-formed row, time order not checked
  bool parse_fields(char* line, long line_no, Row& row);
  void accept(const Row& row);
  void bad_row(long line_no, const char* why);
  void push(const InputEvent& e);
  void flush_pending();

  std::string path_;
  std::FILE* f_ = nullptr;
  std::FILE* diag_;
  int max_reported_;
  int reported_ = 0;
  bool ok_ = false;
  std::string error_;
  std::vector<std::pair<std::string, std::string>> meta_;
  RecordingStats stats_;
  long line_no_ = 0;
  long file_size_ = 0;
  bool have_prev_t_ = false;
  int64_t prev_t_ = 0;
  std::vector<char> line_;  ///< sized once at open
  // Peeked first data row (read while scanning the header).
  bool have_peek_ = false;
  Row peek_{};
  // Merge of acc+gyr rows sharing a timestamp.
  bool have_pending_ = false;
  ImuSample pending_;
  // Output queue: at most two events become ready per input row.
  InputEvent queue_[2];
  int queue_head_ = 0, queue_size_ = 0;
};

}  // namespace hips::hal
