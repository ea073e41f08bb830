// Helpers shared by the RFID tests.
#pragma once

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "firmware/rfid/rfid_corrector.hpp"
#include "firmware/rfid/tag_map.hpp"

namespace hips::rfid::test {

/// facing_deg of an omnidirectional tag (make_tag) and an unknown RSSI.
inline constexpr double kOmni = std::numeric_limits<double>::quiet_NaN();

inline TagMap make_map(const std::vector<Tag>& tags) {
  for (const Tag& t : tags) {
    if (t.epc.len == 0) throw std::runtime_error("test tag with an invalid EPC");
  }
  TagMap m;
  std::string err;
  if (!m.assign(tags, &err)) throw std::runtime_error(err);
  return m;
}

inline TagRead read_of(const char* epc_hex, int64_t t_us, double rssi = kOmni) {
  TagRead r;
  r.t_us = t_us;
  r.epc.assign(epc_hex);
  r.rssi_dbm = rssi;
  return r;
}

inline Mat2 diag2(double a, double b) {
  Mat2 m = Mat2::Zero();
  m(0, 0) = a;
  m(1, 1) = b;
  return m;
}

}  // namespace hips::rfid::test
