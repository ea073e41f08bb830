// Impinj-R2000 white-label "0xA0" serial protocol (Invelion/INNOD YR9xx, IND903/905, Rodinbell
// ...): A0 LEN ADDR CMD DATA CHECK with a two's-complement 8-bit checksum; real-time inventory
// 0x89 / 0x8B re-issued back to back. Reference: /work/shared/rfid/vectors_second.md.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "drivers/rfid/frame_parser.hpp"
#include "drivers/rfid/reader_codec.hpp"

namespace hips::drivers::rfid::r2000 {

inline constexpr uint8_t kHead = 0xA0;
inline constexpr uint8_t kDefaultAddress = 0x01;

inline constexpr uint8_t kCmdReset = 0x70;
inline constexpr uint8_t kCmdSetUartBaud = 0x71;
inline constexpr uint8_t kCmdGetFirmwareVersion = 0x72;
inline constexpr uint8_t kCmdSetWorkAntenna = 0x74;
inline constexpr uint8_t kCmdGetWorkAntenna = 0x75;
inline constexpr uint8_t kCmdSetOutputPower = 0x76;  ///< writes flash: do not use at runtime
inline constexpr uint8_t kCmdGetOutputPower = 0x77;
inline constexpr uint8_t kCmdSetFrequencyRegion = 0x78;
inline constexpr uint8_t kCmdGetFrequencyRegion = 0x79;
inline constexpr uint8_t kCmdSetBeeperMode = 0x7A;
inline constexpr uint8_t kCmdGetTemperature = 0x7B;
inline constexpr uint8_t kCmdSetTemporaryPower = 0x66;
inline constexpr uint8_t kCmdInventory = 0x80;
inline constexpr uint8_t kCmdRead = 0x81;
inline constexpr uint8_t kCmdRealTimeInventory = 0x89;
inline constexpr uint8_t kCmdFastSwitchInventory = 0x8A;
inline constexpr uint8_t kCmdCustomizedSessionInventory = 0x8B;

inline constexpr uint8_t kStatusSuccess = 0x10;
inline constexpr uint8_t kStatusAntennaMissing = 0x22;

inline constexpr uint8_t kRegionFcc = 0x01, kRegionEtsi = 0x02, kRegionChn = 0x03;

/// Two's complement of the 8-bit sum of the bytes (A0 .. last DATA byte).
uint8_t checksum(const uint8_t* p, std::size_t n);

/// A0 LEN ADDR CMD DATA CHECK; returns its length (n + 5), 0 if it does not fit.
std::size_t encode(uint8_t addr, uint8_t cmd, const uint8_t* data, std::size_t n, uint8_t* out,
                   std::size_t cap);

void cmd_get_firmware_version(uint8_t addr, Command& out);
void cmd_reset(uint8_t addr, Command& out);
/// antenna 0..7 = ant 1..8
void cmd_set_work_antenna(uint8_t addr, uint8_t antenna0, Command& out);
/// Flash-writing power (all antennas), dBm 0..33.
void cmd_set_output_power(uint8_t addr, uint8_t dbm, Command& out);
/// Runtime power without a flash write, dBm.
void cmd_set_temporary_power(uint8_t addr, uint8_t dbm, Command& out);
void cmd_get_output_power(uint8_t addr, Command& out);
/// region 1 FCC / 2 ETSI / 3 CHN with start/end frequency index (writes flash).
void cmd_set_frequency_region(uint8_t addr, uint8_t region, uint8_t start_idx, uint8_t end_idx,
                              Command& out);
/// 0x79: the reply carries region, start index, end index (the 0x78 parameters).
void cmd_get_frequency_region(uint8_t addr, Command& out);
void cmd_get_temperature(uint8_t addr, Command& out);
/// 0x89 real-time inventory with `repeat` rounds (0xFF = reader-optimised).
void cmd_real_time_inventory(uint8_t addr, uint8_t repeat, Command& out);
/// 0x8B session (0..3) / target (0 A, 1 B) inventory.
void cmd_session_inventory(uint8_t addr, uint8_t session, uint8_t target, uint8_t repeat,
                           Command& out);
void cmd_buffer_inventory(uint8_t addr, uint8_t repeat, Command& out);

/// Frequency of an index of the reader's table, kHz (0..6: 865.0 + 0.5 i MHz, 7..59: 902.0 +
/// 0.5 (i - 7) MHz); -1 outside.
int32_t frequency_khz(int index);
/// Raw RSSI byte to dBm (vendor table 5 as rust-invelion converts it).
int rssi_dbm(uint8_t raw);

/// 0x81 read reply: tag count, PC+EPC+CRC, the data read, antenna, read count.
struct ReadReply {
  uint16_t tag_count = 0;
  Epc epc;
  uint16_t pc = 0;
  uint16_t tag_crc = 0;
  std::array<uint8_t, 64> data{};
  std::size_t data_len = 0;
  int antenna = -1;  ///< 1-based
  int freq_khz = -1;
  int read_count = 0;
};
/// Decodes the payload (after ADDR, CMD) of a 0x81 reply.
bool decode_read_reply(const uint8_t* payload, std::size_t n, ReadReply& out);

struct R2000Settings {
  uint8_t address = kDefaultAddress;
  int region = -1;        ///< kRegionFcc/Etsi/Chn, -1 leaves it (it writes flash)
  int region_start = -1;  ///< frequency index; -1: the region's full band
  int region_end = -1;
  double power_dbm = std::nan("");  ///< temporary (0x66) power, NaN leaves it
  int antenna = 1;                  ///< work antenna 1..8, -1 leaves it
  uint8_t repeat = 0xFF;            ///< rounds per 0x89
  int session = -1;                 ///< 0..3: use 0x8B with this session (target A) instead of 0x89
};

class R2000Codec final : public FramedCodec<1024> {
 public:
  explicit R2000Codec(R2000Settings settings = {});

  const char* name() const override { return "r2000"; }
  bool next(ReaderEvent& out) override;

  void reset() override;
  std::size_t setup_steps() const override { return kSteps; }
  bool setup_command(std::size_t step, Command& out) override;
  void on_setup_reply(std::size_t step, const ReaderEvent& reply) override;
  void start_command(Command& out) override;
  bool ends_round(const ReaderEvent& ev) const override;
  int64_t stall_timeout_us() const override { return 2'000'000; }

  /// Decodes one complete, checksum-verified frame (exposed for tests).
  static bool decode_frame(const uint8_t* frame, std::size_t len, ReaderEvent& out);

 private:
  // The region is read first and written (0x78 writes flash) only when it differs.
  enum Step : std::size_t { kProbe, kGetRegion, kSetRegion, kPower, kAntenna, kSteps };
  /// The configured region as 0x78 parameters (region, start, end); false if none.
  bool wanted_region(uint8_t (&p)[3]) const;

  R2000Settings settings_;
  bool have_reported_region_ = false;
  uint8_t reported_region_[3] = {};
};

}  // namespace hips::drivers::rfid::r2000
