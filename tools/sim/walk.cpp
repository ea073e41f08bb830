#include "tools/sim/walk.hpp"

#include <algorithm>
#include <cmath>

namespace hips::sim {
namespace {

// Ramp time into and out of every stop ("the walker decelerates over ~1 s").
constexpr double kRampS = 1.0;
// Turn on the spot: mean rate 60 deg/s (cosine profile, so the peak is ~94 deg/s).
constexpr double kSpinRate = 60.0 * kDegToRad;
// A walking turn's limits: lateral acceleration ~0.2 g (the walker leans ~11 deg into it; the
// centre of mass must stay over the feet), mean heading rate 120 deg/s (a 180 deg turn in 1.5 s
// at least; the peak of the smooth turn is twice that, as fast as healthy adults turn).
constexpr double kMaxTurnLateralAcc = 2.0;
constexpr double kMaxTurnRate = 120.0 * kDegToRad;
// Heel strike shape: the displacement u(t) = K x^4 exp(-x), x = t / tau0, added after each contact.
// Its second derivative is a sharp upward kick (0 .. 2 tau0) followed by a rebound (2 .. 6 tau0): a
// ~30 Hz damped transient that dies out in ~40 ms. Because the acceleration is the exact second
// derivative of a displacement that starts and ends at zero, it is zero-mean and does not move the
// body (no spurious velocity), as a real heel strike.
constexpr double kHeelTau0 = 0.005;
constexpr double kHeelWindow = 30.0 * kHeelTau0;
// Gait amplitudes at the commanded speed (scaled with the instantaneous speed); the pelvis
// rotations and the surge are the walker's GaitShape.
constexpr double kSwayM = 0.02;                     // lateral sway amplitude, m
constexpr double kHeelPitchRad = 0.25 * kDegToRad;  // pitch jolt of a 2.5 m/s^2 heel strike

Quat rot_z(double a) { return Quat(Eigen::AngleAxisd(a, Vec3::UnitZ())); }
Quat rot_y(double a) { return Quat(Eigen::AngleAxisd(a, Vec3::UnitY())); }
Quat rot_x(double a) { return Quat(Eigen::AngleAxisd(a, Vec3::UnitX())); }

// Chores: 0 -> 1 over `ramp` at the start, 1 -> 0 over `ramp` at the end (raised cosines: the
// velocity is continuous), and a lean 0 -> 1 -> 0 within each transition (sitting down and
// standing up lean the trunk forward while the hips move).
double envelope(double tau, double dur, double ramp) {
  const double xi = std::clamp(tau / ramp, 0.0, 1.0), xo = std::clamp((dur - tau) / ramp, 0.0, 1.0);
  return 0.25 * (1.0 - std::cos(kPi * xi)) * (1.0 - std::cos(kPi * xo));
}
double transition_lean(double tau, double dur, double ramp) {
  const double x = tau < 0.5 * dur ? tau / ramp : (dur - tau) / ramp;
  if (x <= 0.0 || x >= 1.0) return 0.0;
  const double s = std::sin(kPi * x);
  return s * s;
}

}  // namespace

const char* chore_name(Chore::Kind k) {
  switch (k) {
    case Chore::Kind::kPivot: return "pivot";
    case Chore::Kind::kTrunkTwist: return "trunk-twist";
    case Chore::Kind::kBend: return "bend";
    case Chore::Kind::kCrouch: return "crouch";
    case Chore::Kind::kSitStand: return "sit-stand";
    case Chore::Kind::kWeightShift: return "weight-shift";
    case Chore::Kind::kHoseWork: return "hose-work";
  }
  return "?";
}

void Walk::chore_offset(double t, Vec3* dp_b, Vec3* ypr) const {
  dp_b->setZero();
  ypr->setZero();
  for (const Chore& c : chores_) {
    const double tau = t - c.t0;
    if (tau <= 0.0 || tau >= c.dur) continue;
    const double w = 2.0 * kPi * c.freq * tau;
    switch (c.kind) {
      case Chore::Kind::kPivot: ypr->x() += c.amp * envelope(tau, c.dur, 0.5 * c.dur); break;
      case Chore::Kind::kTrunkTwist:
        ypr->x() += c.amp * envelope(tau, c.dur, 1.0) * std::sin(w);
        break;
      case Chore::Kind::kBend: {
        const double e = envelope(tau, c.dur, 1.5);
        ypr->y() += c.amp * e;
        *dp_b += e * Vec3(-0.12, 0.0, -0.06);
        break;
      }
      case Chore::Kind::kCrouch: {
        const double e = envelope(tau, c.dur, 1.2);
        ypr->y() += 0.35 * e;
        *dp_b += e * Vec3(-0.10, 0.0, -c.amp);
        break;
      }
      case Chore::Kind::kSitStand: {
        const double e = envelope(tau, c.dur, 1.6);
        ypr->y() += 0.6 * transition_lean(tau, c.dur, 1.6) - 0.1 * e;
        *dp_b += e * Vec3(-0.15, 0.0, -c.amp);
        break;
      }
      case Chore::Kind::kWeightShift: {
        const double e = envelope(tau, c.dur, 1.0);
        dp_b->y() += c.amp * e * std::sin(w);
        ypr->z() += 0.6 * c.amp * e * std::sin(w);  // ~3.5 deg of pelvic obliquity per 0.1 m
        break;
      }
      case Chore::Kind::kHoseWork: {
        const double e = envelope(tau, c.dur, 1.0);
        dp_b->x() += c.amp * e * std::sin(w);
        dp_b->z() += 0.15 * c.amp * e * std::sin(w + 0.7);
        ypr->y() += 0.8 * c.amp * e * std::sin(w + 0.5);
        break;
      }
    }
  }
}

double Walk::gait_phase(double phi) const {
  // eps(phi) - eps(0): the gait phase starts at 0 like phi (no contact at the very start).
  double e = 0.0;
  for (const Wobble& w : wobble_)
    e += w.amp * (std::sin(2.0 * kPi * phi / w.period + w.phase) - std::sin(w.phase));
  // Asymmetric step times: a stride-frequency term, 0 at even phases and -asym_time at odd ones,
  // delays the odd (left) contacts: left steps last 1 + asym_time, right ones 1 - asym_time.
  const double a = walker_.gait.asym_time;
  if (a != 0.0) e += 0.5 * a * (std::cos(kPi * phi) - 1.0);
  return phi + e;
}

double Walk::waist_drop(double a2) const {
  const double r = walker_.gait.bounce2, psi = walker_.gait.bounce2_phase;
  if (r == 0.0) return (walker_.stand_upright ? 1.0 : 0.0) + std::cos(a2);
  // A second harmonic (the lower back's double-humped vertical acceleration, heel strike and
  // push-off) that keeps the pendulum's geometry: the top at mid-stance (a double zero), the
  // drop at contact the pendulum's, and for r <= 0.3 one low point a step (the drop's slope is
  // -2 cos(a2/2) (sin(a2/2) + r sin(3 a2/2 + psi)), whose bracket rises through its one zero,
  // within 2 asin(r) of contact: at or after it, in the double support, for psi in [-pi, 0]).
  const double drop =
      (1.0 + std::cos(a2)) * (1.0 + r * std::cos(a2 + psi)) / (1.0 + r * std::cos(psi));
  return drop - (walker_.stand_upright ? 0.0 : 1.0);
}

double Walk::mid_stance_phase_from(double phi) const {
  const double target = std::ceil(gait_phase(phi) - 0.5 - 1e-9) + 0.5;
  double lo = phi, hi = phi + phase_span_;  // gait_phase gains at least 1 over the span
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (gait_phase(mid) < target ? lo : hi) = mid;
  }
  return hi;
}

