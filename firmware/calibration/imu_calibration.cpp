#include "firmware/calibration/imu_calibration.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cstdio>

#include "base/text_writer.hpp"

namespace hips::calibration {
namespace {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

double sec(int64_t t_us) { return 1e-6 * static_cast<double>(t_us); }

// Parameter vector: bias (3) then the lower triangle of T row by row (6).
Mat3 t_of(const Vec9& p) {
  Mat3 T = Mat3::Zero();
  T(0, 0) = p(3);
  T(1, 0) = p(4);
  T(1, 1) = p(5);
  T(2, 0) = p(6);
  T(2, 1) = p(7);
  T(2, 2) = p(8);
  return T;
}
constexpr int kRow[6] = {0, 1, 1, 2, 2, 2};
constexpr int kCol[6] = {0, 0, 1, 0, 1, 2};

double accel_cost(const std::vector<Orientation>& o, const Vec9& p, double g) {
  const Mat3 T = t_of(p);
  const Vec3 b = p.head<3>();
  double c = 0.0;
  for (const auto& x : o) {
    const double r = (T * (x.acc_mean - b)).norm() - g;
    c += r * r;
  }
  return c;
}

void accel_normal_equations(const std::vector<Orientation>& o, const Vec9& p, double g, Mat9* JtJ,
                            Vec9* Jtr) {
  const Mat3 T = t_of(p);
  const Vec3 b = p.head<3>();
  JtJ->setZero();
  Jtr->setZero();
  for (const auto& x : o) {
    const Vec3 v = x.acc_mean - b;
    const Vec3 u = T * v;
    const double nu = u.norm();
    const Vec3 n = u / nu;
    Vec9 J;
    J.head<3>() = -(n.transpose() * T).transpose();
    for (int k = 0; k < 6; ++k) J(3 + k) = n(kRow[k]) * v(kCol[k]);
    const double r = nu - g;
    *JtJ += J * J.transpose();
    *Jtr += J * r;
  }
}

std::string rejected_summary(const SegmentReport& segs) {
  int moving = 0, shortn = 0;
  for (const auto& r : segs.rejected) (r.reason == RejectReason::kMoving ? moving : shortn)++;
  if (moving == 0 && shortn == 0) return "";
  char buf[96];
  std::snprintf(buf, sizeof buf, " (rejected segments: %d moving, %d too short)", moving, shortn);
  return buf;
}

}  // namespace

namespace {

// A segment that moved refuses the fit when the parameters say so; false (res says why) then.
bool no_moving_segment(const SegmentReport& segs, const AccelFitParams& p, AccelFitResult& res) {
  if (!p.refuse_on_moving_segment) return true;
  for (const auto& r : segs.rejected) {
    if (r.reason != RejectReason::kMoving) continue;
    res.reason =
        base::format_string("static segment at %.1f..%.1f s is not static: ", sec(r.seg.t0_us),
                            sec(r.seg.t1_us)) +
        r.why + "; hold the unit still in every pose";
    return false;
  }
  return true;
}

// Gyro bias and the check that the poses were really at rest: a slow steady turn passes the
// variance test but shows as a gyro mean that differs from the other poses'.
bool fit_gyro_bias(const SegmentReport& segs, const AccelFitParams& p, AccelFitResult& res) {
  long ng = 0;
  Vec3 gsum = Vec3::Zero(), gvar = Vec3::Zero();
  for (const auto& s : segs.accepted) {
    if (!s.has_gyr) continue;
    ng += s.n;
    gsum += s.gyr_mean * static_cast<double>(s.n);
    gvar += s.gyr_std.cwiseProduct(s.gyr_std) * static_cast<double>(s.n);
  }
  if (ng == 0) return true;
  const Vec3 gmean = gsum / static_cast<double>(ng);
  for (const auto& s : segs.accepted) {
    if (!s.has_gyr) continue;
    const double d = (s.gyr_mean - gmean).cwiseAbs().maxCoeff();
    if (segs.accepted.size() > 1 && d > p.gyro_mean_spread_max) {
      res.reason = base::format_string(
          "static segment at %.1f..%.1f s is not static: its gyro mean differs by "
          "%.3f deg/s from the other poses' (slow rotation?)",
          sec(s.t0_us), sec(s.t1_us), d * kRadToDeg);
      return false;
    }
  }
  res.gyro.bias_valid = true;
  res.gyro.bias = gmean;
  res.gyro_bias_std =
      (gvar / static_cast<double>(ng)).cwiseSqrt().maxCoeff() / std::sqrt(static_cast<double>(ng));
  return true;
}

// Segments within same_orientation_deg of each other are one orientation (n-weighted mean).
std::vector<Orientation> distinct_orientations(const SegmentReport& segs, const AccelFitParams& p) {
  std::vector<Orientation> out;
  const double same_cos = std::cos(p.same_orientation_deg * kDegToRad);
  for (const auto& s : segs.accepted) {
    const Vec3 u = s.acc_mean.normalized();
    bool merged = false;
    for (auto& o : out) {
      if (o.acc_mean.normalized().dot(u) > same_cos) {
        const double w = static_cast<double>(s.n) / static_cast<double>(o.n + s.n);
        o.acc_mean = (1.0 - w) * o.acc_mean + w * s.acc_mean;
        o.n += s.n;
        merged = true;
        break;
      }
    }
    if (!merged) out.push_back(Orientation{s.acc_mean, s.n, s.t0_us});
  }
  return out;
}

// Span: every axis must have pointed up and down (the six-position design).
bool orientations_span(const AccelFitParams& p, AccelFitResult& res) {
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    double hi = -2.0, lo = 2.0;
    for (const auto& o : res.orientations) {
      const double c = o.acc_mean(i) / o.acc_mean.norm();
      hi = std::max(hi, c);
      lo = std::min(lo, c);
    }
    if (hi < p.span_min_cos || lo > -p.span_min_cos) {
      res.reason = std::string("orientations do not span: axis ") + kAxis[i] +
                   (hi < p.span_min_cos ? " never pointed up" : " never pointed down") +
                   base::format_string(" (cos to vertical %.2f..%.2f, need beyond +-%.2f)", lo, hi,
                                       p.span_min_cos);
      return false;
    }
  }
  return true;
}

// Classic closed form (docs/math.md section 7): b = (m_up + m_down)/2,
// S = (m_up - m_down - 2K)/(2K); the start of the fit (T diagonal, 1/(1+S)).
Vec9 classic_fit(double g, AccelFitResult& res) {
  for (int i = 0; i < 3; ++i) {
    double up = -1e300, down = 1e300;
    for (const auto& o : res.orientations) {
      up = std::max(up, o.acc_mean(i));
      down = std::min(down, o.acc_mean(i));
    }
    res.classic_bias(i) = 0.5 * (up + down);
    res.classic_scale_error(i) = (up - down - 2.0 * g) / (2.0 * g);
  }
  Vec9 x = Vec9::Zero();
  x.head<3>() = res.classic_bias;
  x(3) = 1.0 / (1.0 + res.classic_scale_error(0));
  x(5) = 1.0 / (1.0 + res.classic_scale_error(1));
  x(8) = 1.0 / (1.0 + res.classic_scale_error(2));
  return x;
}

// Levenberg-Marquardt on r_i = |T (a_i - b)| - g over the active parameters; returns the cost.
double refine_accel(const std::vector<Orientation>& o, double g, const Vec9& active, Vec9& x,
                    int& iterations) {
  double lambda = 1e-3;
  double cost = accel_cost(o, x, g);
  Mat9 JtJ;
  Vec9 Jtr;
  for (int it = 0; it < 200; ++it) {
    iterations = it + 1;
    accel_normal_equations(o, x, g, &JtJ, &Jtr);
    Mat9 A = JtJ;
    for (int k = 0; k < 9; ++k) {
      if (active(k) == 0.0) {
        A.row(k).setZero();
        A.col(k).setZero();
        A(k, k) = 1.0;
        Jtr(k) = 0.0;
      } else {
        A(k, k) += lambda * std::max(JtJ(k, k), 1e-12);
      }
    }
    const Vec9 dx = A.ldlt().solve(-Jtr);
    if (!dx.allFinite()) break;
    const Vec9 xn = x + dx;
    const double cn = accel_cost(o, xn, g);
    if (cn < cost) {
      x = xn;
      cost = cn;
      lambda = std::max(lambda * 0.1, 1e-12);
      if (dx.norm() < 1e-12 * (1.0 + x.norm())) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e8) break;
    }
  }
  return cost;
}

