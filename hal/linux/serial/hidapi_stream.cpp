#include "hal/linux/serial/hidapi_stream.hpp"

#include <hidapi.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <cwchar>
#include <mutex>
#include <utility>

namespace hips::hal {
namespace {

constexpr std::size_t kMaxReport = 1024;

// hid_init() is not thread-safe and must run once per process.
bool ensure_hid_init() {
  static std::once_flag once;
  static int result = -1;
  std::call_once(once, [] { result = hid_init(); });
  return result == 0;
}

// hidapi reports errors as wide strings; keep ASCII, replace the rest.
std::string narrow(const wchar_t* w) {
  std::string out;
  if (w == nullptr) return out;
  for (; *w != L'\0'; ++w) {
    const wchar_t c = *w;
    out.push_back(c >= 0x20 && c < 0x7F ? static_cast<char>(c) : '?');
  }
  return out;
}

}  // namespace

HidapiStream::HidapiStream(HidSettings settings) : settings_(std::move(settings)) {}

HidapiStream::~HidapiStream() { close(); }

std::string HidapiStream::describe() const {
  if (!settings_.path.empty()) return settings_.path;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%04x:%04x", settings_.vid, settings_.pid);
  return buf;
}

void HidapiStream::close() {
  if (dev_ != nullptr) {
    hid_close(dev_);
    dev_ = nullptr;
  }
}

bool HidapiStream::reopen() {
  close();
  if (settings_.report_size == 0 || settings_.report_size + 1 > kMaxReport) {
    error_ = "hid " + describe() + ": report_size out of range";
    ++counters_.open_failures;
    return false;
  }
  if (!ensure_hid_init()) {
    error_ = "hid_init failed";
    ++counters_.open_failures;
    return false;
  }
  if (!settings_.path.empty()) {
    dev_ = hid_open_path(settings_.path.c_str());
  } else if (settings_.vid != 0) {
    dev_ = hid_open(settings_.vid, settings_.pid, nullptr);
  } else {
    error_ = "hid: neither path nor vid:pid given";
    ++counters_.open_failures;
    return false;
  }
  if (dev_ == nullptr) {
    const std::string why = narrow(hid_error(nullptr));
    error_ = "hid open " + describe() + ": " + (why.empty() ? "device not found" : why);
    ++counters_.open_failures;
    return false;
  }
  error_.clear();
  ++counters_.opens;
  return true;
}

IoResult HidapiStream::hang_up(const char* what) {
  error_ = std::string(what) + " " + describe() + ": " + narrow(hid_error(dev_));
  ++counters_.hangups;
  close();
  return {IoStatus::kClosed, 0};
}

IoResult HidapiStream::read(uint8_t* buf, std::size_t max, int timeout_ms) {
  if (dev_ == nullptr) return {IoStatus::kClosed, 0};
  std::array<unsigned char, kMaxReport> report{};
  const std::size_t want = settings_.report_size + (settings_.numbered_reports ? 1 : 0);
  const int n = hid_read_timeout(dev_, report.data(), want, timeout_ms < 0 ? 0 : timeout_ms);
  if (n < 0) return hang_up("hid_read");
  if (n == 0) return {IoStatus::kTimeout, 0};
  std::size_t off = settings_.numbered_reports ? 1 : 0;
  std::size_t len = static_cast<std::size_t>(n);
  if (len <= off) return {IoStatus::kTimeout, 0};
  len -= off;
  if (len > max) len = max;  // the caller's buffer bounds it; a report is never split
  std::memcpy(buf, report.data() + off, len);
  ++counters_.reports_in;
  return {IoStatus::kOk, len};
}

IoResult HidapiStream::write(const uint8_t* buf, std::size_t len) {
  if (dev_ == nullptr) return {IoStatus::kClosed, 0};
  if (len > settings_.report_size) {
    error_ = "hid_write " + describe() + ": message longer than one report";
    return {IoStatus::kError, 0};
  }
  // The first byte of hid_write's buffer is always the report ID (0 for unnumbered reports),
  // so a 64-byte report takes 65 bytes.
  std::array<unsigned char, kMaxReport> report{};
  report[0] = settings_.numbered_reports ? settings_.report_id : 0x00;
  std::memcpy(report.data() + 1, buf, len);
  const int n = hid_write(dev_, report.data(), settings_.report_size + 1);
  if (n < 0) return hang_up("hid_write");
  ++counters_.reports_out;
  return {IoStatus::kOk, len};
}

}  // namespace hips::hal
