#include "drivers/rfid/reader_codec.hpp"

namespace hips::drivers::rfid {

bool epc_from_bytes(const uint8_t* p, std::size_t n, Epc& epc) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  epc.len = 0;
  epc.hex[0] = '\0';
  if (n == 0 || 2 * n > Epc::kMaxHex) return false;
  for (std::size_t i = 0; i < n; ++i) {
    epc.hex[2 * i] = kHex[p[i] >> 4];
    epc.hex[2 * i + 1] = kHex[p[i] & 0x0F];
  }
  epc.len = static_cast<uint8_t>(2 * n);
  epc.hex[epc.len] = '\0';
  return true;
}

uint16_t gen2_crc16(const uint8_t* p, std::size_t n) {
  uint16_t c = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    c = static_cast<uint16_t>(c ^ (p[i] << 8));
    for (int b = 0; b < 8; ++b) {
      c = (c & 0x8000) != 0 ? static_cast<uint16_t>((c << 1) ^ 0x1021)
                            : static_cast<uint16_t>(c << 1);
    }
  }
  return static_cast<uint16_t>(~c);
}

}  // namespace hips::drivers::rfid
