#include "firmware/exports/ulog_writer.hpp"

#include <array>
#include <cerrno>
#include <cstring>

#include "base/parse.hpp"

namespace hips::exports {
namespace {

constexpr const char* kFormat =
    "hips_estimator_state:uint64_t timestamp;float[4] q;float[3] gyro_bias;float[2] pos;"
    "float heading;float[3] att_var;float[3] bias_var;float[3] pos_cov;float acc_gate;"
    "float mag_gate;float tag_gate;float step_len;uint32_t steps;uint8_t activity;"
    "uint8_t flags;";

/// Little-endian fields into a fixed buffer; what does not fit is not written and clears ok().
class Packer {
 public:
  Packer(uint8_t* p, std::size_t cap) : p_(p), cap_(cap) {}
  template <std::size_t N>
  explicit Packer(std::array<uint8_t, N>& a) : Packer(a.data(), N) {}
  void u8(uint8_t v) {
    if (n_ < cap_)
      p_[n_++] = v;
    else
      ok_ = false;
  }
  void u16(uint16_t v) {
    for (int i = 0; i < 2; ++i) u8(static_cast<uint8_t>(v >> (8 * i)));
  }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<uint8_t>(v >> (8 * i)));
  }
  void u64(uint64_t v) {
    for (int i = 0; i < 8; ++i) u8(static_cast<uint8_t>(v >> (8 * i)));
  }
  void f32(float v) {
    uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    u32(bits);
  }
  void bytes(const void* d, std::size_t n) {
    if (n > cap_ - n_) {
      ok_ = false;
      return;
    }
    if (n > 0) std::memcpy(p_ + n_, d, n);
    n_ += n;
  }
  std::size_t size() const { return n_; }
  bool ok() const { return ok_; }

 private:
  uint8_t* p_;
  std::size_t cap_;
  std::size_t n_ = 0;
  bool ok_ = true;
};

}  // namespace

UlogWriter::~UlogWriter() { close(); }

bool UlogWriter::put(const void* data, std::size_t n) {
  if (std::fwrite(data, 1, n, f_) != n) {
    ++io_errors_;
    return false;
  }
  return true;
}

bool UlogWriter::message(char type, const uint8_t* payload, std::size_t n) {
  uint8_t hdr[3] = {static_cast<uint8_t>(n & 0xFF), static_cast<uint8_t>(n >> 8),
                    static_cast<uint8_t>(type)};
  return put(hdr, 3) && put(payload, n);
}

bool UlogWriter::open(const std::string& path, uint64_t start_us, const UlogOptions& opt,
                      std::string& error) {
  close();
  io_errors_ = 0;
  f_ = std::fopen(path.c_str(), "wb");
  if (f_ == nullptr) {
    error = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  file_buf_.assign(64 * 1024, '\0');
  std::setvbuf(f_, file_buf_.data(), _IOFBF, file_buf_.size());

  uint8_t header[16] = {0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35, 0x01};
  for (int i = 0; i < 8; ++i) header[8 + i] = static_cast<uint8_t>(start_us >> (8 * i));
  bool ok = put(header, sizeof header);

  uint8_t flags[40] = {};  // compat[8], incompat[8], appended_offsets[3]: nothing set
  ok = ok && message('B', flags, sizeof flags);

  auto info = [&](const std::string& key_decl, const void* value, std::size_t n) {
    if (key_decl.size() > 255 || 1 + key_decl.size() + n > msg_.size()) {
      error = "info " + base::quote(key_decl) + " too long";
      return false;
    }
    Packer p(msg_);
    p.u8(static_cast<uint8_t>(key_decl.size()));
    p.bytes(key_decl.data(), key_decl.size());
    p.bytes(value, n);
    return p.ok();
  };
  auto info_string = [&](const std::string& key, const std::string& value) {
    const std::string decl = "char[" + std::to_string(value.size()) + "] " + key;
    if (!info(decl, value.data(), value.size())) return false;
    return message('I', msg_.data(), 1 + decl.size() + value.size());
  };
  ok = ok && info_string("sys_name", opt.sys_name);
  if (!opt.ver_sw.empty()) ok = ok && info_string("ver_sw", opt.ver_sw);
  for (const auto& kv : opt.info) ok = ok && info_string(kv.first, kv.second);
  for (const auto& kv : opt.params) {
    const std::string decl = "float " + kv.first;
    uint8_t v[4];
    Packer pv(v, sizeof v);
    pv.f32(kv.second);
    ok = ok && info(decl, v, 4) && message('P', msg_.data(), 1 + decl.size() + 4);
  }

  const std::size_t flen = std::strlen(kFormat);
  ok = ok && message('F', reinterpret_cast<const uint8_t*>(kFormat), flen);

  Packer a(msg_);
  a.u8(0);   // multi_id
  a.u16(0);  // msg_id of our one subscription
  const std::size_t nlen = std::strlen(kEstimatorStateName);
  a.bytes(kEstimatorStateName, nlen);
  ok = ok && a.ok() && message('A', msg_.data(), a.size());

  if (!ok) {
    if (error.empty()) error = path + ": write failed: " + std::strerror(errno);
    std::fclose(f_);
    f_ = nullptr;
    return false;
  }
  return true;
}

UlogStatus UlogWriter::write(const EstimatorStateRow& r) {
  if (f_ == nullptr) return UlogStatus::kNotOpen;
  Packer p(msg_);
  p.u16(0);  // msg_id
  p.u64(r.t_us);
  for (float v : r.q) p.f32(v);
  for (float v : r.gyro_bias) p.f32(v);
  for (float v : r.pos) p.f32(v);
  p.f32(r.heading);
  for (float v : r.att_var) p.f32(v);
  for (float v : r.bias_var) p.f32(v);
  for (float v : r.pos_cov) p.f32(v);
  p.f32(r.acc_gate);
  p.f32(r.mag_gate);
  p.f32(r.tag_gate);
  p.f32(r.step_len);
  p.u32(r.steps);
  p.u8(r.activity);
  p.u8(r.flags);
  if (!p.ok()) return UlogStatus::kTooLong;
  if (!message('D', msg_.data(), p.size())) return UlogStatus::kIoError;
  return UlogStatus::kOk;
}

UlogStatus UlogWriter::log_text(char level, uint64_t t_us, std::string_view text) {
  if (f_ == nullptr) return UlogStatus::kNotOpen;
  if (9 + text.size() > msg_.size()) return UlogStatus::kTooLong;
  Packer p(msg_);
  p.u8(static_cast<uint8_t>(level));
  p.u64(t_us);
  p.bytes(text.data(), text.size());
  if (!p.ok()) return UlogStatus::kTooLong;
  return message('L', msg_.data(), p.size()) ? UlogStatus::kOk : UlogStatus::kIoError;
}

bool UlogWriter::close() {
  if (f_ == nullptr) return io_errors_ == 0;
  const bool flushed = std::fflush(f_) == 0;
  const bool closed = std::fclose(f_) == 0;
  f_ = nullptr;
  if (!flushed || !closed) ++io_errors_;
  return io_errors_ == 0;
}

}  // namespace hips::exports
