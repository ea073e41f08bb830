#include "base/ranges.hpp"

#include <Eigen/SVD>
#include <cmath>

#include "base/text_writer.hpp"

namespace hips::base {

namespace {
// Limits read as people write them: 100000, not 1e+05.
void put_number(TextWriter& w, double v) {
  if (std::isfinite(v) && std::abs(v) < 1e15 && v == std::floor(v))
    w.fixed(v, 0);
  else
    w.shortest(v);
}
}  // namespace

bool in_range(const Range& r, double v) {
  if (!std::isfinite(v)) return false;
  return (r.lo_open ? v > r.lo : v >= r.lo) && v <= r.hi;
}

std::string range_error(const Range& r, double v) {
  if (in_range(r, v)) return std::string();
  char buf[256];
  TextWriter w(buf);
  put_number(w, v);
  w.put(" is outside ").put(r.lo_open ? "(" : "[");
  put_number(w, r.lo);
  w.put(", ");
  put_number(w, r.hi);
  w.put("]");
  if (*r.unit) w.put(' ').put(r.unit);
  w.put(" (").put(r.reason).put(")");
  return std::string(w.view());
}

std::string range_error(const Range& r, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) {
    const std::string e = range_error(r, v(i));
    if (!e.empty()) return "element " + std::to_string(i) + ": " + e;
  }
  return std::string();
}

std::string conditioning_error(const Eigen::Matrix3d& m) {
  if (!m.allFinite()) return "not finite";
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m);
  const Eigen::Vector3d s = svd.singularValues();
  if (in_range(ranges::kSingularValue, s.minCoeff()) &&
      in_range(ranges::kSingularValue, s.maxCoeff()))
    return std::string();
  char buf[256];
  TextWriter w(buf);
  w.put("singular values ").shortest(s(0)).put(", ").shortest(s(1)).put(", ").shortest(s(2));
  w.put(" outside [0.2, 5] (").put(ranges::kSingularValue.reason).put(")");
  return std::string(w.view());
}

}  // namespace hips::base
