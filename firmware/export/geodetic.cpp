#include "firmware/export/geodetic.hpp"

#include "base/parse.hpp"
#include "base/ranges.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

namespace hips::exports {

bool parse_origin(std::string_view text, Geodetic& out, std::string& error) {
  const base::Range* ranges[3] = {&base::ranges::kLatitude, &base::ranges::kLongitude,
                                  &base::ranges::kAltitude};
  double v[3] = {0.0, 0.0, 0.0};
  int n = 0;
  std::size_t start = 0;
  const std::string quoted = base::quote(text);
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string_view part =
        base::trim(text.substr(start, comma == text.npos ? text.npos : comma - start));
    if (n >= 3) {
      error = "origin " + quoted + ": more than three fields (LAT,LON[,ALT])";
      return false;
    }
    if (!base::parse_double(part, v[n])) {
      error = "origin " + quoted + ": " + ranges[n]->quantity + " is not a number";
      return false;
    }
    if (const std::string why = base::range_error(*ranges[n], v[n]); !why.empty()) {
      error = "origin " + quoted + ": " + ranges[n]->quantity + " " + why;
      return false;
    }
    ++n;
    if (comma == text.npos) break;
    start = comma + 1;
  }
  if (n < 2) {
    error = "origin " + quoted + ": expected LAT,LON[,ALT]";
    return false;
  }
  out = Geodetic{v[0], v[1], v[2]};
  return true;
}

}  // namespace hips::exports
