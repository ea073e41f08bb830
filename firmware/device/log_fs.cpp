#include "firmware/device/log_fs.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <ctime>

namespace hips::device {

int PosixLogFs::make_dirs(const std::string& dir) {
  std::string cur;
  for (std::size_t i = 0; i <= dir.size(); ++i) {
    if ((i == dir.size() || dir[i] == '/') && !cur.empty() && ::mkdir(cur.c_str(), 0750) != 0 &&
        errno != EEXIST)
      return errno;
    if (i < dir.size()) cur += dir[i];
  }
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) return errno;
  return S_ISDIR(st.st_mode) ? 0 : ENOTDIR;
}

int PosixLogFs::create(const std::string& path, int* handle) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
  if (fd < 0) return errno;
  *handle = fd;
  return 0;
}

int PosixLogFs::write(int handle, const char* p, std::size_t n, std::size_t* written) {
  *written = 0;
  while (*written < n) {
    const ssize_t r = ::write(handle, p + *written, n - *written);
    if (r < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (r == 0) return EIO;
    *written += static_cast<std::size_t>(r);
  }
  return 0;
}

int PosixLogFs::sync(int handle) {
  // EINVAL: the file cannot be synced (a pipe, /dev/null): nothing to make durable.
  return ::fdatasync(handle) == 0 || errno == EINVAL ? 0 : errno;
}

int PosixLogFs::close(int handle) { return ::close(handle) == 0 ? 0 : errno; }

int PosixLogFs::list(const std::string& dir, std::vector<Entry>* out) {
  out->clear();
  DIR* d = ::opendir(dir.c_str());
  if (!d) return errno;
  while (const dirent* e = ::readdir(d)) {
    struct stat st {};
    const std::string path = dir + "/" + e->d_name;
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
    out->push_back(
        {e->d_name, static_cast<int64_t>(st.st_mtime), static_cast<int64_t>(st.st_size)});
  }
  ::closedir(d);
  return 0;
}

int PosixLogFs::remove(const std::string& path) { return ::unlink(path.c_str()) == 0 ? 0 : errno; }

int64_t PosixLogFs::free_bytes(const std::string& dir) {
  struct statvfs s {};
  if (::statvfs(dir.c_str(), &s) != 0) return -1;
  return static_cast<int64_t>(s.f_bavail) * static_cast<int64_t>(s.f_frsize);
}

int64_t PosixLogFs::now_s() { return static_cast<int64_t>(std::time(nullptr)); }

}  // namespace hips::device
