#include "drivers/rfid/reader_factory.hpp"

#include <string>
#include <utility>

#include "drivers/rfid/chafon.hpp"
#include "drivers/rfid/fongwah_hid.hpp"
#include "drivers/rfid/r2000.hpp"
#include "drivers/rfid/thingmagic.hpp"
#include "drivers/rfid/tsl.hpp"

namespace hips::drivers::rfid {
namespace {

struct RegionName {
  const char* name;
  int code;
};

constexpr RegionName kR2000Regions[] = {
    {"fcc", r2000::kRegionFcc}, {"na", r2000::kRegionFcc},  {"etsi", r2000::kRegionEtsi},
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

// An integer setting within [lo, hi] (`shown` is the range as the message gives it).
bool check_int(const char* key, int v, int lo, int hi, const char* shown, std::string& error) {
  if (v >= lo && v <= hi) return true;
  error = std::string("rfid.") + key + ": " + std::to_string(v) + " outside " + shown;
  return false;
}

std::unique_ptr<ReaderCodec> make_thingmagic(const ReaderSettings& s, std::string& error) {
  tm::ThingMagicSettings t;
  if (!s.region.empty() && !tm::region_code(s.region, t.region)) {
    error = "rfid.region: unknown region '" + s.region + "' for thingmagic";
    return nullptr;
  }
  if (!check_power(s, -10.0, 31.5, error)) return nullptr;
  if (s.antenna != -1 && !check_int("antenna", s.antenna, 1, 15, "1 .. 15", error)) return nullptr;
  t.power_dbm = s.power_dbm;
  t.antenna = s.antenna;
  return std::make_unique<tm::ThingMagicCodec>(t);
}

std::unique_ptr<ReaderCodec> make_r2000(const ReaderSettings& s, std::string& error) {
  r2000::R2000Settings r;
  if (!lookup(kR2000Regions, s.region, r.region)) {
    error = "rfid.region: unknown region '" + s.region + "' for r2000 (fcc, etsi, chn)";
    return nullptr;
  }
  if (!check_power(s, 0.0, 33.0, error)) return nullptr;
  const bool ok = (s.antenna == -1 || check_int("antenna", s.antenna, 1, 8, "1 .. 8", error)) &&
                  check_int("address", s.r2000_address, 0, 0xFF, "0 .. 255", error) &&
                  check_int("session", s.r2000_session, -1, 3, "0 .. 3", error);
  if (!ok) return nullptr;
  r.address = static_cast<uint8_t>(s.r2000_address);
  r.power_dbm = s.power_dbm;
  r.antenna = s.antenna == -1 ? 1 : s.antenna;
  r.session = s.r2000_session;
  return std::make_unique<r2000::R2000Codec>(r);
}

std::unique_ptr<ReaderCodec> make_tsl(const ReaderSettings& s, std::string& error) {
  if (!s.region.empty()) {
    error = "rfid.region: not settable over TSL ASCII (set it on the reader)";
    return nullptr;
  }
  if (!check_power(s, 0.0, 33.0, error)) return nullptr;
  tsl::TslSettings t;
  t.power_dbm = s.power_dbm;
  return std::make_unique<tsl::TslCodec>(t);
}

std::unique_ptr<ReaderCodec> make_hid(const ReaderSettings& s, std::string& error) {
  if (!s.region.empty() || !std::isnan(s.power_dbm)) {
    error = "rfid.region/power_dbm: not supported by the HID reader protocol";
    return nullptr;
  }
  return std::make_unique<hid::FongwahHidCodec>();
}

std::unique_ptr<ReaderCodec> make_chafon(const ReaderSettings& s, std::string& error) {
  struct VariantName {
    const char* name;
    chafon::Variant variant;
  };
  static constexpr VariantName kVariants[] = {{"", chafon::Variant::kAuto},
                                              {"auto", chafon::Variant::kAuto},
                                              {"18", chafon::Variant::k18},
                                              {"288", chafon::Variant::k288}};
  chafon::ChafonSettings c;
  bool known = false;
  for (const VariantName& v : kVariants) {
    if (s.chafon_variant != v.name) continue;
    c.variant = v.variant;
    known = true;
  }
  if (!known) {
    error = "rfid.variant: unknown Chafon variant '" + s.chafon_variant + "' (auto, 18, 288)";
    return nullptr;
  }
  if (!s.region.empty() || !std::isnan(s.power_dbm)) {
    error = "rfid.region/power_dbm: not implemented for chafon (set them with the vendor tool)";
    return nullptr;
  }
  return std::make_unique<chafon::ChafonCodec>(c);
}

struct Protocol {
  const char* name;
  std::unique_ptr<ReaderCodec> (*make)(const ReaderSettings&, std::string&);
};
constexpr Protocol kProtocols[] = {{"thingmagic", make_thingmagic},
                                   {"r2000", make_r2000},
                                   {"tsl", make_tsl},
                                   {"hid", make_hid},
                                   {"chafon", make_chafon}};

}  // namespace

std::unique_ptr<ReaderCodec> make_codec(const ReaderSettings& s, std::string& error) {
  std::string names;
  for (const Protocol& p : kProtocols) {
    if (s.protocol == p.name) return p.make(s, error);
    names += names.empty() ? p.name : std::string(", ") + p.name;
  }
  error = "rfid.protocol: unknown protocol '" + s.protocol + "' (" + names + ")";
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

}  // namespace hips::drivers::rfid
