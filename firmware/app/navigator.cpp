#include "firmware/app/navigator.hpp"

#include <algorithm>

#include "firmware/estimation/avx_clones.hpp"

namespace hips::app {
namespace {

constexpr double kChunkS = 0.25;                      // initial-alignment chunk
constexpr double kStillAccStd = 0.25;                 // m/s^2 per axis within a still chunk
constexpr double kStillGyrStd = 1.5 * kDegToRad;      // rad/s per axis within a still chunk
constexpr double kZaruChunkS = 0.5;                   // one zero-rate update per half second still
constexpr double kMaxAccNorm = 16.0 * 9.80665 * 1.5;  // beyond any MEMS full scale: garbage
constexpr double kMaxGyrNorm = 70.0;    // rad/s (4000 deg/s): twice the widest MEMS full scale
constexpr double kMaxMagNorm = 5000.0;  // uT: a hundred times the Earth's field

Vec3 stddev(const Vec3& sum, const Vec3& sum2, long n) {
  if (n < 2) return Vec3::Zero();
  const double dn = static_cast<double>(n);
  const Vec3 mean = sum / dn;
  return (sum2 / dn - mean.cwiseProduct(mean)).cwiseMax(0.0).cwiseSqrt();
}

}  // namespace

void Navigator::Accum::add(const Accum& o) {
  acc += o.acc;
  acc2 += o.acc2;
  gyr += o.gyr;
  gyr2 += o.gyr2;
  mag += o.mag;
  n += o.n;
  n_gyr += o.n_gyr;
  n_mag += o.n_mag;
  dur_s += o.dur_s;
}

Navigator::Navigator(const estimation::NavigatorSettings& s, AttitudeKind kind, const Quat& q_bs,
                     const StartPose& start, TrackSink* sink, PositionCorrector* corrector)
    : s_(s),
      q_bs_(q_bs.normalized()),
      R_bs_(q_bs_.toRotationMatrix()),
      start_(start),
      sink_(sink),
      corrector_(corrector),
      ekf_(s.attitude),
      cf_(s.attitude, estimation::ComplementarySettings{}),
      att_(kind == AttitudeKind::kEkf ? static_cast<estimation::AttitudeEstimator*>(&ekf_)
                                      : static_cast<estimation::AttitudeEstimator*>(&cf_)),
      activity_(s.activity),
      steps_(s.step),
      gate_(s.gait),
      mount_(s.mount),
      posture_(s.gait),
      cues_(s.gait),
      inv_posture_average_s_(1.0 / s.gait.posture_average_s),
      contact_delay_us_(static_cast<int64_t>(2.0 / (2.0 * kPi * s.step.lp_cutoff_hz) * 1e6)) {
  pdr_.reset(start.p, start.sigma_m);
}

double Navigator::mount_yaw_rad() const {
  return start_.heading_rad ? mount_applied_rad_ : mount_.yaw_offset_rad();
}

double Navigator::heading_rad() const {
  return wrap_pi(heading_of(att_->q_ws()) + mount_yaw_rad());
}

void Navigator::emit(int64_t t_us, TrackEvent ev, double step_len) {
  if (!sink_) return;
  TrackRow r;
  r.t_us = t_us;
  r.x = pdr_.p().x();
  r.y = pdr_.p().y();
  r.z = 0.0;  // horizontal dead reckoning: the track's z column is 0
  r.heading_deg = heading_rad() * kRadToDeg;
  if (r.heading_deg <= -180.0) r.heading_deg += 360.0;
  r.var_x = pdr_.P()(0, 0);
  r.cov_xy = pdr_.P()(0, 1);
  r.var_y = pdr_.P()(1, 1);
  r.activity = activity_.activity();
  r.steps = stats_.steps;
  r.step_len_m = step_len;
  r.event = ev;
  if (stats_.mount_estimated) r.mount_deg = stats_.mount_yaw_deg;
  sink_->on_row(r);
}

void Navigator::align_from_mean_gravity(bool from_still) {
  const Accum& a = from_still ? still_run_ : all_;
  if (a.n == 0) return;
  const Vec3 acc_mean = a.acc / static_cast<double>(a.n);
  estimation::StillWindow w;
  const estimation::StillWindow* wp = nullptr;
  if (from_still && a.n_gyr > 1) {
    w.gyr_mean = a.gyr / static_cast<double>(a.n_gyr);
    w.gyr_std = stddev(a.gyr, a.gyr2, a.n_gyr);
    w.duration_s = a.dur_s;
    wp = &w;
  }
  Vec3 mag_mean;
  const Vec3* mp = nullptr;
  if (a.n_mag > 0 && s_.attitude.use_magnetometer) {
    mag_mean = a.mag / static_cast<double>(a.n_mag);
    mp = &mag_mean;
  }
  double yaw = start_.heading_rad.value_or(0.0);
  const double* yp = start_.heading_rad ? &yaw : nullptr;
  if (!from_still && start_.heading_rad)
    yaw = heading_of(att_->q_ws());  // walked since: keep propagating
  att_->initialize(acc_mean, wp, mp, yp);
  stats_.initialized = true;
  stats_.initialized_from_still = from_still;
}

void Navigator::initial_alignment(const ImuSample& b, double dt) {
  chunk_.acc += b.acc;
  chunk_.acc2 += b.acc.cwiseProduct(b.acc);
  ++chunk_.n;
  if (b.has_gyr) {
    chunk_.gyr += b.gyr;
    chunk_.gyr2 += b.gyr.cwiseProduct(b.gyr);
    ++chunk_.n_gyr;
  }
  chunk_.dur_s += dt;
  if (chunk_.dur_s < kChunkS) return;
  const bool still =
      chunk_.n > 2 && stddev(chunk_.acc, chunk_.acc2, chunk_.n).maxCoeff() < kStillAccStd &&
      (chunk_.n_gyr < 2 || stddev(chunk_.gyr, chunk_.gyr2, chunk_.n_gyr).maxCoeff() < kStillGyrStd);
  all_.add(chunk_);
  if (still) {
    still_run_.add(chunk_);
  } else {
    still_run_ = Accum{};
  }
  chunk_ = Accum{};
  if (still_run_.dur_s >= s_.init_still_s) {
    align_from_mean_gravity(true);
  } else if (all_.dur_s >= s_.init_timeout_s) {
    align_from_mean_gravity(false);
  }
}

void Navigator::level_mount_if_degenerate(const Vec3& acc_s) {
  // The heading is that of the body x axis. A mounting (or the default "sensor x forward" on
  // a unit worn otherwise) that puts x near the vertical leaves it undefined: every step's
  // direction would be noise. Then the body frame is levelled by the smallest rotation that
  // takes the measured up to body z; x becomes a horizontal sensor axis, so the track keeps
  // its distances and turns, rotated by a constant. Configure mount-rpy-deg to fix the rotation.
  const double n = acc_s.norm();
  if (!(n > 0.5 * kGravity && n < 2.0 * kGravity)) return;
  const Vec3 up_b = q_bs_ * (acc_s / n);  // specific force at rest points up
  if (std::abs(up_b.x()) < std::cos(30.0 * kDegToRad)) return;
  q_bs_ = (estimation::rotation_between(up_b, Vec3::UnitZ()) * q_bs_).normalized();
  stats_.mount_levelled = true;
}

[[gnu::always_inline]] inline bool Navigator::to_body_frame(const ImuSample& raw_in, ImuSample& b) {
  ImuSample raw = raw_in;
  if (have_calib_) calibration::apply(calib_, raw);
  b = raw;
  // Squared norms against squared bounds: no square root per sample.
  if (b.has_acc && (!b.acc.allFinite() || b.acc.squaredNorm() > kMaxAccNorm * kMaxAccNorm))
    b.has_acc = false;
  if (b.has_gyr && (!b.gyr.allFinite() || b.gyr.squaredNorm() > kMaxGyrNorm * kMaxGyrNorm))
    b.has_gyr = false;
  if (!b.has_acc && !b.has_gyr) {
    ++stats_.imu_nonfinite;
    return false;
  }
  if (b.has_acc != raw.has_acc || b.has_gyr != raw.has_gyr) ++stats_.imu_nonfinite;
  if (!have_imu_ && b.has_acc) {
    level_mount_if_degenerate(b.acc);
    R_bs_ = q_bs_.toRotationMatrix();
  }
  // Into the body frame (x forward, y left, z up when standing).
  if (b.has_acc) b.acc = R_bs_ * b.acc;
  if (b.has_gyr) b.gyr = R_bs_ * b.gyr;
  return true;
}

void Navigator::start_at(const ImuSample& b) {
  have_imu_ = true;
  last_imu_us_ = b.t_us;
  stats_.first_t_us = b.t_us;
  stats_.last_t_us = b.t_us;
  ++stats_.imu;
  double yaw = start_.heading_rad.value_or(0.0);
  att_->initialize(b.acc, nullptr, nullptr, start_.heading_rad ? &yaw : nullptr);
  last_acc_b_ = b.acc;
  if (corrector_) corrector_->on_position(b.t_us, pdr_.p(), pdr_.P());
  emit(b.t_us, TrackEvent::kStart);
  if (sink_) sink_->on_attitude(b.t_us, q_ws());
}

[[gnu::always_inline]] inline bool Navigator::advance_attitude(const ImuSample& b, double& dt) {
  if (b.t_us <= last_imu_us_) {
    ++stats_.imu_time_rejected;  // duplicated or backwards timestamp
    return false;
  }
  dt = static_cast<double>(b.t_us - last_imu_us_) * 1e-6;
  last_imu_us_ = b.t_us;
  stats_.last_t_us = b.t_us;
  ++stats_.imu;
  if (dt > s_.max_gap_s) {
    // A gap: the motion in it is unknown. Bridge it by growing the uncertainty; do not
    // integrate the gyro over it (its last reading says nothing about the gap).
    ++stats_.imu_gaps;
    ImuSample no_gyro = b;
    no_gyro.has_gyr = false;
    att_->on_imu(no_gyro, dt);
    pdr_.inflate(std::min(dt, 600.0) * 0.5);  // up to ~0.7 m/sqrt(s) of unknown walking
    steps_.reset();
    gate_.reset();
    cues_.reset();
    mount_.on_gap();          // its strides start over; its estimate stays (the unit did not move)
    head_c_ = head_s_ = 0.0;  // the next step's heading from after the gap
    window_start_us_ = kNoWindowStart;
    dt = 0.01;
  } else {
    att_->on_imu(b, dt);
  }
  return true;
}

[[gnu::always_inline]] inline void Navigator::follow_posture(const Quat& q_wb, const ImuSample& b,
                                                             double dt, double cos_h,
                                                             double sin_h) {
  const Vec3 gyr_w = q_wb * b.gyr;
  cues_.update(dt, steps_.filtered(), mount_.horizontal_filtered(), b.has_gyr ? &gyr_w : nullptr,
               cos_h, sin_h);
  const Vec3 up_b = estimation::unrotate_unit_z(q_wb);
  // The posture over about a stride: a thigh's or an arm's swing (a phone in a pocket) averages
  // out, a bend or a crouch held for seconds does not.
  up_lp_ += std::min(1.0, dt * inv_posture_average_s_) * (up_b - up_lp_);
  if (stats_.initialized && !posture_.known()) posture_.set(up_lp_);
}

[[gnu::always_inline]] inline int Navigator::offer_candidate(const estimation::StepEvent& ev) {
  estimation::GaitGate::Candidate c;
  c.ev = ev;
  c.length_m = steps_.length(ev, s_.step_k);
  // The window's heading with the mounting offset the attitude carries added back: a rotation
  // applied before the step is counted (a held bout start's refinement) moves it no more.
  c.heading_rad = close_window(ev) + mount_applied_rad_;
  const bool upright = upright_at(ev);
  const estimation::GaitPeriod& gp = steps_.gait_period();
  // The strides' repetition is asked only to confirm a bout (a loop over a stride's samples).
  const bool repeat = gate_.confirmed() || cues_.strides_repeat(ev.period_s);
  c.lead = cues_.forward_lead();
  c.lead_mag = cues_.forward_lead_magnitude();
  // In a confirmed bout each of the gait's swings bounces; a bout's first swings set off from a
  // standstill (the weight shift and push-off move the pelvis forward and sideways first) and a
  // pivot's short swings turn it: neither is held to it (the 10 m walk test lost its first steps).
  const bool bounced = cues_.swing_bounces() || !gate_.confirmed() || ev.short_swing;
  cues_.on_candidate(ev.period_s);
  return gate_.offer(c, upright && cues_.gait_like() && bounced,
                     {gp.step_period_s(), gp.correlation(), repeat}, &released_);
}

double Navigator::heading_at(int64_t t_us, double fallback) const {
  const std::size_t n = recent_heading_.size();
  for (std::size_t k = 1; k <= recent_filled_; ++k) {
    const HeadingAt& h = recent_heading_[(recent_next_ + n - k) % n];
    if (h.t_us <= t_us) return std::atan2(h.s, h.c);
  }
  return fallback;  // before the samples kept
}

void Navigator::keep_recent_heading(int64_t t_us, double c, double s) {
  const std::size_t n = recent_heading_.size();
  if (recent_filled_ > 0 &&
      t_us - recent_heading_[(recent_next_ + n - 1) % n].t_us < kRecentSpacingUs)
    return;
  recent_heading_[recent_next_] = {t_us, c, s};
  recent_next_ = (recent_next_ + 1) % n;
  recent_filled_ = std::min(recent_filled_ + 1, n);
}

void Navigator::turn_recent_headings(double delta) {
  const double c = std::cos(delta), s = std::sin(delta);
  for (HeadingAt& h : recent_heading_) h = {h.t_us, c * h.c - s * h.s, s * h.c + c * h.s};
}

double Navigator::close_window(const estimation::StepEvent& ev) {
  double heading = std::atan2(head_s_, head_c_);
  // Standing (a bout's held candidates): the heading at the step's contact, its middle. At the
  // recognition, later, the pelvis has swung on, or the walker has begun to turn.
  if (head_instant_) heading = heading_at(ev.peak_t_us - contact_delay_us_, heading);
  head_instant_ = false;
  // The pelvis covers a step from one mid-stance to the next, its foot contact in the middle
  // (standing is a mid-stance). A step's heading is averaged over as much of its own step as is
  // known at its recognition: from the mid-stance before its contact. A window from the last
  // recognition opens lag after the last contact, in the last step's second half when the
  // recognition comes before mid-stance: in a turn every step's direction lagged
  // (docs/design.md, tools/robustness/assembly.py). The contact is the filtered peak less the
  // detection low-pass's delay (two one-pole stages: 2 / (2 pi f_c)); the next step's window
  // opens half a period after it, at the next mid-stance.
  const double period_s = ev.period_s > 0.0 ? ev.period_s : steps_.gait_period().step_period_s();
  const int64_t mid_stance_us =
      ev.peak_t_us - contact_delay_us_ + static_cast<int64_t>(0.5 * period_s * 1e6);
  // Open it now, and again at the mid-stance: a candidate sooner than that (a quicker step) has
  // the window from this recognition, as before. No period yet, or recognised past mid-stance:
  // from now.
  head_c_ = head_s_ = 0.0;
  window_start_us_ = period_s > 0.0 && mid_stance_us > ev.t_us ? mid_stance_us : kNoWindowStart;
  return heading;
}

[[gnu::always_inline]] inline void Navigator::zero_rate_update(const ImuSample& b, double dt,
                                                               estimation::Activity act) {
  // Standing still and quiet; chunks of half a second.
  if (!(stats_.initialized && act == estimation::Activity::kStill && activity_.quiet() &&
        b.has_gyr)) {
    zaru_ = Accum{};
    return;
  }
  zaru_.gyr += b.gyr;
  zaru_.gyr2 += b.gyr.cwiseProduct(b.gyr);
  ++zaru_.n_gyr;
  zaru_.dur_s += dt;
  if (zaru_.dur_s < kZaruChunkS) return;
  estimation::StillWindow w;
  w.gyr_mean = zaru_.gyr / static_cast<double>(zaru_.n_gyr);
  w.gyr_std = stddev(zaru_.gyr, zaru_.gyr2, zaru_.n_gyr);
  w.duration_s = zaru_.dur_s;
  att_->on_still(w);
  zaru_ = Accum{};
}

// The helpers above are on_imu's steps, inlined: per sample, a call costs more than their work.
[[gnu::always_inline]] inline void Navigator::on_imu(const ImuSample& raw_in) {
  ImuSample b;
  if (!to_body_frame(raw_in, b)) return;
  if (!have_imu_) {
    if (b.has_acc) start_at(b);  // the first sample must give gravity
    return;
  }
  double dt = 0.0;
  if (!advance_attitude(b, dt)) return;
  if (!b.has_acc) b.acc = last_acc_b_;
  last_acc_b_ = b.acc;

  if (!stats_.initialized) initial_alignment(b, dt);

  const Quat q_wb = att_->q_ws();
  const Vec3 acc_w = q_wb * b.acc;
  const double a_v = acc_w.z() - kGravity;
  estimation::StepEvent ev;
  const bool candidate = steps_.update(b.t_us, dt, a_v, &ev);
  // The heading's cosine and sine straight from the body x axis's horizontal part (no
  // atan2/cos/sin: the same values to an ulp); a vertical x axis reads as heading 0.
  const Vec3 x_w = estimation::rotate_unit_x(q_wb);
  const double x_h = std::sqrt(x_w.x() * x_w.x() + x_w.y() * x_w.y());
  const double inv_h = x_h > 0.0 ? 1.0 / x_h : 0.0;
  const double cos_h = x_h > 0.0 ? x_w.x() * inv_h : 1.0;
  const double sin_h = x_h > 0.0 ? x_w.y() * inv_h : 0.0;
  follow_posture(q_wb, b, dt, cos_h, sin_h);

  if (b.t_us >= window_start_us_) {  // the next step's window opens
    head_c_ = head_s_ = 0.0;
    window_start_us_ = kNoWindowStart;
  }
  head_c_ += cos_h;
  head_s_ += sin_h;
  keep_recent_heading(b.t_us, cos_h, sin_h);

  const int counted = candidate ? offer_candidate(ev) : 0;
  for (int i = 0; i < counted; ++i) count_step(b.t_us, released_[static_cast<std::size_t>(i)]);
  const bool stepped = counted > 0;
  const estimation::Activity act = activity_.update(
      b.t_us, a_v, stepped,
      stepped ? released_[static_cast<std::size_t>(counted - 1)].ev.period_s : 0.0);
  const bool walking = act == estimation::Activity::kWalk && gate_.confirmed();
  if (walking) posture_.learn(up_lp_, dt);
  update_mount(acc_w, cos_h, sin_h, dt, walking);

  if (act != last_activity_) {
    last_activity_ = act;
    emit(b.t_us, TrackEvent::kActivity);
  }
  if (corrector_) {
    double dh = 0.0, dh_sigma = 0.0;
    const bool corrected = corrector_->on_time(b.t_us, pdr_.p_mut(), pdr_.P_mut(), &dh, &dh_sigma);
    apply_correction(b.t_us, corrected, dh, dh_sigma);
  }
  zero_rate_update(b, dt, act);
  if (act == estimation::Activity::kStill && !stepped) {
    // Standing: the heading of the next step is the one the wearer sets off in. (So each of a
    // bout's first candidates, held before the first counts, has the heading at its contact,
    // close_window: giving them their windows measured worse on the robustness benchmark, README;
    // the heading at the recognition put a step that ends in a turn into the turn.)
    head_c_ = cos_h;
    head_s_ = sin_h;
    head_instant_ = true;
  }
  if (sink_) sink_->on_attitude(b.t_us, q_ws());
}

bool Navigator::upright_at(const estimation::StepEvent& ev) {
  const bool in_cadence =
      static_cast<double>(ev.peak_t_us - last_candidate_us_) * 1e-6 <= s_.gait.max_interval_s;
  last_candidate_us_ = ev.peak_t_us;
  if (posture_.upright(up_lp_)) {
    lean_run_ = 0;
    return true;
  }
  // Candidates keep coming at a cadence in one steady lean: the unit was re-seated (a phone put
  // into a pocket), not a bend: nobody takes a gait's worth of steps bent over. The posture is
  // this. A unit turned about by hand changes its lean all the time and never gets here.
  const bool steady = lean_run_ > 0 && posture_.close(lean_anchor_, up_lp_);
  if (in_cadence && steady) {
    ++lean_run_;
  } else {
    lean_run_ = 1;
    lean_anchor_ = up_lp_;
  }
  if (lean_run_ < s_.gait.relearn_steps) return false;
  posture_.set(up_lp_);
  lean_run_ = 0;
  return true;
}

HIPS_AVX_CLONES void Navigator::update_mount(const Vec3& a_w, double c, double s, double dt,
                                             bool walking) {
  mount_.update(dt, Vec2(c * a_w.x() + s * a_w.y(), -s * a_w.x() + c * a_w.y()), steps_.filtered(),
                walking);
}

void Navigator::count_step(int64_t t_us, const estimation::GaitGate::Candidate& c) {
  const double len = c.length_m;
  att_->on_walked(len);
  mount_.on_step(c.heading_rad);
  if (mount_.locked()) {
    stats_.mount_estimated = true;
    stats_.mount_yaw_deg = mount_.yaw_offset_rad() * kRadToDeg;
    stats_.mount_coherence = mount_.coherence();
  }
  weinberg_sum_ += std::pow(std::max(0.0, c.ev.a_max - c.ev.a_min), 0.25);
  const double var_len = std::pow(s_.step.length_sigma_frac * len, 2);
  const double var_h = att_->yaw_var() + s_.heading_gait_sigma_rad * s_.heading_gait_sigma_rad;
  pdr_.step(len, wrap_pi(c.heading_rad + mount_yaw_rad() - mount_applied_rad_), var_len, var_h);
  follow_mounting();
  ++stats_.steps;
  stats_.distance_m += len;
  last_step_len_ = len;
  if (corrector_) corrector_->on_position(t_us, pdr_.p(), pdr_.P());
  emit(t_us, TrackEvent::kStep, len);
}

void Navigator::follow_mounting() {
  if (!start_.heading_rad || !mount_.locked()) return;
  const double refinement = wrap_pi(mount_.yaw_offset_rad() - mount_applied_rad_);
  if (refinement * refinement > att_->yaw_var()) {
    // The start heading was the walker's, so the attitude's body x axis started off its true
    // heading by the (unknown) offset. The attitude carries the offset found so far, brought up
    // to the estimate once they differ by more than its heading's own 1-sigma (near 180 deg the
    // difference is taken the short way round): a rotation applied once at the lock would leave
    // the steps off by every later refinement (the first estimate is the roughest).
    att_->rotate_heading(-refinement);
    turn_recent_headings(-refinement);
    mount_applied_rad_ = mount_.yaw_offset_rad();
  }
  // The compass reads the sensor's heading: the frame is off it by the part of the mounting not
  // yet applied (rotate_heading(-r) adds r to the offset, which is 0 once all is applied).
  att_->anchor_compass_frame(wrap_pi(mount_applied_rad_ - mount_.yaw_offset_rad()),
                             s_.mount.estimate_spread_rad);
}

void Navigator::apply_correction(int64_t t_us, bool corrected, double dheading,
                                 double dheading_sigma) {
  if (!corrected) return;
  if (dheading_sigma > 0.0 && std::isfinite(dheading)) {
    const double before = heading_rad();
    att_->correct_yaw(dheading, dheading_sigma);
    const double applied = wrap_pi(heading_rad() - before);
    turn_recent_headings(applied);
    corrector_->on_heading_applied(applied, pdr_.p_mut(), pdr_.P_mut());
  }
  ++stats_.corrections;
  emit(t_us, TrackEvent::kTag);
}

[[gnu::always_inline]] inline void Navigator::on_mag(const MagSample& raw_in) {
  MagSample raw = raw_in;
  if (have_calib_) calibration::apply(calib_, raw);
  if (!raw.mag.allFinite() || raw.mag.squaredNorm() > kMaxMagNorm * kMaxMagNorm) {
    ++stats_.mag_rejected;
    return;
  }
  if (have_mag_ && raw.t_us <= last_mag_us_) {
    ++stats_.mag_rejected;
    return;
  }
  const double dt = have_mag_ ? static_cast<double>(raw.t_us - last_mag_us_) * 1e-6 : 0.0;
  have_mag_ = true;
  last_mag_us_ = raw.t_us;
  ++stats_.mag;
  MagSample m = raw;
  m.mag = q_bs_ * raw.mag;
  if (!stats_.initialized) {
    chunk_.mag += m.mag;
    ++chunk_.n_mag;
    return;
  }
  att_->on_mag(m, dt);
}

HIPS_AVX_CLONES void Navigator::on_event(const hal::InputEvent& e) {
  switch (e.kind) {
    case hal::EventKind::kImu: on_imu(e.imu); break;
    case hal::EventKind::kMag: on_mag(e.mag); break;
    case hal::EventKind::kTag: on_tag(e.tag); break;
    case hal::EventKind::kAnnotation: ++stats_.notes; break;
  }
}

void Navigator::on_tag(const TagRead& r) {
  ++stats_.tags;
  if (!corrector_ || !have_imu_) return;
  double dh = 0.0, dh_sigma = 0.0;
  const bool corrected = corrector_->on_read(r, pdr_.p_mut(), pdr_.P_mut(), &dh, &dh_sigma);
  apply_correction(std::max(r.t_us, last_imu_us_), corrected, dh, dh_sigma);
}

void Navigator::finish() {
  if (have_imu_) emit(last_imu_us_, TrackEvent::kEnd);
}

}  // namespace hips::app
