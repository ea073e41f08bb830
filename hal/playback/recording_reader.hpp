// Reader of the recording format (docs/formats.md section 1).
// Streams the file through one fixed buffer (sized at open, rows found with memchr, numbers
// parsed in place); a damaged row is reported with its line number and skipped, never fatal.
// acc and gyr rows of one timestamp are merged into one ImuSample; an exact repeat of a row at
// the same timestamp is dropped and counted, and so is a second acc/gyr/mag row of a timestamp
// with other values (the first is kept). `tmp` rows (chip temperatures) are known and ignored.
// A UTF-8 byte order mark before the first line is skipped. The reader fails (ok() == false
// after open) only when the file cannot be read, declares an unsupported version or is no
// recording at all (no header line and no readable row near its start); "nothing usable" is
// judged by the caller from the counters.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hal/input_event.hpp"

namespace hips::hal {

/// Counters of what the reader met. Every row of the file lands in exactly one of them
/// (besides comments and the column line).
struct RecordingStats {
  long rows_ok = 0;            ///< data rows accepted
  long rows_bad = 0;           ///< malformed rows (reported and skipped)
  long rows_backwards = 0;     ///< rows whose t_us is earlier than the previous accepted row
  long rows_unknown_kind = 0;  ///< rows of a kind this reader does not know (skipped)
  long rows_duplicate = 0;     ///< exact repeats of a row of the same t_us (dropped)
  long rows_conflicting = 0;   ///< a second acc/gyr/mag row of one t_us with other values (dropped)
  long rows_merged_late = 0;   ///< acc/gyr rows that completed their sample across other lines
  long imu_samples = 0, acc_rows = 0, gyr_rows = 0, mag_rows = 0, tag_rows = 0, evt_rows = 0;
  long tmp_rows = 0;  ///< chip temperature rows (known, not used by the estimator)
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
  enum class Kind : uint8_t { kAcc, kGyr, kMag, kTag, kEvt, kTmp };
  struct Row {
    Kind kind;
    int64_t t_us;
    Vec3 v;
    TagRead tag;
    Annotation note;
    long line = 0;
  };
  enum class Line : uint8_t { kOk, kTooLong, kCutAtEnd, kEnd };
  /// The next line without its '\n' (valid until the next call); refills the buffer as needed.
  Line next_line(std::string_view& line);
  bool refill();
  bool looks_like_recording();
  bool read_header();
  bool read_row(Row& row);  ///< next accepted data row (time order checked); false at the end
  bool raw_next(Row& row);  ///< next well-formed row, time order not checked
  bool parse_sensor_row(std::string_view line, long line_no, Row& row);  ///< unit-written rows
  /// Any row, field by field (the general reader): false, counted and reported, when refused.
  bool parse_fields(std::string_view line, long line_no, Row& row);
  static constexpr int kMaxFields = 5;
  bool parse_vector_fields(const std::string_view (&f)[kMaxFields], int n, long line_no, Row& row);
  bool parse_tag_fields(const std::string_view (&f)[kMaxFields], int n, long line_no, Row& row);
  bool parse_temperature_fields(const std::string_view (&f)[kMaxFields], int n, long line_no,
                                Row& row);
  bool refuse(long line_no, const char* why);  ///< counts a bad row, reports it; false
  bool is_repeat(const Row& row);  ///< counts and reports a duplicate or conflicting row
  void accept(const Row& row);
  void bad_row(long line_no, const char* why);
  bool emit_pending(InputEvent& out);  ///< false when no sample is pending
  void begin_pending(const Row& row);
  bool merge_into_pending(const Row& row);
  static void write_event(const Row& row, InputEvent& e);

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
  std::vector<char> buf_;  ///< sized once at open; [pos_, end_) not yet consumed
  std::size_t pos_ = 0, end_ = 0;
  long buf_offset_ = 0;  ///< file offset of buf_[0]
  bool eof_ = false;
  // Rows accepted at prev_t_, to recognise repeats: the sensor rows' values and the last few
  // tag reads and annotations.
  static constexpr int kSameTimeKept = 8;
  bool seen_sensor_[3] = {false, false, false};
  Vec3 seen_value_[3];
  Row seen_other_[kSameTimeKept];
  int seen_others_ = 0;
  long pending_line_ = 0;  ///< line of the row that began the pending sample
  // Peeked first data row (read while scanning the header).
  bool have_peek_ = false;
  Row peek_{};
  Row row_{};  ///< the row being read
  // Merge of acc+gyr rows sharing a timestamp.
  bool have_pending_ = false;
  ImuSample pending_;
  // At most two events become ready per input row: the second waits here.
  bool have_deferred_ = false;
  InputEvent deferred_;
};

}  // namespace hips::hal
