// A small walker simulator for the RFID tests: true path from straight legs, steps every 0.5 s,
// a dead-reckoning navigator with a heading bias and a step-length scale error, a 5 Hz reader
// that reads each tag whose lobe holds the wearer with a given probability.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "firmware/rfid/rfid_corrector.hpp"

namespace hips::rfid::test {

struct Leg {
  double heading_rad;
  double length_m;
};

struct SimConfig {
  Vec2 start = Vec2::Zero();
  std::vector<Leg> legs;
  double speed_mps = 1.4;
  int64_t step_us = 500'000;
  int64_t read_us = 200'000;
  int64_t tick_us = 100'000;
  double read_probability = 0.7;
  double heading_bias_rad = 0.0;         ///< navigator heading minus true heading at start
  double heading_drift_rad_per_s = 0.0;  ///< the bias grows by this (gyro bias, say)
  double yaw_q_rad2_per_s = 0.0;         ///< navigator's yaw variance growth
  double step_scale = 1.0;               ///< navigator step length / true step length
  double q_per_step_m2 = 0.01;           ///< covariance growth per step (isotropic)
  bool apply_heading_fixes = true;
  double yaw_sd0_rad = 10.0 * kDegToRad;  ///< navigator's initial yaw standard deviation
  unsigned seed = 1;
  double tail_s = 3.0;  ///< keep ticking this long after the path ends
};

struct SimTick {
  int64_t t_us;
  Vec2 truth;
  Vec2 est;
};

struct SimResult {
  std::vector<CorrectionEvent> events;
  std::vector<Vec2> truth_at_event;  ///< true position at each event's t_us
  std::vector<HeadingFix> heading_fixes;
  std::vector<double> applied;  ///< yaw change the navigator applied for each heading fix
  std::vector<SimTick> ticks;
  double final_bias_rad = 0.0;
};

/// The true position after walking for t seconds.
inline Vec2 truth_at(const SimConfig& c, double t_s) {
  double d = c.speed_mps * t_s;
  Vec2 p = c.start;
  for (const Leg& l : c.legs) {
    const double s = std::min(d, l.length_m);
    p += s * Vec2(std::cos(l.heading_rad), std::sin(l.heading_rad));
    d -= s;
    if (d <= 0.0) break;
  }
  return p;
}

inline SimResult simulate(const SimConfig& c, const TagMap& map, RfidCorrector& rc) {
  SimResult res;
  std::mt19937 rng(c.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double total = 0.0;
  for (const Leg& l : c.legs) total += l.length_m;
  const int64_t end_us = static_cast<int64_t>((total / c.speed_mps + c.tail_s) * 1e6);
  double bias = c.heading_bias_rad;
  double yaw_var = c.yaw_sd0_rad * c.yaw_sd0_rad;
  PositionState s{c.start, 0.01 * Mat2::Identity()};
  rc.on_position(0, s);
  Vec2 last_truth = c.start;
  RfidOutput out;
  auto collect = [&](int64_t t_us) {
    for (int i = 0; i < out.n_events; ++i) {
      res.events.push_back(out.events[static_cast<std::size_t>(i)]);
      res.truth_at_event.push_back(truth_at(c, static_cast<double>(t_us) * 1e-6));
    }
    if (out.has_heading) {
      res.heading_fixes.push_back(out.heading);
      if (c.apply_heading_fixes) {
        // The navigator fuses the fix as a yaw measurement (scalar Kalman update) and reports
        // what it applied.
        const double k = yaw_var / (yaw_var + out.heading.var_rad2);
        const double applied = k * out.heading.delta_rad;
        bias += applied;
        yaw_var *= (1.0 - k);
        rc.on_heading_applied(applied, s);
        res.applied.push_back(applied);
      }
    }
  };
  for (int64_t t = c.tick_us; t <= end_us; t += c.tick_us) {
    const double ts = static_cast<double>(t) * 1e-6;
    const Vec2 truth = truth_at(c, ts);
    bias += c.heading_drift_rad_per_s * static_cast<double>(c.tick_us) * 1e-6;
    yaw_var += c.yaw_q_rad2_per_s * static_cast<double>(c.tick_us) * 1e-6;
    if (t % c.step_us == 0) {
      const Vec2 d = truth - last_truth;
      last_truth = truth;
      const double cb = std::cos(bias);
      const double sb = std::sin(bias);
      s.p += c.step_scale * Vec2(cb * d.x() - sb * d.y(), sb * d.x() + cb * d.y());
      s.P += c.q_per_step_m2 * Mat2::Identity();
      rc.on_position(t, s);
    }
    if (t % c.read_us == 0) {
      for (std::size_t i = 0; i < map.size(); ++i) {
        const Tag& tag = map.tag(i);
        if ((truth - tag.lobe_centre).norm() <= tag.lobe_radius_m && u(rng) < c.read_probability) {
          TagRead r;
          r.t_us = t;
          r.epc = tag.epc.unpacked();
          rc.on_read(r, s, &out);
          collect(t);
        }
      }
    }
    rc.on_time(t, s, &out);
    collect(t);
    res.ticks.push_back(SimTick{t, truth, s.p});
  }
  res.final_bias_rad = bias;
  return res;
}

/// A tag whose lobe centre is at `centre`, mounted `range/2` away along `facing_deg + 180`.
inline Tag tag_with_centre(const char* epc, const Vec2& centre, double facing_deg, double range_m) {
  const double f = facing_deg * kDegToRad;
  const Vec2 at = centre - 0.5 * range_m * Vec2(std::cos(f), std::sin(f));
  return make_tag(epc, at.x(), at.y(), facing_deg, range_m);
}

}  // namespace hips::rfid::test
