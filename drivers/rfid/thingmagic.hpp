// ThingMagic / JADAK Mercury "embedded serial" protocol (M5e, M6e, M6E Nano, M7E, Micro):
// 0xFF framing, ThingMagic's CCITT-variant CRC, continuous reading (0x2F wrapping 0x22) with
// streamed 0x22 tag records. Reference: /work/shared/rfid/vectors_thingmagic.md.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "drivers/rfid/frame_parser.hpp"
#include "drivers/rfid/reader_codec.hpp"

namespace hips::drivers::rfid::tm {

inline constexpr uint8_t kSoh = 0xFF;
inline constexpr uint8_t kMaxLen = 0xF8;  ///< largest DATA length Mercury API accepts

// Opcodes (serial_reader_imp.h names).
inline constexpr uint8_t kOpVersion = 0x03;
inline constexpr uint8_t kOpBootFirmware = 0x04;
inline constexpr uint8_t kOpSetBaudRate = 0x06;
inline constexpr uint8_t kOpGetCurrentProgram = 0x0C;
inline constexpr uint8_t kOpReadTagIdSingle = 0x21;
inline constexpr uint8_t kOpReadTagIdMultiple = 0x22;
inline constexpr uint8_t kOpWriteTagData = 0x24;
inline constexpr uint8_t kOpReadTagData = 0x28;
inline constexpr uint8_t kOpGetTagIdBuffer = 0x29;
inline constexpr uint8_t kOpClearTagIdBuffer = 0x2A;
inline constexpr uint8_t kOpMultiProtocolTagOp = 0x2F;
inline constexpr uint8_t kOpGetAntennaPort = 0x61;
inline constexpr uint8_t kOpGetReadTxPower = 0x62;
inline constexpr uint8_t kOpGetTagProtocol = 0x63;
inline constexpr uint8_t kOpGetRegion = 0x67;
inline constexpr uint8_t kOpGetPowerMode = 0x68;
inline constexpr uint8_t kOpSetAntennaPort = 0x91;
inline constexpr uint8_t kOpSetReadTxPower = 0x92;
inline constexpr uint8_t kOpSetTagProtocol = 0x93;
inline constexpr uint8_t kOpSetRegion = 0x97;
inline constexpr uint8_t kOpSetPowerMode = 0x98;
inline constexpr uint8_t kOpSetReaderOptionalParams = 0x9A;
inline constexpr uint8_t kOpAutonomousNotice = 0x9D;

// Status words (tmr_status.h).
inline constexpr uint16_t kStatusOk = 0x0000;
inline constexpr uint16_t kStatusInvalidOpcode = 0x0101;
inline constexpr uint16_t kStatusInvalidRegion = 0x010B;
inline constexpr uint16_t kStatusNoTagsFound = 0x0400;
inline constexpr uint16_t kStatusTemperatureThrottle = 0x0504;
inline constexpr uint16_t kStatusHighReturnLoss = 0x0505;

// Region codes for SET_REGION.
inline constexpr uint8_t kRegionNa = 0x01, kRegionEu = 0x02, kRegionKr = 0x03, kRegionIn = 0x04,
                         kRegionJp = 0x05, kRegionPrc = 0x06, kRegionEu3 = 0x08, kRegionKr2 = 0x09,
                         kRegionAu = 0x0B, kRegionNz = 0x0C, kRegionNa2 = 0x0D, kRegionNa3 = 0x0E,
                         kRegionOpen = 0xFF;

/// Region code of a configuration name (na, eu, kr, in, jp, prc, eu3, kr2, au, nz, na2, na3,
/// open); false if the name is unknown.
bool region_code(std::string_view name, int& code);
/// Configuration name of a region code ("?" if unknown).
const char* region_name(int code);

/// Module families whose region sets differ (VERSION reply, hardware[0]).
enum class ModuleFamily : uint8_t { kUnknown, kM6e, kMicro, kNano };
ModuleFamily family_of(uint8_t hardware0);
const char* family_name(ModuleFamily f);
/// True if the family offers the region (kUnknown: true, the module decides).
bool family_has_region(ModuleFamily f, int code);
/// The family's region nearest to one it lacks (eu -> eu3, na -> na2, kr -> kr2), -1 none.
int family_equivalent_region(ModuleFamily f, int code);

/// Line rates Mercury API probes (TMR_SR_connect), in its order.
inline constexpr int kProbeBauds[] = {9600, 115200, 921600, 19200, 38400, 57600, 230400, 460800};

/// Metadata flags requested in the continuous read (READCOUNT|RSSI|ANTENNA|FREQ|TIMESTAMP|
/// PHASE|PROTOCOL|DATA|GPIO), the value SparkFun and URA use.
inline constexpr uint16_t kDefaultMetadata = 0x01FF;

/// ThingMagic CRC: poly 0x1021, register 0xFFFF, message bits shifted in at the LSB end, no
/// augmentation, no final XOR (not CRC-16/CCITT-FALSE). Covers LEN .. last DATA byte.
uint16_t crc(const uint8_t* p, std::size_t n);

/// Host -> module frame FF LEN OP DATA CRC. Returns its length (n + 5), 0 if it does not fit
/// or n > kMaxLen.
std::size_t encode(uint8_t op, const uint8_t* data, std::size_t n, uint8_t* out, std::size_t cap);
/// Module -> host frame FF LEN OP STATUS DATA CRC (n + 7 bytes), for simulators and tests.
std::size_t encode_response(uint8_t op, uint16_t status, const uint8_t* data, std::size_t n,
                            uint8_t* out, std::size_t cap);

// Commands (each fills `out`, reply_op set to the opcode).
void cmd_version(Command& out);
void cmd_boot_firmware(Command& out);
/// SET_BAUD_RATE (u32); the module answers at the old rate, then switches.
void cmd_set_baud_rate(uint32_t baud, Command& out);
void cmd_get_current_program(Command& out);
void cmd_set_tag_protocol_gen2(Command& out);
void cmd_set_region(uint8_t region, Command& out);
/// power in centi-dBm (2700 = 27.00 dBm).
void cmd_set_read_tx_power(int16_t centi_dbm, Command& out);
/// option 0: current value, 1: current + max + min.
void cmd_get_read_tx_power(uint8_t option, Command& out);
void cmd_set_antenna_port(uint8_t tx, uint8_t rx, Command& out);
/// SET_READER_OPTIONAL_PARAMS key 0x0C (unique-by read filter) = 0: report every read.
void cmd_disable_read_filter(Command& out);
/// 0x2F start of continuous reading with embedded 0x22 (Gen2, tag streaming, metadata).
void cmd_start_continuous(uint16_t metadata_flags, uint16_t on_time_ms, Command& out);
void cmd_stop_continuous(Command& out);
/// 0x21 READ_TAG_ID_SINGLE with a timeout in ms (M5e-era single read).
void cmd_read_single(uint16_t timeout_ms, Command& out);

/// VERSION reply data (20 bytes).
struct VersionInfo {
  uint8_t bootloader[4];
  uint8_t hardware[4];
  uint8_t fw_date[4];
  uint8_t fw_version[4];
  uint32_t protocols;
};
bool decode_version(const uint8_t* data, std::size_t n, VersionInfo& out);

/// GET_READ_TX_POWER reply: option, then current [, max, min] in centi-dBm.
struct TxPower {
  uint8_t option = 0;
  int16_t current_cdbm = 0;
  int16_t max_cdbm = 0;
  int16_t min_cdbm = 0;
  bool has_limits = false;
};
bool decode_read_tx_power(const uint8_t* data, std::size_t n, TxPower& out);

/// What the codec sends at connect.
struct ThingMagicSettings {
  int region = -1;                  ///< SET_REGION code, -1 leaves the module's setting
  double power_dbm = std::nan("");  ///< read power, NaN leaves the module's setting
  int antenna = -1;                 ///< monostatic port (tx = rx), -1 leaves it
  uint16_t metadata = kDefaultMetadata;
  uint16_t on_time_ms = 1000;  ///< per-cycle read time of the continuous search
};

/// Parser + policy for the ThingMagic protocol.
class ThingMagicCodec final : public FramedCodec<1024> {
 public:
  explicit ThingMagicCodec(ThingMagicSettings settings = {});

