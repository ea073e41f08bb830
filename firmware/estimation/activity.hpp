// Pattern recognition (RISING design section 3.1): still / walking from the variance of vertical
// acceleration over an adaptive window, as a small decision tree.
//
//   a counted step within max(walk_hold, 1.5 step periods) -> walk (steps count only inside a
//   gait: GaitGate)
//   otherwise -> still (moving without a gait: turning on the spot, fidgeting, bending)
//   quiet() = var(a_v) over the window < alpha: still and quiet, the gyro may be read as its bias
//
// The window adapts to the gait: two step periods, bounded to [window_min, window_max] seconds.
#pragma once

#include "base/types.hpp"
#include "firmware/estimation/params.hpp"
#include "firmware/estimation/ring_buffer.hpp"

namespace hips::estimation {

using base::Activity;  // the basic layer's (kStill or kWalk here; never kUnknown)

class ActivityClassifier {
 public:
  explicit ActivityClassifier(const ActivitySettings& s) : s_(s) {}
  /// One sample of vertical acceleration (m/s^2, gravity removed). `step` is true when the step
  /// detector emitted a step at this sample, with the period it measured (0 when unknown).
  Activity update(int64_t t_us, double a_v, bool step, double step_period_s);
  Activity activity() const { return activity_; }
  /// Variance below alpha: nothing but sensor noise and sway.
  bool quiet() const { return quiet_; }
  double variance() const { return var_; }
  double window_s() const { return window_s_; }

 private:
  struct Point {
    int64_t t_us;
    double v;
  };
  void recompute();
  ActivitySettings s_;
  RingBuffer<Point, 4096> buf_;
  double sum_ = 0.0, sum2_ = 0.0;
  long pushes_ = 0;
  double var_ = 0.0;
  double window_s_ = 1.0;
  bool quiet_ = true;
  bool have_step_ = false;
  int64_t last_step_us_ = 0;
  double period_s_ = 0.0;
  Activity activity_ = Activity::kStill;
};

}  // namespace hips::estimation