double Walk::step_length_at(double v) const {
  return walker_.step_coeff * std::sqrt(std::max(v, 0.0));
}

void Walk::eval_move(const Segment& s, double tau, double* d, double* v, double* phi,
                     double* cadence) const {
  // Step length s = c sqrt(v) and cadence f = v / s = sqrt(v) / c, so phi = integral sqrt(v)/c dt.
  // With the cosine ramps v = V (1 - cos x)/2, sqrt(v) = sqrt(V) sin(x/2): closed forms throughout.
  if (cadence) *cadence = 0.0;
  if (!s.pieces.empty()) {
    double u = std::clamp(tau, 0.0, s.t1 - s.t0);
    for (std::size_t i = 0; i < s.pieces.size(); ++i) {
      if (u <= s.pieces[i].dur || i + 1 == s.pieces.size()) {
        double f = 0.0;
        eval_piece(s.pieces[i], u, d, v, phi, &f);
        if (cadence) *cadence = f;
        return;
      }
      u -= s.pieces[i].dur;
    }
  }
  const double V = s.v;
  const double k = std::sqrt(V) / walker_.step_coeff;
  tau = std::clamp(tau, 0.0, s.ta + s.tc + s.td);
  if (tau < s.ta) {
    const double x = kPi * tau / s.ta;
    *v = 0.5 * V * (1.0 - std::cos(x));
    *d = s.d0 + 0.5 * V * (tau - s.ta / kPi * std::sin(x));
    *phi = s.phi0 + k * (2.0 * s.ta / kPi) * (1.0 - std::cos(0.5 * x));
    return;
  }
  const double phi_a = k * (2.0 * s.ta / kPi);
  if (tau < s.ta + s.tc || s.td <= 0.0) {
    const double u = tau - s.ta;
    *v = V;
    *d = s.d0 + 0.5 * V * s.ta + V * u;
    *phi = s.phi0 + phi_a + k * u;
    return;
  }
  const double u = tau - s.ta - s.tc;
  const double x = kPi * u / s.td;
  *v = 0.5 * V * (1.0 + std::cos(x));
  *d = s.d0 + 0.5 * V * s.ta + V * s.tc + 0.5 * V * (u + s.td / kPi * std::sin(x));
  *phi = s.phi0 + phi_a + k * s.tc + k * (2.0 * s.td / kPi) * std::sin(0.5 * x);
}

