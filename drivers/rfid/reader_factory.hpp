// Builds a reader from configuration values (the `[rfid]` part of the unit's config file).
#pragma once

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "drivers/rfid/reader_codec.hpp"
#include "drivers/rfid/serial_tag_reader.hpp"
#include "drivers/rfid/tag_reader.hpp"
#include "hal/byte_stream.hpp"

namespace hips::drivers::rfid {

/// Reader configuration. Unset values leave the reader's own setting alone.
struct ReaderSettings {
  std::string protocol;  ///< "thingmagic" | "r2000" | "tsl" | "hid" | "chafon"
  std::string region;    ///< "" | na | na2 | na3 | eu | eu3 | kr | kr2 | in | jp | prc | au | nz |
                       ///< open (thingmagic: checked against the module family at connect, e.g. the
                       ///< M6e Nano's Europe is eu3; README "Reader set-up");
                       ///< "" | fcc (= na) | etsi (= eu) | chn (= prc) (r2000)
  double power_dbm = std::nan("");  ///< read power, dBm
  int antenna = -1;                 ///< 1-based antenna port, -1 = reader default
  int r2000_address = 1;            ///< reader address byte of the A0 protocol
  int r2000_session = -1;           ///< 0..3: inventory with 0x8B in that session instead of 0x89
  std::string chafon_variant;  ///< "" / "auto" | "18" | "288" (UHFReader18 or UHFReader288 layout)
  ReaderTiming timing;
};

/// The protocol names the factory knows, for help texts.
inline constexpr const char* kProtocolNames[] = {"thingmagic", "r2000", "tsl", "hid", "chafon"};

/// The codec for settings.protocol; nullptr with `error` naming the bad field otherwise.
std::unique_ptr<ReaderCodec> make_codec(const ReaderSettings& settings, std::string& error);

/// A SerialTagReader running that codec over `stream` (a hal::TermiosStream for serial
/// protocols, a hal::HidapiStream for "hid"). nullptr with `error` on bad settings.
std::unique_ptr<TagReader> make_tag_reader(const ReaderSettings& settings,
                                           std::unique_ptr<hal::ByteStream> stream,
                                           std::function<int64_t()> clock_us, std::string& error);

}  // namespace hips::drivers::rfid
