// The site origin on the command line ("LAT,LON[,ALT]") and compass courses, over the WGS-84
// conversions of base/geodesy.hpp.
#pragma once

#include <string>
#include <string_view>

#include "base/geodesy.hpp"
#include "firmware/estimation/types.hpp"

namespace hips::exports {

// The geodesy is the basic layer's (base/geodesy.hpp); the exports name it as their own.
using base::ecef_to_geodetic;
using base::EnuFrame;
using base::Geodetic;
using base::geodetic_to_ecef;
using base::kWgs84A;
using base::kWgs84B;
using base::kWgs84E2;
using base::kWgs84F;

/// Parses "LAT,LON[,ALT]" (degrees, degrees, metres). On failure returns false and says why in
/// `error` (naming the field).
bool parse_origin(std::string_view text, Geodetic& out, std::string& error);

}  // namespace hips::exports

namespace hips::exports {
/// Compass course (degrees clockwise from true north, in [0, 360)) of a heading given in
/// degrees counter-clockwise from east (docs/math.md section 1: course = 90 - heading).
inline double compass_course_deg(double heading_deg) {
  double c = std::fmod(90.0 - heading_deg, 360.0);
  if (c < 0.0) c += 360.0;
  if (c >= 360.0) c -= 360.0;  // fmod of a tiny negative can round up to 360
  return c;
}
}  // namespace hips::exports
