// Simulated readers behind hal::ByteStream, written from the protocol notes in
// /work/shared/rfid (vectors_thingmagic.md, vectors_second.md, bluetooth_ascii.md) and the
// modules' documented behaviour, not from the drivers: their own CRCs and parsers, a virtual
// clock (the test's), and what the real parts refuse (a region the module lacks, bytes at
// another line rate, commands while the application firmware boots).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <string>
#include <vector>

#include "hal/byte_stream.hpp"

namespace hips::drivers::rfid::sim {

/// CRC-16 MSB first, poly 0x1021, from `init`, no final XOR.
inline uint16_t crc16_msb(const uint8_t* p, std::size_t n, uint16_t init) {
  uint16_t c = init;
  for (std::size_t i = 0; i < n; ++i) {
    c = static_cast<uint16_t>(c ^ (p[i] << 8));
    for (int b = 0; b < 8; ++b)
      c = (c & 0x8000) ? static_cast<uint16_t>((c << 1) ^ 0x1021) : static_cast<uint16_t>(c << 1);
  }
  return c;
}

/// ThingMagic frame CRC by the documented identity: direct CRC (init 0x1D0F) of all but the
/// last two covered bytes, XOR those two bytes. Covers LEN .. last DATA byte (n >= 2).
inline uint16_t mercury_crc(const uint8_t* p, std::size_t n) {
  const uint16_t tail = static_cast<uint16_t>((p[n - 2] << 8) | p[n - 1]);
  return static_cast<uint16_t>(crc16_msb(p, n - 2, 0x1D0F) ^ tail);
}

/// EPC Gen2 StoredCRC over PC + EPC (init 0xFFFF, inverted).
inline uint16_t gen2_crc(const std::vector<uint8_t>& pc_epc) {
  return static_cast<uint16_t>(~crc16_msb(pc_epc.data(), pc_epc.size(), 0xFFFF));
}

/// A 12-byte EPC numbered k.
inline std::vector<uint8_t> epc_number(uint32_t k) {
  std::vector<uint8_t> e = {0xE2, 0x80, 0x11, 0x60, 0x60, 0x00, 0x02, 0x0A};
  for (int i = 3; i >= 0; --i) e.push_back(static_cast<uint8_t>(k >> (8 * i)));
  return e;
}

inline std::string hex_upper(const std::vector<uint8_t>& b) {
  std::string s;
  char t[3];
  for (uint8_t x : b) {
    std::snprintf(t, sizeof t, "%02X", x);
    s += t;
  }
  return s;
}

/// One tag's lines as a TSL reader sends them for `.iv -r on -pc on -c on` (PC word with the
/// EPC's length in words, StoredCRC over PC + EPC).
inline std::string tsl_record(const std::string& epc_hex, int rssi) {
  std::vector<uint8_t> pc_epc = {static_cast<uint8_t>((epc_hex.size() / 4) << 3), 0x00};
  for (std::size_t i = 0; i + 1 < epc_hex.size(); i += 2)
    pc_epc.push_back(static_cast<uint8_t>(std::stoi(epc_hex.substr(i, 2), nullptr, 16)));
  char pc[8], crc[8];
  std::snprintf(pc, sizeof pc, "%02X%02X", pc_epc[0], pc_epc[1]);
  std::snprintf(crc, sizeof crc, "%04X", gen2_crc(pc_epc));
  return "EP: " + epc_hex + "\r\nPC: " + pc + "\r\nCR: " + crc + "\r\nRI: " + std::to_string(rssi) +
         "\r\n";
}

/// Bytes in flight towards the host, sent at a line rate and ready at a time.
struct Chunk {
  int64_t ready_us;
  int baud;
  std::vector<uint8_t> bytes;
};

/// Base of the in-memory simulators: the host side of a UART with a line rate (a byte sent at
/// another rate than the receiver's arrives as garbage), driven by the test's clock.
class SimUart : public hal::ByteStream {
 public:
  SimUart(const int64_t* clock_us, int host_baud) : clock_(clock_us), configured_baud_(host_baud) {}

  hal::IoResult read(uint8_t* buf, std::size_t max, int timeout_ms) override {
    (void)timeout_ms;  // virtual time: the test advances the clock between service() calls
    if (!open_) return {hal::IoStatus::kClosed, 0};
    tick(*clock_);
    std::size_t n = 0;
    while (n < max && !out_.empty() && out_.front().ready_us <= *clock_) {
      Chunk& c = out_.front();
      const std::size_t k = std::min(max - n, c.bytes.size());
      for (std::size_t i = 0; i < k; ++i) {
        // Sampled at the wrong rate, a byte becomes framing garbage.
        buf[n + i] = c.baud == host_baud_ ? c.bytes[i] : static_cast<uint8_t>(~c.bytes[i] & 0x7E);
      }
      n += k;
      c.bytes.erase(c.bytes.begin(), c.bytes.begin() + static_cast<long>(k));
      if (c.bytes.empty()) out_.pop_front();
    }
    return n > 0 ? hal::IoResult{hal::IoStatus::kOk, n} : hal::IoResult{hal::IoStatus::kTimeout, 0};
  }
  hal::IoResult write(const uint8_t* buf, std::size_t len) override {
    if (!open_) return {hal::IoStatus::kClosed, 0};
    if (host_baud_ == line_baud_) {
      on_host_bytes(buf, len);
    } else {
      ++garbled_writes;  // the peer hears noise at its rate and answers nothing
    }
    return {hal::IoStatus::kOk, len};
  }
  bool is_open() const override { return open_; }
  bool reopen() override {
    open_ = true;
    host_baud_ = configured_baud_;
    out_.clear();
    return true;
  }
  void close() override { open_ = false; }
  const char* last_error() const override { return ""; }
  bool set_baud(int baud) override {
    if (!open_ || baud <= 0) return false;
    host_baud_ = baud;
    host_rates.push_back(baud);
    return true;
  }
  int baud() const override { return open_ ? host_baud_ : 0; }

  int garbled_writes = 0;
  std::vector<int> host_rates;  ///< every rate the host switched to, in order

 protected:
  virtual void on_host_bytes(const uint8_t* p, std::size_t n) = 0;
  virtual void tick(int64_t now_us) { (void)now_us; }
  void send(std::vector<uint8_t> bytes, int64_t delay_us = 2'000) {
    out_.push_back({*clock_ + delay_us, line_baud_, std::move(bytes)});
  }
  int64_t now() const { return *clock_; }

  int line_baud_ = 115200;  ///< the reader's own rate

 private:
  const int64_t* clock_;
  int configured_baud_;
  int host_baud_ = 0;
  bool open_ = false;
  std::deque<Chunk> out_;
};

}  // namespace hips::drivers::rfid::sim
