#include "firmware/calibration/mag_calibration.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <array>
#include <cstdio>

#include "firmware/calibration/text.hpp"

namespace hips::calib {
namespace {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

// Symmetric matrix from its 6 parameters (a11 a22 a33 a12 a13 a23).
Mat3 sym_of(const Eigen::Matrix<double, 6, 1>& s) {
  Mat3 A;
  A << s(0), s(3), s(4), s(3), s(1), s(5), s(4), s(5), s(2);
  return A;
}

// Symmetric square root of a positive definite matrix.
Mat3 sqrtm(const Mat3& M) {
  const Eigen::SelfAdjointEigenSolver<Mat3> es(M);
  return es.eigenvectors() * es.eigenvalues().cwiseSqrt().asDiagonal() *
         es.eigenvectors().transpose();
}

double cost_of(const std::vector<MagSample>& m, const Vec3& b, const Mat3& A, double F) {
  double c = 0.0;
  for (const auto& s : m) {
    const double r = (A * (s.mag - b)).norm() - F;
    c += r * r;
  }
  return c;
}

}  // namespace

void direction_coverage(const std::vector<MagSample>& m, const Vec3& center, const Mat3& A,
                        double* coverage, Vec3* eigenvalues) {
  constexpr int kBands = 6, kSectors = 12;
  std::array<bool, kBands * kSectors> hit{};
  Mat3 S = Mat3::Zero();
  long n = 0;
  for (const auto& s : m) {
    const Vec3 v = A * (s.mag - center);
    const double nv = v.norm();
    if (!(nv > 0.0)) continue;
    const Vec3 u = v / nv;
    // Equal-area bands: equal steps in z (Archimedes).
    int band = static_cast<int>((u.z() + 1.0) * 0.5 * kBands);
    band = std::min(std::max(band, 0), kBands - 1);
    int sector = static_cast<int>((std::atan2(u.y(), u.x()) + kPi) / (2.0 * kPi) * kSectors);
    sector = std::min(std::max(sector, 0), kSectors - 1);
    hit[static_cast<std::size_t>(band * kSectors + sector)] = true;
    S += u * u.transpose();
    ++n;
  }
  int count = 0;
  for (bool h : hit) count += h ? 1 : 0;
  *coverage = static_cast<double>(count) / static_cast<double>(kBands * kSectors);
  if (n > 0) S /= static_cast<double>(n);
  *eigenvalues = Eigen::SelfAdjointEigenSolver<Mat3>(S).eigenvalues();
}

MagFitResult fit_magnetometer(const std::vector<MagSample>& m, const MagFitParams& p) {
  MagFitResult res;
  res.samples = static_cast<long>(m.size());
  if (res.samples < p.min_samples) {
    res.reason = strf("only %zu magnetometer samples, need %d", m.size(), p.min_samples);
    return res;
  }
  // Coverage first, about the centre of the bounding box: a turn in one plane is refused
  // before the fit can return a plausible-looking but unconstrained ellipsoid.
  Vec3 lo = m.front().mag, hi = m.front().mag;
  for (const auto& s : m) {
    lo = lo.cwiseMin(s.mag);
    hi = hi.cwiseMax(s.mag);
  }
  const Vec3 box_center = 0.5 * (lo + hi);
  double cov0 = 0.0;
  Vec3 eig0;
  direction_coverage(m, box_center, Mat3::Identity(), &cov0, &eig0);
  if (cov0 < p.min_coverage || eig0(0) < p.min_spread_eigenvalue) {
    res.coverage = cov0;
    res.spread_eigenvalues = eig0;
    res.reason =
        cov0 < p.min_coverage
            ? strf("coverage too poor: %.0f%% of direction bins hit (need %.0f%%; smallest "
                   "direction spread %.3f): turn the unit through all orientations, not in one "
                   "plane", 100.0 * cov0, 100.0 * p.min_coverage, eig0(0))
            : strf("coverage too poor: smallest direction spread %.3f (need %.3f; %.0f%% of "
                   "direction bins hit): turn the unit through all orientations, not mostly "
                   "about one axis", eig0(0), p.min_spread_eigenvalue, 100.0 * cov0);
    return res;
  }
  // Algebraic fit on normalised data: x^T Q x + 2 q^T x = 1 (9 unknowns).
  const Vec3 c0 = box_center;
  const double s0 = 0.5 * (hi - lo).maxCoeff();
  Mat9 N = Mat9::Zero();
  Vec9 rhs = Vec9::Zero();
  for (const auto& s : m) {
    const Vec3 x = (s.mag - c0) / s0;
    Vec9 phi;
    phi << x.x() * x.x(), x.y() * x.y(), x.z() * x.z(), 2 * x.x() * x.y(), 2 * x.x() * x.z(),
        2 * x.y() * x.z(), 2 * x.x(), 2 * x.y(), 2 * x.z();
    N += phi * phi.transpose();
    rhs += phi;
  }
  const Vec9 v = N.ldlt().solve(rhs);
  Mat3 Q;
  Q << v(0), v(3), v(4), v(3), v(1), v(5), v(4), v(5), v(2);
  const Vec3 q(v(6), v(7), v(8));
  const Eigen::SelfAdjointEigenSolver<Mat3> qes(Q);
  if (!v.allFinite() || qes.eigenvalues()(0) <= 0.0) {
    res.reason = "the readings do not lie on an ellipsoid (algebraic fit not positive definite)";
    return res;
  }
  const Vec3 cn = -Q.ldlt().solve(q);  // centre in normalised units
  const double k = 1.0 + cn.dot(Q * cn);
  if (!(k > 0.0)) {
    res.reason = "the readings do not lie on an ellipsoid (degenerate quadric)";
    return res;
  }
  Vec3 b = c0 + s0 * cn;
  // (m-b)^T (Q / (k s0^2)) (m-b) = 1, so A_unit = sqrtm(Q / (k s0^2)) maps onto the unit sphere.
  Mat3 A = sqrtm(Q / (k * s0 * s0));
  const bool field_known = p.field_ut > 0.0;
  double F = 1.0;
  if (field_known) {
    F = p.field_ut;
    A *= F;
  }
  {
    // In uT either way: without the field, the start's scale is normalised as the result's.
    const double c = cost_of(m, b, A, F);
    const double unit = field_known ? 1.0 : 1.0 / std::cbrt(A.determinant());
    res.algebraic_residual_rms_ut = unit * std::sqrt(c / static_cast<double>(m.size()));
  }
  // Gauss-Newton (with Levenberg damping) on r = |A (m - b)| - F; params b (3), A sym (6).
  Eigen::Matrix<double, 6, 1> a;
  a << A(0, 0), A(1, 1), A(2, 2), A(0, 1), A(0, 2), A(1, 2);
  double cost = cost_of(m, b, A, F);
  double lambda = 1e-4;
  for (int it = 0; it < 100; ++it) {
    res.iterations = it + 1;
    Mat9 JtJ = Mat9::Zero();
    Vec9 Jtr = Vec9::Zero();
    for (const auto& s : m) {
      const Vec3 d = s.mag - b;
      const Vec3 u = A * d;
      const double nu = u.norm();
      if (!(nu > 0.0)) continue;
      const Vec3 n = u / nu;
      Vec9 J;
      J.head<3>() = -(n.transpose() * A).transpose();
      J(3) = n(0) * d(0);
      J(4) = n(1) * d(1);
      J(5) = n(2) * d(2);
      J(6) = n(0) * d(1) + n(1) * d(0);
      J(7) = n(0) * d(2) + n(2) * d(0);
      J(8) = n(1) * d(2) + n(2) * d(1);
      JtJ += J * J.transpose();
      Jtr += J * (nu - F);
    }
    Mat9 H = JtJ;
    for (int i = 0; i < 9; ++i) H(i, i) += lambda * std::max(JtJ(i, i), 1e-12);
    const Vec9 dx = H.ldlt().solve(-Jtr);
    if (!dx.allFinite()) break;
    const Vec3 bn = b + dx.head<3>();
    const Eigen::Matrix<double, 6, 1> an = a + dx.tail<6>();
    const Mat3 Anew = sym_of(an);
    const double cn2 = cost_of(m, bn, Anew, F);
    if (cn2 < cost) {
      const double rel = dx.norm() / (1.0 + b.norm() + a.norm());
      b = bn;
      a = an;
      A = Anew;
      cost = cn2;
      lambda = std::max(lambda * 0.1, 1e-12);
      if (rel < 1e-12) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) break;
    }
  }
  if (!field_known) {
    // |A (m-b)| = 1 fitted; rescale to det(A) = 1 and report the field in those units.
    const double det = A.determinant();
    if (!(det > 0.0)) {
      res.reason = "ellipsoid fit gave a singular soft-iron matrix";
      return res;
    }
    const double c = std::cbrt(det);
    A /= c;
    F = 1.0 / c;
  }
  const double rms = std::sqrt(cost_of(m, b, A, F) / static_cast<double>(m.size()));
  res.residual_rms_ut = rms;
  direction_coverage(m, b, A, &res.coverage, &res.spread_eigenvalues);
  res.mag.valid = true;
  res.mag.hard_iron = b;
  res.mag.soft_iron = A;
  res.mag.field_ut = F;
  if (res.coverage < p.min_coverage || res.spread_eigenvalues(0) < p.min_spread_eigenvalue) {
    res.reason = strf("coverage too poor after the fit: %.0f%% of direction bins hit (need "
                     "%.0f%%), smallest direction spread %.3f",
                     100.0 * res.coverage, 100.0 * p.min_coverage, res.spread_eigenvalues(0));
    return res;
  }
  const double max_rms = std::min(p.max_residual_rms_ut, p.max_residual_fraction * F);
  if (!(rms <= max_rms)) {
    res.reason = strf("residual too large: %.2f uT rms (max %.2f): magnetic disturbance during "
                     "the turn?", rms, max_rms);
    return res;
  }
  res.ok = true;
  return res;
}

}  // namespace hips::calib
