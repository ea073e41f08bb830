// Chafon "UHFReader18 / UHFReader288" serial protocol (CF-RU5102, CF-RU6402 and clones):
// LEN ADR CMD DATA CRC16 (CRC-16/MCRF4XX, LSB first), no start byte. Inventory 0x01 is polled;
// replies with status 0x03 say more frames follow. Reference: vectors_second.md appendix A.
#pragma once

#include <cstddef>
#include <cstdint>

#include "drivers/rfid/frame_parser.hpp"
#include "drivers/rfid/reader_codec.hpp"

namespace hips::drivers::rfid::chafon {

inline constexpr uint8_t kBroadcast = 0xFF;
inline constexpr uint8_t kCmdInventory = 0x01;
inline constexpr uint8_t kCmdGetReaderInfo = 0x21;

// Inventory status byte.
inline constexpr uint8_t kStatusComplete = 0x01;
inline constexpr uint8_t kStatusTimeout = 0x02;
inline constexpr uint8_t kStatusMoreFrames = 0x03;
inline constexpr uint8_t kStatusMemoryExceeded = 0x04;
inline constexpr uint8_t kStatusAntennaError = 0xF8;

/// CRC-16/MCRF4XX: reflected poly 0x8408, init 0xFFFF, no final XOR.
uint16_t crc(const uint8_t* p, std::size_t n);

/// LEN ADR CMD DATA CRC_LSB CRC_MSB; returns n + 5, 0 if it does not fit.
std::size_t encode(uint8_t addr, uint8_t cmd, const uint8_t* data, std::size_t n, uint8_t* out,
                   std::size_t cap);

void cmd_get_reader_info(uint8_t addr, Command& out);
/// UHFReader18-style inventory (no parameters).
void cmd_inventory_18(uint8_t addr, Command& out);
/// UHFReader288-style inventory with the five parameter bytes in wire order (documented
/// example: 01 00 00 80 0A = ... antenna mask 0x80 (ant 1), scan time 10 x 100 ms).
void cmd_inventory_288(uint8_t addr, const uint8_t (&params)[5], Command& out);

enum class Variant : uint8_t {
  kAuto,  ///< decide per frame: the layout that consumes the data exactly (288 first)
  k18,    ///< NUM {EPC_LEN EPC}
  k288,   ///< ANT NUM {EPC_LEN EPC RSSI}
};

struct ChafonSettings {
  uint8_t address = kBroadcast;
  Variant variant = Variant::kAuto;
};

class ChafonCodec final : public FramedCodec<1024> {
 public:
  explicit ChafonCodec(ChafonSettings settings = {});

  const char* name() const override { return "chafon"; }
  bool next(ReaderEvent& out) override;
  void reset() override;

  std::size_t setup_steps() const override { return 1; }
  bool setup_command(std::size_t step, Command& out) override;
  void start_command(Command& out) override;
  /// The inventory is over once a reply's status is not "more frames follow".
  bool ends_round(const ReaderEvent& ev) const override {
    return ev.kind == EventKind::kReply && ev.op == kCmdInventory;
  }
  int64_t stall_timeout_us() const override { return 2'000'000; }

 private:
  bool decode_frame(const uint8_t* f, std::size_t len);

  ChafonSettings settings_;
  EventQueue<24> queue_;  ///< one frame carries up to ~17 tags + the end reply
};

}  // namespace hips::drivers::rfid::chafon
