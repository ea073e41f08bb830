// The file system under the unit's logs, as the I/O thread uses it: one small interface so tests
// put a slow, full, read-only or vanishing disk behind it (tests/device), and PosixLogFs for the
// unit. Every call may block (it runs on the I/O thread only, never on the loop's).
// Errors are returned as errno values (0 = success).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hips::device {

class LogFs {
 public:
  struct Entry {
    std::string name;     ///< file name inside the folder
    int64_t mtime_s = 0;  ///< last modification, CLOCK_REALTIME seconds
    int64_t bytes = 0;
  };
  virtual ~LogFs() = default;
  /// Creates dir and its parents (as mkdir -p); 0 when it exists as a folder afterwards.
  virtual int make_dirs(const std::string& dir) = 0;
  /// Creates path for writing, never over an existing file (EEXIST). *handle on success.
  virtual int create(const std::string& path, int* handle) = 0;
  /// Writes up to n bytes; *written gets how many went out (also on failure).
  virtual int write(int handle, const char* p, std::size_t n, std::size_t* written) = 0;
  virtual int sync(int handle) = 0;  ///< fdatasync
  virtual int close(int handle) = 0;
  /// Regular files of dir.
  virtual int list(const std::string& dir, std::vector<Entry>* out) = 0;
  virtual int remove(const std::string& path) = 0;
  /// Bytes available to an unprivileged writer in dir's file system; -1 unknown.
  virtual int64_t free_bytes(const std::string& dir) = 0;
  /// CLOCK_REALTIME seconds (the ages of retention).
  virtual int64_t now_s() = 0;
};

/// The real thing: open(O_EXCL)/write/fdatasync/close, readdir, statvfs.
class PosixLogFs final : public LogFs {
 public:
  int make_dirs(const std::string& dir) override;
  int create(const std::string& path, int* handle) override;
  int write(int handle, const char* p, std::size_t n, std::size_t* written) override;
  int sync(int handle) override;
  int close(int handle) override;
  int list(const std::string& dir, std::vector<Entry>* out) override;
  int remove(const std::string& path) override;
  int64_t free_bytes(const std::string& dir) override;
  int64_t now_s() override;
};

}  // namespace hips::device