// Observability of the active parameters: the smallest eigenvalue of the scaled normal matrix.
double smallest_normalised_eigenvalue(const std::vector<Orientation>& o, double g,
                                      const Vec9& active, const Vec9& x) {
  Mat9 JtJ;
  Vec9 Jtr;
  accel_normal_equations(o, x, g, &JtJ, &Jtr);
  Mat9 N = Mat9::Identity();
  for (int a = 0; a < 9; ++a)
    for (int b = 0; b < 9; ++b)
      if (active(a) != 0.0 && active(b) != 0.0)
        N(a, b) = JtJ(a, b) / std::sqrt(std::max(JtJ(a, a), 1e-300) * std::max(JtJ(b, b), 1e-300));
  const Eigen::SelfAdjointEigenSolver<Mat9> es(N);
  return es.eigenvalues()(0);
}

}  // namespace

AccelFitResult fit_accelerometer(const SegmentReport& segs, const AccelFitParams& p) {
  AccelFitResult res;
  const double g = p.gravity;
  if (!no_moving_segment(segs, p, res) || !fit_gyro_bias(segs, p, res)) return res;
  res.orientations = distinct_orientations(segs, p);
  const int n_or = static_cast<int>(res.orientations.size());
  if (n_or < p.min_orientations) {
    res.reason = base::format_string("only %d usable static orientations, need %d", n_or,
                                     p.min_orientations) +
                 rejected_summary(segs);
    return res;
  }
  if (!orientations_span(p, res)) return res;
  Vec9 x = classic_fit(g, res);
  // With fewer than 9 orientations the 9-parameter problem is under-determined: keep T
  // diagonal (the classic six-position model) and say so.
  res.nonorthogonality_estimated = n_or >= p.full_model_orientations;
  Vec9 active = Vec9::Ones();
  if (!res.nonorthogonality_estimated) active(4) = active(6) = active(7) = 0.0;
  const double cost = refine_accel(res.orientations, g, active, x, res.iterations);
  const double min_eig = smallest_normalised_eigenvalue(res.orientations, g, active, x);
  if (min_eig < 1e-9) {
    res.reason = base::format_string(
        "orientations do not constrain the model (smallest normalised eigenvalue "
        "%.1e): add poses between the axes",
        min_eig);
    return res;
  }
  res.residual_rms = std::sqrt(cost / static_cast<double>(n_or));
  if (!(res.residual_rms <= p.max_residual_rms)) {
    res.reason = base::format_string("residual too large: %.4f m/s^2 rms over the poses (max %.4f)",
                                     res.residual_rms, p.max_residual_rms);
    return res;
  }
  const Mat3 T = t_of(x);
  if (T.diagonal().minCoeff() <= 0.0) {
    res.reason = "fit converged to a non-physical matrix (negative scale)";
    return res;
  }
  res.accel.valid = true;
  res.accel.bias = x.head<3>();
  res.accel.matrix = T;
  res.errors = accel_errors(T);
  res.ok = true;
  return res;
}

