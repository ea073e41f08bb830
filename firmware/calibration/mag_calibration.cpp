#include "firmware/calibration/mag_calibration.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <array>
#include <cstdio>

#include "base/text_writer.hpp"

namespace hips::calibration {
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

namespace {

struct Box {
  Vec3 lo, hi;
  Vec3 center() const { return 0.5 * (lo + hi); }
};

Box bounding_box(const std::vector<MagSample>& m) {
  Box box{m.front().mag, m.front().mag};
  for (const auto& s : m) {
    box.lo = box.lo.cwiseMin(s.mag);
    box.hi = box.hi.cwiseMax(s.mag);
  }
  return box;
}

// Coverage about the centre of the bounding box: a turn in one plane is refused before the fit
// can return a plausible-looking but unconstrained ellipsoid. False (res says why) if refused.
bool enough_coverage(const std::vector<MagSample>& m, const Box& box, const MagFitParams& p,
                     MagFitResult& res) {
  double cov0 = 0.0;
  Vec3 eig0;
  direction_coverage(m, box.center(), Mat3::Identity(), &cov0, &eig0);
  if (cov0 >= p.min_coverage && eig0(0) >= p.min_spread_eigenvalue) return true;
  res.coverage = cov0;
  res.spread_eigenvalues = eig0;
  res.reason =
      cov0 < p.min_coverage
          ? base::format_string(
                "coverage too poor: %.0f%% of direction bins hit (need %.0f%%; smallest "
                "direction spread %.3f): turn the unit through all orientations, not in one "
                "plane",
                100.0 * cov0, 100.0 * p.min_coverage, eig0(0))
          : base::format_string(
                "coverage too poor: smallest direction spread %.3f (need %.3f; %.0f%% of "
                "direction bins hit): turn the unit through all orientations, not mostly "
                "about one axis",
                eig0(0), p.min_spread_eigenvalue, 100.0 * cov0);
  return false;
}

// Algebraic fit on normalised data: x^T Q x + 2 q^T x = 1 (9 unknowns). Gives the centre b and
// A_unit, which maps (m - b) onto the unit sphere; false (res says why) when not an ellipsoid.
bool algebraic_ellipsoid(const std::vector<MagSample>& m, const Box& box, Vec3& b, Mat3& A,
                         MagFitResult& res) {
  const Vec3 c0 = box.center();
  const double s0 = 0.5 * (box.hi - box.lo).maxCoeff();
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
    return false;
  }
  const Vec3 cn = -Q.ldlt().solve(q);  // centre in normalised units
  const double k = 1.0 + cn.dot(Q * cn);
  if (!(k > 0.0)) {
    res.reason = "the readings do not lie on an ellipsoid (degenerate quadric)";
    return false;
  }
  b = c0 + s0 * cn;
  // (m-b)^T (Q / (k s0^2)) (m-b) = 1, so A_unit = sqrtm(Q / (k s0^2)) maps onto the unit sphere.
  A = sqrtm(Q / (k * s0 * s0));
  return true;
}

// J^T J and J^T r of r = |A (m - b)| - F over the params b (3), A sym (6).
void normal_equations(const std::vector<MagSample>& m, const Vec3& b, const Mat3& A, double F,
                      Mat9& JtJ, Vec9& Jtr) {
  JtJ = Mat9::Zero();
  Jtr = Vec9::Zero();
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
}

// Gauss-Newton (with Levenberg damping) on r = |A (m - b)| - F from the given start; returns
// the iterations made.
int refine_ellipsoid(const std::vector<MagSample>& m, double F, Vec3& b, Mat3& A) {
  Eigen::Matrix<double, 6, 1> a;
  a << A(0, 0), A(1, 1), A(2, 2), A(0, 1), A(0, 2), A(1, 2);
  double cost = cost_of(m, b, A, F);
  double lambda = 1e-4;
  int iterations = 0;
  for (int it = 0; it < 100; ++it) {
    iterations = it + 1;
    Mat9 JtJ;
    Vec9 Jtr;
    normal_equations(m, b, A, F, JtJ, Jtr);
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
  return iterations;
}

// The fitted field's checks: coverage after the fit and the residual; res.ok when both pass.
void judge_fit(const std::vector<MagSample>& m, const MagFitParams& p, MagFitResult& res) {
  const MagCalibration& mag = res.mag;
  const double rms = std::sqrt(cost_of(m, mag.hard_iron, mag.soft_iron, mag.field_ut) /
                               static_cast<double>(m.size()));
  res.residual_rms_ut = rms;
  direction_coverage(m, mag.hard_iron, mag.soft_iron, &res.coverage, &res.spread_eigenvalues);
  if (res.coverage < p.min_coverage || res.spread_eigenvalues(0) < p.min_spread_eigenvalue) {
    res.reason = base::format_string(
        "coverage too poor after the fit: %.0f%% of direction bins hit (need "
        "%.0f%%), smallest direction spread %.3f",
        100.0 * res.coverage, 100.0 * p.min_coverage, res.spread_eigenvalues(0));
    return;
  }
  const double max_rms = std::min(p.max_residual_rms_ut, p.max_residual_fraction * mag.field_ut);
  if (!(rms <= max_rms)) {
    res.reason = base::format_string(
        "residual too large: %.2f uT rms (max %.2f): magnetic disturbance during "
        "the turn?",
        rms, max_rms);
    return;
  }
  res.ok = true;
}

}  // namespace

MagFitResult fit_magnetometer(const std::vector<MagSample>& m, const MagFitParams& p) {
  MagFitResult res;
  res.samples = static_cast<long>(m.size());
  if (res.samples < p.min_samples) {
    res.reason =
        base::format_string("only %zu magnetometer samples, need %d", m.size(), p.min_samples);
    return res;
  }
  const Box box = bounding_box(m);
  if (!enough_coverage(m, box, p, res)) return res;
  Vec3 b;
  Mat3 A;
  if (!algebraic_ellipsoid(m, box, b, A, res)) return res;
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
  res.iterations = refine_ellipsoid(m, F, b, A);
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
  res.mag.valid = true;
  res.mag.hard_iron = b;
  res.mag.soft_iron = A;
  res.mag.field_ut = F;
  judge_fit(m, p, res);
  return res;
}

}  // namespace hips::calibration
