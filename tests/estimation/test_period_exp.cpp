#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>

#include "firmware/estimation/period_exp.hpp"

namespace hips::estimation {
namespace {

uint64_t bits(double v) { return period_table::bits_of(v); }

// Every answer is std::exp's, bit for bit, whether it came from the table or not.
void expect_exact(PeriodExp& e, double dt, double x) {
  EXPECT_EQ(bits(e(dt, x)), bits(std::exp(x))) << "dt " << dt << " x " << x;
}

TEST(PeriodExp, RepeatedPeriodsGiveExpExactly) {
  PeriodExp e;
  for (int round = 0; round < 3; ++round) {
    for (int us = 9000; us < 10300; us += 7) {
      const double dt = static_cast<double>(us) * 1e-6;
      expect_exact(e, dt, -dt / 0.35);
    }
  }
}

TEST(PeriodExp, PeriodsSharingASlotDoNotMix) {
  PeriodExp e;
  const double a = 9000e-6, b = (9000 + 1024) * 1e-6;  // the same slot
  for (int i = 0; i < 4; ++i) {
    expect_exact(e, a, -a / 0.2);
    expect_exact(e, b, -b / 0.2);
  }
}

TEST(PeriodExp, TheSamePeriodWithAnotherArgumentIsRecomputed) {
  // The argument, not the period, is the key: a time constant that changes (the accelerometer
  // low-pass once a gyroscope shows up) gets its own exp.
  PeriodExp e;
  const double dt = 0.0096;
  expect_exact(e, dt, -dt / 0.25);
  expect_exact(e, dt, -dt / 0.05);
  expect_exact(e, dt, -dt / 0.25);
  expect_exact(e, dt, 0.0);
}

TEST(PeriodExp, PeriodsOutsideTheTableAreComputed) {
  PeriodExp e;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expect_exact(e, 600.0, -600.0 / 0.3);
  expect_exact(e, -1e-3, 1e-3 / 0.3);
  EXPECT_TRUE(std::isnan(e(nan, nan)));
  EXPECT_TRUE(std::isnan(e(0.01, nan)));
  expect_exact(e, 0.01, -0.01 / 0.3);  // the slot a NaN went through still answers right
}

TEST(PeriodDecay, GivesExpOfMinusDtOverTauExactly) {
  // Keyed on dt and tau: a hit skips the division too, and a new tau for the same dt is computed.
  PeriodDecay d;
  for (int round = 0; round < 3; ++round) {
    for (int us = 9000; us < 10300; us += 7) {
      const double dt = static_cast<double>(us) * 1e-6;
      for (const double tau : {0.35, 0.25, 2.0}) {
        EXPECT_EQ(bits(d(dt, tau)), bits(std::exp(-dt / tau))) << "dt " << dt << " tau " << tau;
      }
    }
  }
  EXPECT_EQ(bits(d(600.0, 0.3)), bits(std::exp(-600.0 / 0.3)));
  EXPECT_EQ(bits(d(0.0, 0.3)), bits(1.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(d(nan, 0.3)));
  EXPECT_TRUE(std::isnan(d(0.01, nan)));
}

}  // namespace
}  // namespace hips::estimation
