// Integer time arithmetic that cannot overflow: a difference or sum outside int64 saturates at
// the limit (and says so), instead of wrapping (undefined behaviour for signed integers).
#pragma once

#include <cstdint>
#include <limits>

namespace hips::base {

/// a - b, saturated to [INT64_MIN, INT64_MAX]. *saturated (if given) is set when it was cut.
inline int64_t saturating_sub(int64_t a, int64_t b, bool* saturated = nullptr) {
  int64_t r = 0;
  const bool over = __builtin_sub_overflow(a, b, &r);
  if (saturated) *saturated = over;
  if (!over) return r;
  return b < 0 ? std::numeric_limits<int64_t>::max() : std::numeric_limits<int64_t>::min();
}

/// a + b, saturated to [INT64_MIN, INT64_MAX].
inline int64_t saturating_add(int64_t a, int64_t b, bool* saturated = nullptr) {
  int64_t r = 0;
  const bool over = __builtin_add_overflow(a, b, &r);
  if (saturated) *saturated = over;
  if (!over) return r;
  return b > 0 ? std::numeric_limits<int64_t>::max() : std::numeric_limits<int64_t>::min();
}

}  // namespace hips::base