void Walk::eval_piece(const Piece& p, double u, double* d, double* v, double* phi,
                      double* f) const {
  u = std::clamp(u, 0.0, p.dur);
  const double x = p.dur > 0.0 ? kPi * u / p.dur : 0.0;
  *f = 0.0;
  switch (p.kind) {
    case Piece::Kind::kRampUp: {  // as eval_move's ramp up
      const double k = std::sqrt(p.v1) / walker_.step_coeff;
      *v = 0.5 * p.v1 * (1.0 - std::cos(x));
      *d = p.d0 + 0.5 * p.v1 * (u - p.dur / kPi * std::sin(x));
      *phi = p.phi0 + k * (2.0 * p.dur / kPi) * (1.0 - std::cos(0.5 * x));
      return;
    }
    case Piece::Kind::kRampDown: {  // as eval_move's ramp down
      const double k = std::sqrt(p.v0) / walker_.step_coeff;
      *v = 0.5 * p.v0 * (1.0 + std::cos(x));
      *d = p.d0 + 0.5 * p.v0 * (u + p.dur / kPi * std::sin(x));
      *phi = p.phi0 + k * (2.0 * p.dur / kPi) * std::sin(0.5 * x);
      return;
    }
    case Piece::Kind::kHold:
      *v = p.v0;
      *d = p.d0 + p.v0 * u;
      *f = p.f0;
      *phi = p.phi0 + p.f0 * u;
      return;
    case Piece::Kind::kBlend: {
      // w = (1 - cos x) / 2 from 0 to 1 and its integral: speed and cadence change smoothly.
      const double w = 0.5 * (1.0 - std::cos(x));
      const double integral_w = p.dur > 0.0 ? 0.5 * (u - p.dur / kPi * std::sin(x)) : 0.0;
      *v = p.v0 + (p.v1 - p.v0) * w;
      *d = p.d0 + p.v0 * u + (p.v1 - p.v0) * integral_w;
      *f = p.f0 + (p.f1 - p.f0) * w;
      *phi = p.phi0 + p.f0 * u + (p.f1 - p.f0) * integral_w;
      return;
    }
  }
}