  const char* name() const override { return "thingmagic"; }
  bool next(ReaderEvent& out) override;
  void reset() override;

  std::size_t setup_steps() const override { return kSteps; }
  bool setup_command(std::size_t step, Command& out) override;
  void on_setup_reply(std::size_t step, const ReaderEvent& reply) override;
  int64_t setup_reply_timeout_us(std::size_t step) const override;
  const char* setup_refusal() const override { return refusal_[0] != '\0' ? refusal_ : nullptr; }
  std::size_t probe_bauds(const int*& rates) const override;
  void on_link_baud(int found, int wanted) override;
  int take_baud_change() override;
  void start_command(Command& out) override;
  bool stop_command(Command& out) override;
  bool ends_round(const ReaderEvent& ev) const override;
  int64_t stall_timeout_us() const override { return 3'000'000; }  // keep-alives come ~1/s

  /// Decodes one complete, CRC-checked response frame (exposed for tests). False if the
  /// frame's content is malformed (counted as a bad record by next()).
  static bool decode_frame(const uint8_t* frame, std::size_t len, ReaderEvent& out);

 private:
  // Setup steps in the order of Mercury API's connect + boot.
  enum Step : std::size_t {
    kProbe,
    kProgram,
    kBoot,
    kBaud,
    kProtocol,
    kRegion,
    kPower,
    kAntenna,
    kReadFilter,
    kSteps
  };
  bool region_command(Command& out);
  void note_version(const ReaderEvent& reply);

  ThingMagicSettings settings_;
  bool in_bootloader_ = false;
  ModuleFamily family_ = ModuleFamily::kUnknown;
  uint8_t hardware0_ = 0;
  int link_baud_ = 0;  ///< rate the probe was answered at, if not the wanted one
  int wanted_baud_ = 0;
  int baud_change_ = 0;  ///< acknowledged SET_BAUD_RATE the host must follow
  char refusal_[192] = {};
};

}  // namespace hips::drivers::rfid::tm
