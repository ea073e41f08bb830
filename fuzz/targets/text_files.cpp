// Fuzz targets over the text files a unit is given: the tag map (docs/formats.md section 2), the
// configuration (TOML, docs/configuration.md) and the calibration file (docs/calibration.md).
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/app/config.hpp"
#include "firmware/calibration/calibration_file.hpp"
#include "firmware/rfid/tag_map.hpp"
#include "fuzz/fuzz_support.hpp"
#include "fuzz/fuzz_targets.hpp"

namespace hips::fuzz {

int fuzz_tag_map(const uint8_t* data, std::size_t size) {
  static const char* const kT = "tag_map";
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rfid::TagMap map;
  std::string err;
  std::vector<std::string> warnings;
  const bool ok = rfid::parse_tag_map(text, "fuzz.csv", map, &err, &warnings);
  if (!ok) {
    check(!err.empty(), kT, "a failed load says why");
    return 0;
  }
  check(!map.empty(), kT, "a successful load holds at least one tag");
  for (std::size_t i = 0; i < map.size(); ++i) {
    const rfid::Tag& t = map.tag(i);
    const Epc epc = t.epc.unpacked();
    check(valid_epc_hex(epc.view()), kT, "EPC is 1..124 upper-case hex digits");
    check(i == 0 || map.tag(i - 1).epc.unpacked().view() < epc.view(), kT,
          "sorted by EPC, no duplicate");
    check(map.index_of(epc) == static_cast<int>(i), kT, "index_of finds every tag");
    check(t.pos.allFinite() && t.lobe_centre.allFinite(), kT, "positions finite");
    check(std::isfinite(t.range_m) && t.range_m > 0.0, kT, "range positive and finite");
    check(std::isfinite(t.accuracy_m) && t.accuracy_m > 0.0, kT, "accuracy positive and finite");
    check(std::isfinite(t.lobe_radius_m) && t.lobe_radius_m > 0.0, kT, "lobe radius positive");
    check(std::isfinite(t.facing_rad), kT, "facing finite");
    check(t.line >= 1, kT, "line number kept for messages");
  }
  return 0;
}

int fuzz_config(const uint8_t* data, std::size_t size) {
  static const char* const kT = "config";
  InputFile& in = InputFile::instance();
  if (!in.write(data, size)) return 0;
  app::Config cfg;
  std::string err;
  if (!app::load_config(in.path(), cfg, &err)) {
    check(err.rfind(in.path(), 0) == 0, kT, "the error names the file");
    return 0;
  }
  check(!cfg.step_k || (std::isfinite(*cfg.step_k) && *cfg.step_k > 0.0), kT, "step_k > 0");
  check(!cfg.activity_threshold ||
            (std::isfinite(*cfg.activity_threshold) && *cfg.activity_threshold > 0.0),
        kT, "activity_threshold > 0");
  check(!cfg.declination_deg || std::abs(*cfg.declination_deg) <= 180.0, kT,
        "declination in range");
  check(std::abs(cfg.q_bs.norm() - 1.0) < 1e-9, kT, "mount rotation is a unit quaternion");
  return 0;
}

int fuzz_calibration(const uint8_t* data, std::size_t size) {
  static const char* const kT = "calibration";
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  calibration::Calibration c;
  std::string err;
  if (!calibration::parse_calibration(text, "fuzz.toml", &c, &err)) {
    check(err.rfind("fuzz.toml", 0) == 0, kT, "the error names the file");
    return 0;
  }
  // What was accepted must write back and read back to the same file (docs/calibration.md:
  // read(write(c)) == c).
  const std::string once = calibration::format_calibration(c);
  calibration::Calibration c2;
  std::string err2;
  check(calibration::parse_calibration(once, "again.toml", &c2, &err2), kT,
        "an accepted calibration, written out, reads back");
  check(calibration::format_calibration(c2) == once, kT, "write(read(write(c))) == write(c)");
  ImuSample s;
  s.acc = Vec3(0.1, -0.2, 9.8);
  s.gyr = Vec3(0.01, 0.02, -0.03);
  s.has_acc = s.has_gyr = true;
  calibration::apply(c, s);
  check(s.acc.allFinite() && s.gyr.allFinite(), kT,
        "an accepted calibration maps finite to finite");
  return 0;
}

}  // namespace hips::fuzz
