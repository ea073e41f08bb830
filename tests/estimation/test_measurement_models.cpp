// Numeric-vs-analytic Jacobians of every measurement model of the attitude EKF.
#include <gtest/gtest.h>

#include "tests/estimation/test_support.hpp"

namespace hips::estimation {
namespace {

// Perturbs the nominal state by an error vector the way the filter injects it.
Quat perturb_q(const Quat& q, const ErrVec& d) { return (quat_exp(d.head<3>()) * q).normalized(); }

class Models : public ::testing::TestWithParam<int> {
 protected:
  Quat q() const {
    const int k = GetParam();
    const Vec3 axis = Vec3(0.3 + k, -1.0 + 0.5 * k, 2.0 - k).normalized();
    return Quat(Eigen::AngleAxisd(0.2 + 0.7 * k, axis));
  }
};

TEST_P(Models, AccelerometerJacobianMatchesNumeric) {
  const Quat q0 = q();
  MeasJacobian<3> H;
  accel_model(q0, kGravity, &H);
  const auto Hn = test::numeric_jacobian<3>(
      [&](const ErrVec& d) { return accel_model(perturb_q(q0, d), kGravity, nullptr); });
  EXPECT_LT((H - Hn).cwiseAbs().maxCoeff(), 1e-6) << "analytic\n" << H << "\nnumeric\n" << Hn;
}

TEST_P(Models, MagnetometerHeadingJacobianMatchesNumeric) {
  const Quat q0 = q();
  const Vec3 m_s = q0.conjugate() * Vec3(0.0, 22.0, -40.0);  // field seen in the sensor frame
  const Vec3 m_s2 = m_s + Vec3(3.0, -2.0, 1.0);              // and not exactly the reference
  for (const Vec3& v : {m_s, m_s2}) {
    MeasJacobian<1> H;
    heading_model(q0, v, &H);
    const auto Hn = test::numeric_jacobian<1>([&](const ErrVec& d) {
      return Eigen::Matrix<double, 1, 1>(heading_model(perturb_q(q0, d), v, nullptr));
    });
    EXPECT_LT((H - Hn).cwiseAbs().maxCoeff(), 1e-6) << H << "\n" << Hn;
  }
}

TEST_P(Models, YawFixJacobianMatchesNumeric) {
  const Quat q0 = q();
  MeasJacobian<1> H;
  heading_model(q0, Vec3::UnitX(), &H);
  const auto Hn = test::numeric_jacobian<1>([&](const ErrVec& d) {
    return Eigen::Matrix<double, 1, 1>(heading_model(perturb_q(q0, d), Vec3::UnitX(), nullptr));
  });
  EXPECT_LT((H - Hn).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Models, AccelerometerAtRestReadsPlusGOnTheUpAxis) {
  EXPECT_TRUE(accel_model(Quat::Identity(), kGravity, nullptr).isApprox(Vec3(0, 0, kGravity)));
  // Sensor x pointing up (pitched -90 deg about y): the reading is +g on x.
  const Quat q(Eigen::AngleAxisd(-kPi / 2, Vec3::UnitY()));
  EXPECT_NEAR(accel_model(q, kGravity, nullptr).x(), kGravity, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Attitudes, Models, ::testing::Range(0, 5));

TEST(Rotation, ExpIsTheExactRotationAndLogInvertsIt) {
  const Vec3 w(0.3, -1.2, 2.0);
  const Quat q = quat_exp(w);
  EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  const Quat ref(Eigen::AngleAxisd(w.norm(), w.normalized()));
  EXPECT_NEAR(std::abs(q.dot(ref)), 1.0, 1e-14);
  EXPECT_TRUE(quat_log(q).isApprox(w, 1e-12));
  EXPECT_TRUE(quat_log(quat_exp(Vec3(1e-12, 0, 0))).isApprox(Vec3(1e-12, 0, 0), 1e-6));
}

// The angle between two directions, from the components of the rotation (no acos near 0 or pi).
double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

TEST(Rotation, BetweenTwoDirectionsIsTheShortestRotationEvenWhenTheyAreOpposite) {
  const Vec3 dirs[] = {{1, 0, 0},  {0, 0, 1},     {0.3, -2, 0.5}, {-1, -1, -1},
                       {0, 0, -1}, {1e-3, 0, -1}, {2, 1e-9, 0},   {-0.2, 0.9, 0.1}};
  for (const Vec3& from : dirs) {
    for (const Vec3& to : dirs) {
      for (const double flip : {1.0, -1.0}) {
        const Vec3 target = flip * to;
        const Quat q = rotation_between(from, target);
        EXPECT_NEAR(q.norm(), 1.0, 1e-12);
        EXPECT_LT((q * from.normalized() - target.normalized()).norm(), 1e-9)
            << from.transpose() << " -> " << target.transpose();
        // Shortest: it turns by exactly the angle between them, never more.
        EXPECT_NEAR(2.0 * std::atan2(q.vec().norm(), std::abs(q.w())), angle_between(from, target),
                    1e-9);
      }
    }
  }
}

}  // namespace
}  // namespace hips::estimation
