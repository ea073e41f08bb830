#include "firmware/exports/geodetic.hpp"

#include "base/parse.hpp"
#include "base/ranges.hpp"

#include <cmath>

namespace hips::exports {

bool parse_origin(std::string_view text, Geodetic& out, std::string& error) {
  const base::Range* ranges[3] = {&base::ranges::kLatitude, &base::ranges::kLongitude,
                                  &base::ranges::kAltitude};
  std::string_view parts[3];
  const std::size_t n = base::for_each_field(text, [&parts](std::size_t i, std::string_view f) {
    if (i < 3) parts[i] = f;
  });
  const std::string quoted = base::quote(text);
  double v[3] = {0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < n && i < 3; ++i) {
    if (!base::parse_double(parts[i], v[i])) {
      error = "origin " + quoted + ": " + ranges[i]->quantity + " is not a number";
      return false;
    }
    if (const std::string why = base::range_error(*ranges[i], v[i]); !why.empty()) {
      error = "origin " + quoted + ": " + ranges[i]->quantity + " " + why;
      return false;
    }
  }
  if (n > 3) {
    error = "origin " + quoted + ": more than three fields (LAT,LON[,ALT])";
    return false;
  }
  if (n < 2) {
    error = "origin " + quoted + ": expected LAT,LON[,ALT]";
    return false;
  }
  out = Geodetic{v[0], v[1], v[2]};
  return true;
}

}  // namespace hips::exports
