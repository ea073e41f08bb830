#include "firmware/calibration/calibration.hpp"

#include <Eigen/LU>

namespace hips::calibration {

AccelErrors accel_errors(const Mat3& T) {
  AccelErrors e;
  const Mat3 M = T.inverse();  // K M: rows are the raw axes (with scale) in the platform frame
  Mat3 Mn = M;
  for (int i = 0; i < 3; ++i) {
    const double n = M.row(i).norm();
    e.scale_error(i) = n - 1.0;
    Mn.row(i) /= n;
  }
  e.nonorthogonality_rad = Vec3(std::asin(Mn(1, 0)), std::asin(Mn(2, 0)), std::asin(Mn(2, 1)));
  return e;
}

Mat3 accel_matrix_from_errors(const AccelErrors& e) {
  const double syx = std::sin(e.nonorthogonality_rad(0));
  const double szx = std::sin(e.nonorthogonality_rad(1));
  const double szy = std::sin(e.nonorthogonality_rad(2));
  Mat3 M;
  M << 1.0, 0.0, 0.0,                        //
      syx, std::sqrt(1.0 - syx * syx), 0.0,  //
      szx, szy, std::sqrt(1.0 - szx * szx - szy * szy);
  for (int i = 0; i < 3; ++i) M.row(i) *= 1.0 + e.scale_error(i);
  return M.inverse();
}

void apply(const Calibration& c, ImuSample& s) {
  if (s.has_acc && c.accel.valid) s.acc = c.accel.matrix * (s.acc - c.accel.bias);
  if (s.has_gyr) {
    if (c.gyro.bias_valid) s.gyr -= c.gyro.bias;
    if (c.gyro.scale_valid) s.gyr = s.gyr.cwiseQuotient(Vec3::Ones() + c.gyro.scale_error);
  }
}

void apply(const Calibration& c, MagSample& s) {
  if (c.mag.valid) s.mag = c.mag.soft_iron * (s.mag - c.mag.hard_iron);
}

}  // namespace hips::calibration