bool Walk::time_turn(const UTurnPlan& u, std::string* err) {
  // The turn's cadence follows the walker's; its speed is what the plan asks (a pivot-like turn:
  // its path in so many steps), within what a walker does: no faster than its cruise, a lateral
  // acceleration at the turn's sharpest (curvature 2 turn / len) within kMaxTurnLateralAcc, and
  // a heading rate within kMaxTurnRate on average (twice that at its peak).
  const double fv = std::sqrt(speed_) / walker_.step_coeff;
  turn_f_ = u.cadence_ratio * fv;
  double v = u.turn_steps > 0.0 ? u.turn_len_m * turn_f_ / u.turn_steps : u.speed_ratio * speed_;
  const double angle = std::fabs(u.turn_rad);
  v = std::min({v, speed_, std::sqrt(kMaxTurnLateralAcc * u.turn_len_m / (2.0 * angle)),
                kMaxTurnRate * u.turn_len_m / angle});
  turn_v_ = v;
  // The legs must hold the ramps and blends at the fastest pace the stop's pacing may take.
  const double need = 0.5 * speed_ * kRampS + 0.5 * (speed_ + v) * kRampS;
  if (!(turn_f_ > 0.1 && v > 0.01) || u.leg_m < 2.0 * need) {
    if (err) *err = "walk: out and back: legs too short for the speed, or no turn cadence";
    return false;
  }
  return true;
}

void Walk::time_out_and_back(Segment* s, const UTurnPlan& u, double pace) const {
  using K = Piece::Kind;
  const double c = walker_.step_coeff;
  const double V = speed_, fv = std::sqrt(V) / c;
  const double v2 = pace * V, f2 = std::sqrt(v2) / c;  // the return leg's cruise
  const double vt = turn_v_, ft = turn_f_;
  s->pieces.clear();
  double d = s->d0, phi = s->phi0, t = s->t0;
  auto add = [&](K kind, double dur, double v0, double v1, double f0, double f1) {
    Piece p;
    p.kind = kind;
    p.dur = std::max(dur, 0.0);
    p.v0 = v0;
    p.v1 = v1;
    p.f0 = f0;
    p.f1 = f1;
    p.d0 = d;
    p.phi0 = phi;
    double v = 0.0, f = 0.0;
    eval_piece(p, p.dur, &d, &v, &phi, &f);
    s->pieces.push_back(p);
    t += p.dur;
  };
  add(K::kRampUp, kRampS, 0.0, V, 0.0, fv);
  add(K::kHold, (u.leg_m - 0.5 * V * kRampS - 0.5 * (V + vt) * kRampS) / V, V, V, fv, fv);
  add(K::kBlend, kRampS, V, vt, fv, ft);  // the steps before a turn slow down
  add(K::kHold, u.turn_len_m / vt, vt, vt, ft, ft);
  add(K::kBlend, kRampS, vt, v2, ft, f2);  // and the steps after it speed up
  add(K::kHold, (u.leg_m - 0.5 * (vt + v2) * kRampS - 0.5 * v2 * kRampS) / v2, v2, v2, f2, f2);
  add(K::kRampDown, kRampS, v2, 0.0, f2, 0.0);
  s->t1 = t;
}

