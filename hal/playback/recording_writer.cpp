#include "hal/playback/recording_writer.hpp"

#include <cerrno>
#include <charconv>
#include <cstring>
#include <unistd.h>

namespace hips::hal {
namespace {

// Round-trips a value through the text form the writer uses.
double round_trip(double v, int decimals) {
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  double out = v;
  if (n > 0) std::from_chars(buf, buf + n, out);
  return out;
}

constexpr int kAccDecimals = 5;
constexpr int kGyrDecimals = 6;
constexpr int kMagDecimals = 3;

}  // namespace

RecordingWriter::~RecordingWriter() { close(); }

bool RecordingWriter::open(const std::string& path,
                           const std::vector<std::pair<std::string, std::string>>& meta,
                           std::string* err) {
  close();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    if (err) *err = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  owned_ = true;
  if (!attach(f, meta)) {
    if (err) *err = path + ": write failed: " + std::strerror(errno);
    return false;
  }
  return true;
}

bool RecordingWriter::attach(std::FILE* f,
                             const std::vector<std::pair<std::string, std::string>>& meta) {
  f_ = f;
  failed_ = false;
  rows_ = 0;
  std::string head = "# hips-recording 1\n";
  for (const auto& kv : meta) head += "# " + kv.first + ": " + kv.second + "\n";
  head += "t_us,kind,v1,v2,v3\n";
  return put(head.data(), static_cast<int>(head.size()));
}

bool RecordingWriter::put(const char* buf, int n) {
  if (!f_ || failed_ || n < 0) return false;
  if (std::fwrite(buf, 1, static_cast<std::size_t>(n), f_) != static_cast<std::size_t>(n)) {
    failed_ = true;
    return false;
  }
  return true;
}

bool RecordingWriter::write_imu(const ImuSample& s) {
  char buf[256];
  int n = 0;
  if (s.has_acc)
    n += std::snprintf(buf, sizeof buf, "%lld,acc,%.*f,%.*f,%.*f\n",
                       static_cast<long long>(s.t_us), kAccDecimals, s.acc.x(), kAccDecimals,
                       s.acc.y(), kAccDecimals, s.acc.z());
  if (s.has_gyr)
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n),
                       "%lld,gyr,%.*f,%.*f,%.*f\n", static_cast<long long>(s.t_us), kGyrDecimals,
                       s.gyr.x(), kGyrDecimals, s.gyr.y(), kGyrDecimals, s.gyr.z());
  ++rows_;
  return put(buf, n);
}

bool RecordingWriter::write_mag(const MagSample& s) {
  char buf[128];
  const int n = std::snprintf(buf, sizeof buf, "%lld,mag,%.*f,%.*f,%.*f\n",
                              static_cast<long long>(s.t_us), kMagDecimals, s.mag.x(),
                              kMagDecimals, s.mag.y(), kMagDecimals, s.mag.z());
  ++rows_;
  return put(buf, n);
}

bool RecordingWriter::write_tag(const TagRead& r) {
  char rssi[32] = "";
  char ant[16] = "";
  if (std::isfinite(r.rssi_dbm)) std::snprintf(rssi, sizeof rssi, "%.1f", r.rssi_dbm);
  if (r.antenna >= 0) std::snprintf(ant, sizeof ant, "%d", r.antenna);
  char buf[256];
  const int n = std::snprintf(buf, sizeof buf, "%lld,tag,%s,%s,%s\n",
                              static_cast<long long>(r.t_us), r.epc.hex.data(), rssi, ant);
  ++rows_;
  return put(buf, n);
}

bool RecordingWriter::write_note(const Annotation& a) {
  char buf[160];
  const int n = std::snprintf(buf, sizeof buf, "%lld,evt,%s,,\n", static_cast<long long>(a.t_us),
                              a.label.data());
  ++rows_;
  return put(buf, n);
}

bool RecordingWriter::flush(bool durable) {
  if (!f_ || failed_) return false;
  if (std::fflush(f_) != 0) {
    failed_ = true;
    return false;
  }
  if (durable && ::fsync(fileno(f_)) != 0 && errno != EINVAL) {
    failed_ = true;
    return false;
  }
  return true;
}

void RecordingWriter::close() {
  if (f_) {
    std::fflush(f_);
    if (owned_) std::fclose(f_);
  }
  f_ = nullptr;
  owned_ = false;
}

ImuSample RecordingWriter::quantize(const ImuSample& s) {
  ImuSample q = s;
  for (int i = 0; i < 3; ++i) {
    q.acc[i] = round_trip(s.acc[i], kAccDecimals);
    q.gyr[i] = round_trip(s.gyr[i], kGyrDecimals);
  }
  return q;
}

MagSample RecordingWriter::quantize(const MagSample& s) {
  MagSample q = s;
  for (int i = 0; i < 3; ++i) q.mag[i] = round_trip(s.mag[i], kMagDecimals);
  return q;
}

}  // namespace hips::hal