SegmentParams turntable_segment_params() {
  SegmentParams p;
  p.acc_std_max = 1.0;
  p.gyro_std_max = 0.01;
  return p;
}

GyroScaleResult fit_gyro_scale(const SegmentReport& segs, const GyroScaleParams& p) {
  GyroScaleResult res;
  static const char* kAxis[3] = {"x", "y", "z"};
  if (!(p.rate_rad_s > 0.0)) {
    res.reason = "the turntable rate must be positive";
    return res;
  }
  // Per axis and sense: sum of n * reading, n, and min/max of the segment means.
  double sum[3][2] = {}, lo[3][2], hi[3][2];
  long cnt[3][2] = {};
  for (int a = 0; a < 3; ++a)
    for (int s = 0; s < 2; ++s) lo[a][s] = 1e300, hi[a][s] = -1e300;
  for (const auto& g : segs.accepted) {
    if (!g.has_gyr) continue;
    Eigen::Index ax = 0;
    const double mag = g.gyr_mean.cwiseAbs().maxCoeff(&ax);
    if (mag < p.min_rate_fraction * p.rate_rad_s) continue;  // at rest
    const double off = std::sqrt(std::max(0.0, g.gyr_mean.squaredNorm() - mag * mag));
    if (off > p.max_cross_axis * mag) {
      res.reason = base::format_string(
          "rotation at %.1f..%.1f s is not about a sensor axis (off-axis rate "
          "%.1f%% of on-axis): mount the unit with one axis vertical",
          sec(g.t0_us), sec(g.t1_us), 100.0 * off / mag);
      return res;
    }
    const int a = static_cast<int>(ax);
    const double w = g.gyr_mean(a);
    const int s = w > 0.0 ? 0 : 1;
    sum[a][s] += w * static_cast<double>(g.n);
    cnt[a][s] += g.n;
    lo[a][s] = std::min(lo[a][s], w);
    hi[a][s] = std::max(hi[a][s], w);
    ++res.segments_used;
  }
  for (int a = 0; a < 3; ++a) {
    for (int s = 0; s < 2; ++s) {
      if (cnt[a][s] == 0) {
        res.reason = std::string("turntable segments not found: no steady ") +
                     (s == 0 ? "positive (cl)" : "negative (ccl)") + " rotation about " + kAxis[a] +
                     base::format_string(" at about %.1f deg/s", p.rate_rad_s * kRadToDeg);
        return res;
      }
      if ((hi[a][s] - lo[a][s]) > p.max_repeat_spread * p.rate_rad_s) {
        res.reason = std::string("rate inconsistent: repeated turns about ") + kAxis[a] +
                     base::format_string(" read %.3f..%.3f deg/s", lo[a][s] * kRadToDeg,
                                         hi[a][s] * kRadToDeg);
        return res;
      }
    }
    const double wcl = sum[a][0] / static_cast<double>(cnt[a][0]);
    const double wccl = sum[a][1] / static_cast<double>(cnt[a][1]);
    res.w_cl(a) = wcl;
    res.w_ccl(a) = wccl;
    res.bias_from_turns(a) = 0.5 * (wcl + wccl);
    res.scale_error(a) = (wcl - wccl) / (2.0 * p.rate_rad_s) - 1.0;
    if (std::abs(res.bias_from_turns(a)) > p.max_asymmetry) {
      res.reason = std::string("rate inconsistent: about ") + kAxis[a] +
                   base::format_string(
                       " the two senses read %.3f and %.3f deg/s (the table did not turn "
                       "equally fast both ways)",
                       wcl * kRadToDeg, wccl * kRadToDeg);
      return res;
    }
    if (std::abs(res.scale_error(a)) > p.max_scale_error) {
      res.reason = std::string("rate inconsistent: about ") + kAxis[a] +
                   base::format_string(
                       " the table turned at %.3f deg/s, not the given %.3f (scale error "
                       "%.2f%% > %.2f%%)",
                       0.5 * (wcl - wccl) * kRadToDeg, p.rate_rad_s * kRadToDeg,
                       100.0 * res.scale_error(a), 100.0 * p.max_scale_error);
      return res;
    }
  }
  res.ok = true;
  return res;
}

}  // namespace hips::calibration
