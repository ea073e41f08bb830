// Position by dead reckoning (RISING design section 3.3): x_k = x_{k-1} + l_k, P_k = P_{k-1} + Q_k
// with l_k = s_k [cos th_k, sin th_k] and Q_k = J diag(sigma_s^2, sigma_th^2) J^T, J = dl/d(s, th)
// (docs/math.md section 4: the design's v P_s v^T is rank one and under-states the uncertainty).
#pragma once

#include "firmware/estimation/types.hpp"

namespace hips::estimation {

class Pdr {
 public:
  void reset(const Vec2& p, double sigma_m) {
    p_ = p;
    P_ = Mat2::Identity() * sigma_m * sigma_m;
  }
  void step(double length_m, double heading_rad, double var_len, double var_heading) {
    const double c = std::cos(heading_rad), s = std::sin(heading_rad);
    p_ += length_m * Vec2(c, s);
    Mat2 J;
    J << c, -length_m * s, s, length_m * c;
    const Mat2 Q = J * Vec2(var_len, var_heading).asDiagonal() * J.transpose();
    P_ += Q;
    P_ = 0.5 * (P_ + P_.transpose()).eval();
  }
  /// Grows the covariance isotropically (time spent without a position reference, a gap).
  void inflate(double var_m2) { P_ += Mat2::Identity() * var_m2; }
  const Vec2& p() const { return p_; }
  const Mat2& P() const { return P_; }
  Vec2& p_mut() { return p_; }
  Mat2& P_mut() { return P_; }

 private:
  Vec2 p_ = Vec2::Zero();
  Mat2 P_ = Mat2::Zero();
};

}  // namespace hips::estimation