void Walk::time_move(Segment* s, double len, double pace, double ta0) const {
  s->ta = ta0;
  s->td = kRampS;
  s->v = pace * speed_;
  if (len < 0.5 * s->v * (s->ta + s->td)) {  // a short hop: never reaches speed
    s->ta /= pace;
    s->td /= pace;
    s->v = 2.0 * len / (s->ta + s->td);
  }
  s->tc = std::max(0.0, (len - 0.5 * s->v * (s->ta + s->td)) / s->v);
  s->t1 = s->t0 + s->ta + s->tc + s->td;
}

double Walk::end_phase(const Segment& s) const {
  double d = 0.0, v = 0.0, phi = 0.0;
  eval_move(s, s.t1 - s.t0, &d, &v, &phi);
  return phi;
}

template <typename PhaseAt>
double Walk::pace_to_end_at_mid_stance(double phi0, PhaseAt phase_at) const {
  // Standing is the pendulum's top, so a walk ends at a mid-stance as it sets off from one: past
  // mid-stance, still going forward, the waist lowers onto the other leg, which takes the weight
  // (a contact) before the walker stands up straight. A walker stopping at a spot paces its
  // steps to arrive with its feet side by side: the pace (so the cadence and, by s = c sqrt(v),
  // the step length) that ends the move at the mid-stance nearest its natural end.
  constexpr double kSlowest = 0.5, kFastest = 2.0;  // the pace searched
  const double natural = phase_at(1.0);
  const double first = mid_stance_phase_from(phi0 + 1e-6);  // at least one contact
  double target = std::max(first, mid_stance_phase_from(natural - 0.5));
  if (target > phase_at(kSlowest)) target = std::max(first, mid_stance_phase_from(target - 1.3));
  if (target < phase_at(kFastest)) target = mid_stance_phase_from(target + 1e-6);
  double lo = kSlowest, hi = kFastest;  // the end phase falls with the pace
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    (phase_at(mid) > target ? lo : hi) = mid;
  }
  return std::clamp(0.5 * (lo + hi), kSlowest, kFastest);
}

double Walk::pace_to_mid_stance(Segment s, double len, double ta0) const {
  return pace_to_end_at_mid_stance(s.phi0, [&](double pace) {
    time_move(&s, len, pace, ta0);
    return end_phase(s);
  });
}

void Walk::add_contacts(const Segment& s, double phi, double phi_end, Rng& rng) {
  // Every integer gait phase crossed in this move, by bisection (it is monotonic).
  for (double kk = std::floor(gait_phase(phi)) + 1.0; kk <= gait_phase(phi_end); kk += 1.0) {
    double lo = 0.0, hi = s.t1 - s.t0;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      double dm = 0.0, vm = 0.0, pm = 0.0;
      eval_move(s, mid, &dm, &vm, &pm);
      (gait_phase(pm) < kk ? lo : hi) = mid;
    }
    double dm = 0.0, vm = 0.0, pm = 0.0;
    eval_move(s, hi, &dm, &vm, &pm);
    contacts_.push_back(s.t0 + hi);
    // Harder heel strikes at higher speed (~1.6 m/s^2 at 0.5 m/s, ~3 at 1.5 m/s), varying
    // step to step.
    // Left/right: the right (even) steps' strikes x (1 + asym_amp), the left ones' x (1 - it).
    const double side = std::fmod(kk, 2.0) == 0.0 ? 1.0 : -1.0;
    contact_amp_.push_back(walker_.heel_strike_gain * (0.9 + 1.4 * vm) * rng.uniform(0.85, 1.15) *
                           (1.0 + side * walker_.gait.asym_amp));
  }
}

double Walk::place_stop_chores(const WalkPlan& plan, std::size_t wp, double t) {
  double need = 0.0;
  for (const StopChore& sc : plan.stop_chores) {
    if (sc.waypoint != wp) continue;
    Chore c = sc.chore;
    c.t0 = (contacts_.empty() ? t : contacts_.back()) + sc.after_step_s;
    chores_.push_back(c);
    need = std::max(need, c.t0 + c.dur + sc.stand_after_s - t);
  }
  return need;
}

