// The fuzz targets: each takes one input (arbitrary bytes) and returns 0; a crash or a broken
// invariant (fuzz::fail) is a finding. Inputs of the byte-stream targets: the first byte seeds
// the split points (see targets/readers.cpp), the rest is what the reader sent.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hips::fuzz {

int fuzz_recording(const uint8_t* data, std::size_t size);  ///< hal::RecordingReader
int fuzz_replay(const uint8_t* data, std::size_t size);   ///< cli::run_replay (reader + navigator)
int fuzz_tag_map(const uint8_t* data, std::size_t size);  ///< rfid::parse_tag_map
int fuzz_config(const uint8_t* data, std::size_t size);   ///< app::load_config
int fuzz_calibration(const uint8_t* data, std::size_t size);  ///< calibration::parse_calibration
int fuzz_thingmagic(const uint8_t* data, std::size_t size);  ///< drivers::rfid::tm::ThingMagicCodec
int fuzz_r2000(const uint8_t* data, std::size_t size);       ///< drivers::rfid::r2000::R2000Codec
int fuzz_tsl(const uint8_t* data, std::size_t size);         ///< drivers::rfid::tsl::TslCodec
int fuzz_chafon(const uint8_t* data, std::size_t size);      ///< drivers::rfid::chafon::ChafonCodec
int fuzz_hid(const uint8_t* data, std::size_t size);  ///< drivers::rfid::hid::FongwahHidCodec
int fuzz_replay_track(const uint8_t* data, std::size_t size);  ///< run_replay -> track -> GeoJSON
int fuzz_state_pose(const uint8_t* data, std::size_t size);    ///< state file -> resume -> $HIPS

struct Target {
  const char* name;  ///< also the folder name under fuzz/corpus and fuzz/regressions
  int (*fn)(const uint8_t*, std::size_t);
};

inline constexpr Target kTargets[] = {
    {"recording", fuzz_recording},
    {"replay", fuzz_replay},
    {"tag_map", fuzz_tag_map},
    {"config", fuzz_config},
    {"calibration", fuzz_calibration},
    {"thingmagic", fuzz_thingmagic},
    {"r2000", fuzz_r2000},
    {"tsl", fuzz_tsl},
    {"chafon", fuzz_chafon},
    {"hid", fuzz_hid},
    {"replay_track", fuzz_replay_track},
    {"state_pose", fuzz_state_pose},
};

}  // namespace hips::fuzz
