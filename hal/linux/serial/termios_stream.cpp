#include "hal/linux/serial/termios_stream.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace hips::hal {
namespace {

bool to_speed(int baud, speed_t& out) {
  struct Entry {
    int baud;
    speed_t speed;
  };
  static constexpr Entry kTable[] = {
      {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},
      {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
      {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},
      {921600, B921600},   {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
      {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000}, {3500000, B3500000},
      {4000000, B4000000},
  };
  for (const Entry& e : kTable) {
    if (e.baud == baud) {
      out = e.speed;
      return true;
    }
  }
  return false;
}

// Errors that mean the tty is gone for good (USB unplug, pty master closed, modem hang-up).
bool is_vanished(int err) { return err == EIO || err == ENXIO || err == ENODEV || err == EBADF; }

}  // namespace

TermiosStream::TermiosStream(SerialSettings settings) : settings_(std::move(settings)) {}

TermiosStream::~TermiosStream() { close(); }

bool TermiosStream::baud_supported(int baud) {
  speed_t s{};
  return to_speed(baud, s);
}

void TermiosStream::fail(const char* what, int err) {
  error_ = std::string(what) + " " + settings_.path + ": " + std::strerror(err);
}

IoResult TermiosStream::hang_up(const char* what, int err) {
  ++counters_.hangups;
  if (err != 0) {
    fail(what, err);
  } else {
    error_ = std::string(what) + " " + settings_.path + ": device hung up";
  }
  close();
  return {IoStatus::kClosed, 0};
}

void TermiosStream::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

bool TermiosStream::reopen() {
  close();
  speed_t speed{};
  if (!to_speed(settings_.baud, speed)) {
    error_ = "open " + settings_.path + ": unsupported baud rate " + std::to_string(settings_.baud);
    ++counters_.open_failures;
    return false;
  }
  // O_NONBLOCK also keeps open() from waiting for carrier on modem-control ttys.
  const int fd = ::open(settings_.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    fail("open", errno);
    ++counters_.open_failures;
    return false;
  }
  termios tio{};
  if (tcgetattr(fd, &tio) < 0) {
    fail("tcgetattr", errno);  // ENOTTY: the path is not a terminal
    ::close(fd);
    ++counters_.open_failures;
    return false;
  }
  cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS | PARENB | CSIZE);
  tio.c_cflag |= static_cast<tcflag_t>(CS8 | CLOCAL | CREAD);
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (cfsetispeed(&tio, speed) < 0 || cfsetospeed(&tio, speed) < 0 ||
      tcsetattr(fd, TCSANOW, &tio) < 0) {
    fail("tcsetattr", errno);
    ::close(fd);
    ++counters_.open_failures;
    return false;
  }
  if (settings_.exclusive) {
    // Advisory: a second HIPS process on the same reader would steal half the frames.
    (void)ioctl(fd, TIOCEXCL);
  }
  tcflush(fd, TCIOFLUSH);
  fd_ = fd;
  baud_ = settings_.baud;
  error_.clear();
  ++counters_.opens;
  return true;
}

bool TermiosStream::set_baud(int baud) {
  speed_t speed{};
  termios tio{};
  if (fd_ < 0 || !to_speed(baud, speed)) return false;
  // Let queued bytes leave at the old rate (a command the peer answers before switching).
  (void)tcdrain(fd_);
  if (tcgetattr(fd_, &tio) < 0 || cfsetispeed(&tio, speed) < 0 || cfsetospeed(&tio, speed) < 0 ||
      tcsetattr(fd_, TCSANOW, &tio) < 0) {
    fail("set baud", errno);
    return false;
  }
  tcflush(fd_, TCIFLUSH);  // what arrived at the old rate is noise at the new one
  baud_ = baud;
  return true;
}

IoResult TermiosStream::read(uint8_t* buf, std::size_t max, int timeout_ms) {
  if (fd_ < 0) return {IoStatus::kClosed, 0};
  if (max == 0) return {IoStatus::kOk, 0};
  pollfd p{fd_, POLLIN, 0};
  int r = 0;
  do {
    r = ::poll(&p, 1, timeout_ms < 0 ? 0 : timeout_ms);
  } while (r < 0 && errno == EINTR);
  if (r < 0) {
    ++counters_.read_errors;
    fail("poll", errno);
    return {IoStatus::kError, 0};
  }
  if (r == 0) return {IoStatus::kTimeout, 0};
  if ((p.revents & POLLNVAL) != 0) return hang_up("poll", EBADF);
  // Drain what is there first: a device that hangs up right after sending its last frame
  // still delivers those bytes.
  ssize_t got = 0;
  do {
    got = ::read(fd_, buf, max);
  } while (got < 0 && errno == EINTR);
  if (got > 0) {
    counters_.bytes_in += static_cast<uint64_t>(got);
    return {IoStatus::kOk, static_cast<std::size_t>(got)};
  }
  if (got == 0) return hang_up("read", 0);  // EOF on a tty = hang-up
  const int err = errno;
  if (err == EAGAIN || err == EWOULDBLOCK) {
    if ((p.revents & (POLLHUP | POLLERR)) != 0) return hang_up("poll", 0);
    return {IoStatus::kTimeout, 0};
  }
  if (is_vanished(err)) return hang_up("read", err);
  ++counters_.read_errors;
  fail("read", err);
  return {IoStatus::kError, 0};
}

IoResult TermiosStream::write(const uint8_t* buf, std::size_t len) {
  if (fd_ < 0) return {IoStatus::kClosed, 0};
  std::size_t done = 0;
  while (done < len) {
    const ssize_t n = ::write(fd_, buf + done, len - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    const int err = errno;
    if (n < 0 && err == EINTR) continue;
    if (n < 0 && (err == EAGAIN || err == EWOULDBLOCK)) {
      pollfd p{fd_, POLLOUT, 0};
      int r = 0;
      do {
        r = ::poll(&p, 1, settings_.write_timeout_ms);
      } while (r < 0 && errno == EINTR);
      if (r > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) return hang_up("write", 0);
      if (r > 0) continue;
      ++counters_.write_errors;
      error_ = "write " + settings_.path + ": timed out";
      counters_.bytes_out += done;
      return {IoStatus::kTimeout, done};
    }
    if (n < 0 && is_vanished(err)) return hang_up("write", err);
    ++counters_.write_errors;
    fail("write", n < 0 ? err : EIO);
    counters_.bytes_out += done;
    return {IoStatus::kError, done};
  }
  counters_.bytes_out += done;
  return {IoStatus::kOk, done};
}

}  // namespace hips::hal