bool Walk::build_path(const WalkPlan& plan, std::string* err) {
  if (!plan.uturn.on) return path_.build(plan.waypoints, plan.corner_radius_m, err);
  if (plan.waypoints.size() != 2) {
    if (err) *err = "walk: an out-and-back walk has 2 waypoints (start, end)";
    return false;
  }
  return path_.build_out_and_back(plan.uturn.leg_m, plan.uturn.turn_len_m, plan.uturn.turn_rad,
                                  err) &&
         time_turn(plan.uturn, err);
}

void Walk::time_walk(Segment* s, const WalkPlan& plan, double len, double ta0) {
  if (!plan.uturn.on) {
    time_move(s, len, walker_.stand_upright ? pace_to_mid_stance(*s, len, ta0) : 1.0, ta0);
    return;
  }
  const Segment at_start = *s;
  const double pace = walker_.stand_upright
                          ? pace_to_end_at_mid_stance(s->phi0,
                                                      [&](double p) {
                                                        Segment m = at_start;
                                                        time_out_and_back(&m, plan.uturn, p);
                                                        return end_phase(m);
                                                      })
                          : 1.0;
  time_out_and_back(s, plan.uturn, pace);
  turn_t0_ = s->t0 + s->pieces[0].dur + s->pieces[1].dur + s->pieces[2].dur;
  turn_t1_ = turn_t0_ + s->pieces[3].dur;
}

