// The physical ranges every value is checked against where it enters the unit (command line,
// recording metadata, state file, configuration, calibration). One table, each range with its
// reason; docs/faults.md shows the same table. A value outside its range is refused with the
// place it came from, never passed on (where it would end as a NaN or garbage in an output).
#pragma once

#include <Eigen/Core>
#include <string>

namespace hips::base {

struct Range {
  const char* quantity;  ///< what is checked, for messages and the docs table
  double lo, hi;         ///< the accepted interval
  bool lo_open;          ///< (lo, hi] instead of [lo, hi]
  const char* unit;
  const char* reason;  ///< why these limits
};

namespace ranges {
// Positions in the site frame: a building-sized frame around the origin.
inline constexpr Range kPositionXY{"horizontal position",
                                   -100e3,
                                   100e3,
                                   false,
                                   "m",
                                   "a building-sized site frame: 100 km from the origin"};
inline constexpr Range kPositionZ{
    "height", -1e3, 1e3, false, "m", "no building or mine reaches 1 km above or below its origin"};
inline constexpr Range kSigma{
    "position sigma", 0.0, 10e3, false, "m", "beyond 10 km the position is unknown, not uncertain"};
inline constexpr Range kHeadingDeg{"heading", -360.0, 360.0, false, "deg", "one turn either way"};
inline constexpr Range kDeclinationDeg{
    "magnetic declination", -180.0, 180.0, false, "deg", "an angle between two directions"};
inline constexpr Range kStepK{"step constant K",
                              0.0,
                              2.0,
                              true,
                              "m/(m/s^2)^0.25",
                              "Weinberg K of walkers is 0.3-0.7; 2 would be 3 m steps"};
inline constexpr Range kWalkLength{"walk length", 0.0, 100e3,
                                   true,          "m", "a calibration walk inside the site frame"};
inline constexpr Range kGyroBias{"gyroscope bias",
                                 -0.3490658503988659,
                                 0.3490658503988659,
                                 false,
                                 "rad/s",
                                 "20 deg/s: MEMS gyroscopes are specified to a few deg/s"};
inline constexpr Range kAccelBias{"accelerometer bias",
                                  -2.0,
                                  2.0,
                                  false,
                                  "m/s^2",
                                  "MEMS accelerometer offsets are below 0.5 m/s^2"};
inline constexpr Range kHardIron{
    "hard iron", -1000.0, 1000.0,
    false,       "uT",    "20 times the Earth's field; magnetometers saturate near there"};
inline constexpr Range kSingularValue{"singular value",
                                      0.2,
                                      5.0,
                                      false,
                                      "",
                                      "a correction matrix scales an axis by at most 5 (or 1/5)"};
inline constexpr Range kLatitude{"latitude", -90.0, 90.0, false, "deg", "on Earth"};
inline constexpr Range kLongitude{"longitude", -180.0, 180.0, false, "deg", "on Earth"};
inline constexpr Range kAltitude{
    "altitude", -12e3, 10e3,
    false,      "m",   "from below the deepest trench to above the highest summit"};
inline constexpr Range kPort{"UDP port", 1.0, 65535.0, false, "", "a 16-bit port, 0 is not one"};
inline constexpr Range kFieldUt{
    "reference field", 0.0, 1000.0, false, "uT", "the Earth's field is 25-65 uT"};

inline constexpr const Range* kAll[] = {
    &kPositionXY, &kPositionZ, &kSigma,     &kHeadingDeg, &kDeclinationDeg, &kStepK,
    &kWalkLength, &kGyroBias,  &kAccelBias, &kHardIron,   &kSingularValue,  &kLatitude,
    &kLongitude,  &kAltitude,  &kPort,      &kFieldUt};
}  // namespace ranges

/// True when v is finite and inside r.
bool in_range(const Range& r, double v);
/// Empty when v is inside r; otherwise "1e+300 is outside [-100000, 100000] m (reason)".
std::string range_error(const Range& r, double v);
/// The same for every element of a vector.
std::string range_error(const Range& r, const Eigen::Vector3d& v);
/// Empty when every singular value of m lies in kSingularValue (well conditioned, no flip
/// needed: the sign of the determinant is the caller's); otherwise the values and the reason.
std::string conditioning_error(const Eigen::Matrix3d& m);

}  // namespace hips::base
