#include "drivers/rfid/reader_factory.hpp"

#include <utility>

#include "drivers/rfid/chafon.hpp"
#include "drivers/rfid/fongwah_hid.hpp"
#include "drivers/rfid/r2000.hpp"
#include "drivers/rfid/thingmagic.hpp"
#include "drivers/rfid/tsl.hpp"

namespace hips::readers {
namespace {

struct RegionName {
  const char* name;
  int code;
};

constexpr RegionName kR2000Regions[] = {
    {"fcc", r2000::kRegionFcc}, {"na", r2000::kRegionFcc},   {"etsi", r2000::kRegionEtsi},
    {"eu", r2000::kRegionEtsi}, {"chn", r2000::kRegionChn}, {"prc", r2000::kRegionChn},
};

template <std::size_t N>
bool lookup(const RegionName (&table)[N], const std::string& name, int& code) {
  if (name.empty()) {
    code = -1;
    return true;
  }
  for (const RegionName& r : table) {
    if (name == r.name) {
      code = r.code;
      return true;
    }
  }
  return false;
}

bool check_power(const ReaderSettings& s, double lo, double hi, std::string& error) {
  if (std::isnan(s.power_dbm)) return true;
  if (s.power_dbm < lo || s.power_dbm > hi) {
    error = "rfid.power_dbm: " + std::to_string(s.power_dbm) + " outside " + std::to_string(lo) +
            " .. " + std::to_string(hi) + " for protocol " + s.protocol;
    return false;
  }
  return true;
}

}  // namespace

std::unique_ptr<ReaderCodec> make_codec(const ReaderSettings& s, std::string& error) {
  if (s.protocol == "thingmagic") {
    tm::ThingMagicSettings t;
    if (!s.region.empty() && !tm::region_code(s.region, t.region)) {
      error = "rfid.region: unknown region '" + s.region + "' for thingmagic";
      return nullptr;
    }
    if (!check_power(s, -10.0, 31.5, error)) return nullptr;
    if (s.antenna != -1 && (s.antenna < 1 || s.antenna > 15)) {
      error = "rfid.antenna: " + std::to_string(s.antenna) + " outside 1 .. 15";
      return nullptr;
    }
    t.power_dbm = s.power_dbm;
    t.antenna = s.antenna;
    return std::make_unique<tm::ThingMagicCodec>(t);
  }
  if (s.protocol == "r2000") {
    r2000::R2000Settings r;
    if (!lookup(kR2000Regions, s.region, r.region)) {
      error = "rfid.region: unknown region '" + s.region + "' for r2000 (fcc, etsi, chn)";
      return nullptr;
    }
    if (!check_power(s, 0.0, 33.0, error)) return nullptr;
    if (s.antenna != -1 && (s.antenna < 1 || s.antenna > 8)) {
      error = "rfid.antenna: " + std::to_string(s.antenna) + " outside 1 .. 8";
      return nullptr;
    }
    if (s.r2000_address < 0 || s.r2000_address > 0xFF) {
      error = "rfid.address: " + std::to_string(s.r2000_address) + " outside 0 .. 255";
      return nullptr;
    }
    if (s.r2000_session < -1 || s.r2000_session > 3) {
      error = "rfid.session: " + std::to_string(s.r2000_session) + " outside 0 .. 3";
      return nullptr;
    }
    r.address = static_cast<uint8_t>(s.r2000_address);
    r.power_dbm = s.power_dbm;
    r.antenna = s.antenna == -1 ? 1 : s.antenna;
    r.session = s.r2000_session;
    return std::make_unique<r2000::R2000Codec>(r);
  }
  if (s.protocol == "tsl") {
    if (!s.region.empty()) {
      error = "rfid.region: not settable over TSL ASCII (set it on the reader)";
      return nullptr;
    }
    if (!check_power(s, 0.0, 33.0, error)) return nullptr;
    tsl::TslSettings t;
    t.power_dbm = s.power_dbm;
    return std::make_unique<tsl::TslCodec>(t);
  }
  if (s.protocol == "hid") {
    if (!s.region.empty() || !std::isnan(s.power_dbm)) {
      error = "rfid.region/power_dbm: not supported by the HID reader protocol";
      return nullptr;
    }
    return std::make_unique<hid::FongwahHidCodec>();
  }
  if (s.protocol == "chafon") {
    chafon::ChafonSettings c;
    if (s.chafon_variant.empty() || s.chafon_variant == "auto") {
      c.variant = chafon::Variant::kAuto;
    } else if (s.chafon_variant == "18") {
      c.variant = chafon::Variant::k18;
    } else if (s.chafon_variant == "288") {
      c.variant = chafon::Variant::k288;
    } else {
      error = "rfid.variant: unknown Chafon variant '" + s.chafon_variant + "' (auto, 18, 288)";
      return nullptr;
    }
    if (!s.region.empty() || !std::isnan(s.power_dbm)) {
      error = "rfid.region/power_dbm: not implemented for chafon (set them with the vendor tool)";
      return nullptr;
    }
    return std::make_unique<chafon::ChafonCodec>(c);
  }
  error = "rfid.protocol: unknown protocol '" + s.protocol + "' (thingmagic, r2000, tsl, hid, chafon)";
  return nullptr;
}

std::unique_ptr<TagReader> make_tag_reader(const ReaderSettings& settings,
                                           std::unique_ptr<hal::ByteStream> stream,
                                           std::function<int64_t()> clock_us, std::string& error) {
  if (!stream) {
    error = "rfid: no transport stream";
    return nullptr;
  }
  std::unique_ptr<ReaderCodec> codec = make_codec(settings, error);
  if (!codec) return nullptr;
  return std::make_unique<SerialTagReader>(std::move(codec), std::move(stream), std::move(clock_us),
                                           settings.timing);
}

}  // namespace hips::readers