bool Walk::build(const WalkPlan& plan, const WalkerProfile& walker, Rng& rng, std::string* err) {
  walker_ = walker;
  speed_ = plan.speed_mps;
  chores_ = plan.chores;
  segs_.clear();
  stops_.clear();
  contacts_.clear();
  contact_amp_.clear();
  turn_t0_ = turn_t1_ = turn_v_ = turn_f_ = 0.0;
  if (!(speed_ > 0.05 && speed_ < 3.0)) {
    if (err) *err = "walk: speed " + std::to_string(speed_) + " m/s out of range (0.05..3)";
    return false;
  }
  if (!(walker_.step_coeff > 0.1 && walker_.leg_length_m > 0.3)) {
    if (err) *err = "walk: implausible walker (step_coeff, leg_length_m)";
    return false;
  }
  const auto& wps = plan.waypoints;
  const std::size_t n = wps.size();
  if (!build_path(plan, err)) return false;

  // The shape's peak second derivative, to scale heel strikes to a peak acceleration.
  hs_norm_ = 0.0;
  for (int i = 1; i <= 4000; ++i) {
    const double x = 2.0 * i / 4000.0;
    hs_norm_ = std::max(hs_norm_, std::exp(-x) * x * x * (x * x - 8.0 * x + 12.0));
  }

  // ~2.5 % step-time variability by default (each sine changes the step interval by
  // amp * 2 pi / period), scaled to the walker's; d eps / d phi stays below 0.09 by default
  // (0.17 at 5 %, 0.25 with a 5 % step-time asymmetry), so phi_g is monotonic and every contact
  // is unique.
  const double periods[4] = {2.3, 3.7, 6.1, 11.3};
  const double cv_scale = walker_.gait.step_time_cv / 0.025;
  double slope = kPi * 0.5 * std::fabs(walker_.gait.asym_time);
  for (int i = 0; i < 4; ++i) {
    wobble_[i].amp = 0.01 * rng.uniform(0.7, 1.3) * cv_scale;
    wobble_[i].period = periods[i] * rng.uniform(0.9, 1.1);
    wobble_[i].phase = rng.uniform(0.0, 2.0 * kPi);
    slope += wobble_[i].amp * 2.0 * kPi / wobble_[i].period;
  }
  if (!(slope < 0.5)) {
    if (err) *err = "walk: gait shape: step-time variability and asymmetry too large";
    return false;
  }
  phase_span_ = std::max(1.2, 1.05 / (1.0 - slope));

  double t = 0.0, d = 0.0, phi = 0.0;
  auto add_stand = [&](std::size_t wp, double dur, bool spin) {
    Segment s;
    s.moving = false;
    s.t0 = t;
    s.d0 = s.d1 = d;
    s.phi0 = phi;
    Vec2 p;
    double h = 0.0;
    path_.eval(d, &p, &h);
    s.h0 = h;
    if (spin) {
      s.h0 = path_.heading_in(wp);
      double dh = wrap_pi(path_.heading_out(wp) - s.h0);
      const double sign = wps[wp].spin_deg > 0.0 ? 1.0 : -1.0;
      if (std::fabs(dh) > 179.0 * kDegToRad) {
        dh = sign * std::fabs(dh);
      } else if (dh * sign < 0.0) {
        dh -= (dh > 0.0 ? 1.0 : -1.0) * 2.0 * kPi;  // the long way round, as asked
      }
      s.dh = dh;
      s.spin_dur = std::fabs(dh) / kSpinRate;
      dur = std::max(dur, s.spin_dur + 2.0);
      s.spin_t0 = 0.5 * (dur - s.spin_dur);
    }
    s.t1 = t + dur;
    segs_.push_back(s);
    Stop st;
    st.t0 = t;
    st.t1 = s.t1;
    st.waypoint = wp;
    st.checkpoint = wps[wp].checkpoint;
    stops_.push_back(st);
    t = s.t1;
  };

  bool first_move = true;
  if (!plan.start_walking) add_stand(0, std::max(plan.initial_stand_s, 0.5), false);
  for (std::size_t i = 1; i < n; ++i) {
    const bool last = (i + 1 == n);
    if (!last && !(wps[i].stop_s > 0.0)) continue;
    const double target = path_.waypoint_distance(i);
    const double len = target - d;
    if (len > 1e-6) {
      Segment s;
      s.moving = true;
      s.t0 = t;
      s.d0 = d;
      s.d1 = target;
      // Standing is the pendulum's top (legs straight, as at mid-stance), not wherever the last
      // walk's phase stopped: a walk sets off from mid-stance, so its first contact comes half a
      // step later (the body moves about half a step to it: the feet were side by side).
      if (walker_.stand_upright) phi = mid_stance_phase_from(phi);
      s.phi0 = phi;
      const double ta0 = (first_move && plan.start_walking) ? 0.0 : kRampS;
      time_walk(&s, plan, len, ta0);
      double v_end = 0.0, d_end = 0.0, phi_end = 0.0;
      eval_move(s, s.t1 - s.t0, &d_end, &v_end, &phi_end);
      add_contacts(s, phi, phi_end, rng);
      segs_.push_back(s);
      t = s.t1;
      d = target;
      phi = phi_end;
      first_move = false;
    }
    const double dur =
        last ? (wps[i].stop_s > 0.0 ? wps[i].stop_s : plan.final_stand_s) : wps[i].stop_s;
    add_stand(i, std::max(dur, place_stop_chores(plan, i, t)), wps[i].spin_deg != 0.0 && !last);
  }
  duration_ = t;
  return true;
}

Walk::Base Walk::base(double t) const {
  Base b;
  t = std::clamp(t, 0.0, duration_);
  auto it = std::upper_bound(segs_.begin(), segs_.end(), t,
                             [](double v, const Segment& s) { return v < s.t0; });
  const Segment& s = (it == segs_.begin()) ? segs_.front() : *(it - 1);
  const double tau = t - s.t0;
  if (s.moving) {
    eval_move(s, tau, &b.d, &b.v, &b.phi, &b.cadence);
    Vec2 p;
    path_.eval(b.d, &p, &b.heading);
  } else {
    b.d = s.d0;
    b.v = 0.0;
    b.phi = s.phi0;
    b.heading = s.h0;
    if (s.spin_dur > 0.0) {
      const double x = std::clamp((tau - s.spin_t0) / s.spin_dur, 0.0, 1.0);
      b.heading = s.h0 + s.dh * 0.5 * (1.0 - std::cos(kPi * x));
    }
  }
  return b;
}

