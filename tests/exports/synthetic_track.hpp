// A small synthetic track for the output tests: a 10 m x 10 m square walked counter-clockwise
// from the origin, one row per 0.7 m step at 1.25 steps/s, covariance growing with distance, a
// tag correction at the third corner.
#pragma once

#include <cmath>

#include "firmware/exports/track.hpp"

namespace hips::test {

inline exports::Track make_square_track() {
  using base::Activity;
  using exports::TrackEvent;
  using exports::TrackRow;
  exports::Track t;
  t.has_cov = t.has_activity = t.has_step_len = true;
  TrackRow r;
  r.t_us = 1'000'000;
  r.var_x = r.var_y = 0.01;
  r.cov_xy = 0.0;
  r.activity = Activity::kStill;
  r.event = TrackEvent::kStart;
  t.rows.push_back(r);
  const double headings[4] = {0.0, 90.0, 180.0, -90.0};
  const double dx[4] = {1, 0, -1, 0}, dy[4] = {0, 1, 0, -1};
  int64_t steps = 0;
  for (int side = 0; side < 4; ++side) {
    for (int k = 0; k < 14; ++k) {  // 14 steps of 0.7 m = 9.8 m
      ++steps;
      r.t_us += 800'000;
      r.x += 0.7 * dx[side];
      r.y += 0.7 * dy[side];
      r.heading_deg = headings[side];
      r.var_x += 0.004 + 0.002 * std::fabs(dy[side]);
      r.var_y += 0.004 + 0.002 * std::fabs(dx[side]);
      r.cov_xy = 0.3 * std::sqrt(r.var_x * r.var_y) * (side % 2 ? -1.0 : 1.0);
      r.activity = Activity::kWalk;
      r.steps = steps;
      r.step_len_m = 0.7;
      r.event = TrackEvent::kStep;
      t.rows.push_back(r);
    }
    if (side == 1) {  // a tag at the far corner pulls the estimate and shrinks the covariance
      r.t_us += 100'000;
      r.x = 9.9;
      r.y = 9.9;
      r.var_x = r.var_y = 0.25 * 0.25;
      r.cov_xy = 0.0;
      r.event = TrackEvent::kTag;
      t.rows.push_back(r);
    }
  }
  r.t_us += 500'000;
  r.activity = Activity::kStill;
  r.event = TrackEvent::kEnd;
  t.rows.push_back(r);
  return t;
}

}  // namespace hips::test
