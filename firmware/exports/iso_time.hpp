// UTC time stamps for the output formats (ISO 8601 / RFC 3339 / xs:dateTime, always "Z").
// Time is integer microseconds since the Unix epoch; no float seconds, no time zone database.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace hips::exports {

/// Writes "YYYY-MM-DDTHH:MM:SS[.f...]Z" with `decimals` (0..6) fraction digits, truncated.
/// Returns the length written (a NUL follows), or 0 when `cap` is too small. No allocation.
std::size_t format_iso8601_utc(int64_t unix_us, int decimals, char* buf, std::size_t cap);

/// Parses "YYYY-MM-DDTHH:MM:SS[.fraction](Z|+hh:mm|-hh:mm)" (also ' ' for 'T').
bool parse_iso8601_utc(std::string_view text, int64_t& unix_us);

/// The system's UTC clock (CLOCK_REALTIME), microseconds since the epoch.
int64_t utc_now_us();
/// CLOCK_MONOTONIC, microseconds.
int64_t monotonic_now_us();

}  // namespace hips::exports