long Walk::steps_at(double t) const {
  return static_cast<long>(std::upper_bound(contacts_.begin(), contacts_.end(), t) -
                           contacts_.begin());
}

Walk::Pose Walk::pose(double t) const {
  const Base b = base(t);
  Vec2 p2;
  double path_heading = 0.0;
  path_.eval(b.d, &p2, &path_heading);
  const double g = std::clamp(b.v / speed_, 0.0, 1.5);  // gait intensity
  const double s = b.cadence > 0.0 ? b.v / b.cadence : step_length_at(b.v);
  const double L = walker_.leg_length_m;
  const double bounce = s * s / (8.0 * L);  // inverted pendulum: peak-to-peak vertical excursion
  const double pg = gait_phase(b.phi);
  const double a2 = 2.0 * kPi * pg;  // step-frequency angle (contact at multiples of 2 pi)
  const double a1 = kPi * pg;        // stride-frequency angle

  const GaitShape& sh = walker_.gait;
  // By default fastest at contact (lowest point), slowest at mid-stance (top):
  // speed = v (1 + surge cos(a2 + phase)).
  double fwd = sh.surge_frac * s / (2.0 * kPi) * std::sin(a2 + sh.surge_phase);
  double lat = kSwayM * g * std::sin(a1);
  // The stance leg vaults the body over it: highest at mid-stance (the leg straight, as when
  // standing), lowest at contact; standing upright, it never rises above its standing height.
  // Right (even) steps drop x (1 + asym_amp), left ones x (1 - it), blended over the stride.
  const double side_gain = 1.0 + sh.asym_amp * std::cos(a1);
  double z = L - 0.5 * bounce * side_gain * waist_drop(a2);
  double pitch_hs = 0.0;

  const long k = steps_at(t);
  for (long j = k - 1; j >= 0 && j >= k - 2; --j) {
    const std::size_t jj = static_cast<std::size_t>(j);
    const double tau = t - contacts_[jj];
    if (tau < 0.0 || tau > kHeelWindow) continue;
    const double x = tau / kHeelTau0;
    const double shape = x * x * x * x * std::exp(-x);  // peak 256 e^-4 = 4.69 at x = 4
    const double amp = contact_amp_[jj];
    const double kz = amp * kHeelTau0 * kHeelTau0 / hs_norm_;
    z += kz * shape;
    fwd -= 0.5 * kz * shape;  // the braking impulse of the landing foot, half the vertical
    pitch_hs += kHeelPitchRad * (amp / 2.5) * shape / 4.6888;
  }

  double yaw = sh.yaw_rad * g * std::sin(a1 + sh.yaw_phase);
  double roll = sh.roll_rad * g * std::cos(a1 + sh.roll_phase);
  double pitch = sh.pitch_rad * g * std::sin(a2 - 0.5 * kPi + sh.pitch_phase) + pitch_hs;
  if (!chores_.empty()) {
    Vec3 dp, ypr;
    chore_offset(t, &dp, &ypr);
    fwd += dp.x();
    lat += dp.y();
    z += dp.z();
    yaw += ypr.x();
    pitch += ypr.y();
    roll += ypr.z();
  }

  Pose out;
  const double c = std::cos(b.heading), sn = std::sin(b.heading);
  out.p = Vec3(p2.x() + c * fwd - sn * lat, p2.y() + sn * fwd + c * lat, z);
  out.q_wb = rot_z(b.heading + yaw) * rot_y(pitch) * rot_x(roll);
  out.heading = b.heading;
  return out;
}

}  // namespace hips::sim
