#include "firmware/estimation/attitude_filter.hpp"

#include <algorithm>

#include "firmware/estimation/avx_clones.hpp"

namespace hips::estimation {
namespace {

constexpr double kNoChi2Gate = 1e12;

double dip_of(const Vec3& m_w) {
  const double n = m_w.norm();
  return n > 0.0 ? std::asin(std::clamp(-m_w.z() / n, -1.0, 1.0)) : 0.0;
}

double local_var(const AttitudeSettings& s) {
  return s.mag_local_noise_rad * s.mag_local_noise_rad;
}

/// The place's part with the sensor's (both change slowly while walking; see params.hpp).
double place_var(const AttitudeSettings& s) {
  return s.mag_heading_noise_rad * s.mag_heading_noise_rad +
         s.mag_sensor_noise_rad * s.mag_sensor_noise_rad;
}

/// The compass's bias before any reading; frame_sigma: of the offset between the compass's
/// north and the heading's frame (0 when the compass itself set the heading).
HeadingBias compass_bias_prior(const AttitudeSettings& s, double frame_sigma) {
  HeadingBias b;
  b.var.diagonal() = Vec3(local_var(s), place_var(s), frame_sigma * frame_sigma);
  return b;
}

}  // namespace

void AttitudeFilter::initialize(const Vec3& acc_mean, const StillWindow* still,
                                const Vec3* mag_mean, const double* yaw) {
  const Vec3 up = acc_mean.norm() > 1e-6 ? acc_mean.normalized() : Vec3::UnitZ();
  Quat q = attitude_from_gravity(up, yaw ? *yaw : 0.0);
  double yaw_sigma = s_.init_yaw_sigma_rad;
  yaw_known_ = false;
  if (yaw) {
    yaw_sigma = s_.given_yaw_sigma_rad;
    yaw_known_ = true;
  }
  Vec3 bias = Vec3::Zero();
  double bias_sigma = s_.init_bias_sigma_rad_s;
  if (still && still->duration_s > 0.0) {
    bias = still->gyr_mean;
    // The mean of N_eff ~ duration / 0.1 s independent chunks (sway is correlated over ~0.1-1 s).
    const double n_eff = std::max(1.0, still->duration_s / 0.1);
    bias_sigma = std::max(still->gyr_std.maxCoeff() / std::sqrt(n_eff), 0.005 * kDegToRad);
  }
  ekf_.initialize(q, bias, s_.init_tilt_sigma_rad, yaw_sigma, bias_sigma);
  // Level from the mean already: the tilt uncertainty reflects one averaged reading.
  ekf_.reset_tilt(up, 1.0 * kDegToRad);
  given_yaw_var_ = ekf_.yaw_var();
  // The compass's offset from a given heading's frame is learnt against the heading, which
  // holds only with the gyro's bias known (a standstill at the start): starting in motion, a
  // bias of 0.25 deg/s turns the heading 12 deg before the first stop, the compass cannot tell
  // that drift from an offset, so the offset is taken as the configuration declares it (0).
  const bool learn_offset = yaw && still && still->duration_s > 0.0;
  ekf_.heading_bias() =
      compass_bias_prior(s_, learn_offset ? s_.given_yaw_compass_offset_sigma_rad : 0.0);
  frame_learnt_ = learn_offset;
  frame_anchored_ = false;
  walked_m_ = 0.0;
  if (mag_mean && s_.use_magnetometer) {
    const Vec3 m_w = ekf_.q() * *mag_mean;
    if (!yaw_known_ && std::hypot(m_w.x(), m_w.y()) > 1.0) heading_from_compass(m_w);
    learn_reference(ekf_.q() * *mag_mean);
  }
  q_gyro_ = ekf_.q();
  q_last_mag_ = ekf_.q();
  acc_lp_ = q_gyro_ * acc_mean;
  motion_var_ = 0.0;
  still_up_s_ = up;
  initialized_ = true;
}

void AttitudeFilter::learn_reference(const Vec3& m_w) {
  diag_.mag_reference_set = true;
  diag_.mag_ref_norm_ut = m_w.norm();
  diag_.mag_ref_dip_rad = dip_of(m_w);
}

void AttitudeFilter::heading_from_compass(const Vec3& m_w) {
  const double want = kPi / 2.0 - s_.declination_rad;
  const double white = 0.5 / std::max(std::hypot(m_w.x(), m_w.y()), 1.0);  // the mean's noise
  // The heading's error is now the compass's bias, negated (H's yaw column is +1).
  HeadingBias& b = ekf_.heading_bias();
  b = compass_bias_prior(s_, 0.0);
  frame_learnt_ = false;
  ekf_.rotate_yaw(wrap_pi(want - std::atan2(m_w.y(), m_w.x())),
                  std::sqrt(b.var.sum() + white * white));
  b.cov_x.row(2) = -b.var.rowwise().sum().transpose();
  q_last_mag_ = ekf_.q();
  yaw_known_ = true;
}

void AttitudeFilter::decorrelate_compass_bias() {
  // Two parts, each a Gauss-Markov process in the distance walked: the local one (objects
  // passed) over mag_local_corr_m, the place's over mag_place_corr_m; the sensor's residual
  // adds to the latter a random walk over the orientation's change, its variance never above
  // the prior's. A unit that does not walk keeps both: in one place the compass's error is
  // their sum, fixed. (While the heading and the bias are pinned together at one place, their
  // covariance is kept, so turning there adds nothing: two separate parts, the sensor's
  // decorrelating over 1 rad, cost BROAD's rotation and vibration groups their gain unless its
  // sigma is 0.5 deg, and then failed a simulated office walk.)
  const double turned =
      2.0 * std::asin(std::min(1.0, (q_last_mag_.conjugate() * ekf_.q()).vec().norm()));
  q_last_mag_ = ekf_.q();
  // The frame's offset is a constant: it does not decorrelate.
  const Vec3 phi(std::exp(-walked_m_ / s_.mag_local_corr_m),
                 std::exp(-walked_m_ / s_.mag_place_corr_m), 1.0);
  walked_m_ = 0.0;
  const double place = s_.mag_heading_noise_rad * s_.mag_heading_noise_rad;
  const double sensor = s_.mag_sensor_noise_rad * s_.mag_sensor_noise_rad;
  HeadingBias& b = ekf_.heading_bias();
  b.value = b.value.cwiseProduct(phi);
  b.cov_x = b.cov_x * phi.asDiagonal();
  b.var = b.var.cwiseProduct(phi * phi.transpose());
  constexpr int kL = HeadingBias::kLocal, kP = HeadingBias::kPlace;
  b.var(kL, kL) += (1.0 - phi(kL) * phi(kL)) * local_var(s_);
  b.var(kP, kP) += (1.0 - phi(kP) * phi(kP)) * place +
                   sensor * std::min(1.0, turned / s_.mag_sensor_corr_angle_rad);
  b.var(kP, kP) = std::min(b.var(kP, kP), place_var(s_));
  bound_compass_bias_cov();
}

void AttitudeFilter::bound_compass_bias_cov() {
  // Every update keeps [state, b] a covariance; this takes off what rounding may leave.
  HeadingBias& b = ekf_.heading_bias();
  bound_heading_bias_cov(ekf_.P(), b.cov_x, b.var);
}

void AttitudeFilter::on_imu(const ImuSample& s, double dt) { step(s, dt); }

HIPS_AVX_CLONES void AttitudeFilter::step(const ImuSample& s, double dt) {
  if (!initialized_ || !(dt > 0.0)) return;
  if (s.has_gyr) {
    has_gyro_ = true;
    ekf_.predict(s.gyr, dt, s_.gyro_noise_rad_s_sqrt_hz, s_.gyro_bias_rw_rad_s2_sqrt_hz,
                 s_.gyro_scale_sigma * s_.gyro_scale_sigma * s_.gyro_scale_corr_angle_rad);
    q_gyro_ = renormalized(q_gyro_ * ekf_.last_increment());  // the prediction's exp((w - b) dt)
    rate_hold_rad_s_ =
        std::max(ekf_.last_rate().norm(), rate_hold_rad_s_ * hold_exp_(dt, s_.mag_stable_window_s));
  } else {
    // No gyroscope (phone logs): hold the attitude and let the accelerometer steer it; a phone
    // in a pocket turns at up to ~1 rad/s.
    ekf_.predict_without_gyro(dt, 1.0);
  }
  if (!s.has_acc) return;
  const double tau = has_gyro_ ? s_.acc_lp_time_constant_s : 0.25;
  const double alpha = 1.0 - acc_lp_exp_(dt, tau);
  const Vec3 dev = q_gyro_ * s.acc - acc_lp_;
  acc_lp_ += alpha * dev;
  // A sample bridging a gap (the gyro dropped over it) deviates by the tilt the gap hid, not
  // by the gait's acceleration.
  const bool bridges_gap = has_gyro_ && !s.has_gyr;
  if (!bridges_gap) motion_var_ += alpha * (dev.squaredNorm() - motion_var_);
  since_acc_update_s_ += dt;
  since_step_s_ += dt;
  if (since_acc_update_s_ < s_.acc_update_period_s) return;
  since_acc_update_s_ = 0.0;
  const Vec3 z = q_gyro_.conjugate() * acc_lp_;
  if (std::abs(z.norm() - kGravity) >= s_.acc_gate_mps2) {
    ++diag_.acc_rejected;
    diag_.last_acc_ratio = std::abs(z.norm() - kGravity) / s_.acc_gate_mps2;
    return;
  }
  // The gait's acceleration is not white (see params.hpp): while walking, its variance is the
  // update's.
  const double r0 = s_.acc_noise_mps2 * s_.acc_noise_mps2;
  const double r = since_step_s_ < s_.acc_gait_hold_s ? r0 + motion_var_ : r0;
  const GateResult g = ekf_.fuse_accel(z, kGravity, std::sqrt(r), kNoChi2Gate);
  diag_.last_acc_ratio = std::abs(z.norm() - kGravity) / s_.acc_gate_mps2;
  if (g.fused) {
    ++diag_.acc_fused;
  } else {
    ++diag_.acc_rejected;
  }
}

double AttitudeFilter::motion_spread_ut() const {
  const double ref = diag_.mag_reference_set ? diag_.mag_ref_norm_ut : 50.0;
  return ref * rate_hold_rad_s_ * s_.mag_motion_lag_s;
}

HIPS_AVX_CLONES Vec3 AttitudeFilter::field_mean(double t_end, double span) const {
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (std::size_t i = mag_hist_.size(); i-- > 0;) {
    const double age = t_end - mag_hist_[i].t_s;
    if (age < 0.0) continue;
    if (age >= span && n > 0) break;
    sum += mag_hist_[i].m_w;
    ++n;
  }
  return n > 0 ? Vec3(sum / n) : Vec3::Zero();
}

HIPS_AVX_CLONES bool AttitudeFilter::field_steady() const {
  if (mag_hist_.size() < 3) return false;
  const double t_end = mag_hist_.back().t_s;
  if (t_end - mag_hist_.front().t_s < s_.mag_stable_window_s * 0.9) return false;
  // The field averaged over mag_noise_average_s pieces of the window: the sensor's white noise
  // (BROAD: ~1 uT per axis and sample, so single samples strayed 3-4 uT from a steady mean and
  // two rests in three were refused) averages out, a disturbance lasting longer does not.
  constexpr int kMaxPieces = 64;
  const int pieces =
      std::clamp(static_cast<int>(std::lround(s_.mag_stable_window_s / s_.mag_noise_average_s)), 1,
                 kMaxPieces);
  const double piece_s = s_.mag_stable_window_s / pieces;
  Vec3 sums[kMaxPieces];
  int counts[kMaxPieces] = {};
  for (int k = 0; k < pieces; ++k) sums[k].setZero();
  for (std::size_t i = mag_hist_.size(); i-- > 0;) {
    const double age = t_end - mag_hist_[i].t_s;
    if (age > s_.mag_stable_window_s) break;
    const int k = std::min(pieces - 1, static_cast<int>(age / piece_s));
    sums[k] += mag_hist_[i].m_w;
    ++counts[k];
  }
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (int k = 0; k < pieces; ++k) {
    sum += sums[k];
    n += counts[k];
  }
  const Vec3 mean = sum / n;
  const double tol = s_.mag_stable_tol_ut + motion_spread_ut();
  for (int k = 0; k < pieces; ++k) {
    if (counts[k] > 0 && (sums[k] / counts[k] - mean).norm() > tol) return false;
  }
  return true;
}

void AttitudeFilter::on_mag(const MagSample& m, double dt) { step(m, dt); }

HIPS_AVX_CLONES void AttitudeFilter::step(const MagSample& m, double dt) {
  if (!initialized_ || !s_.use_magnetometer || !m.mag.allFinite()) return;
  if (m.mag.norm() < 1.0) return;  // a dead magnetometer reads zero: nothing to learn
  if (dt > 0.0 && dt < 10.0) mag_clock_s_ += dt;
  const Vec3 m_w = ekf_.q() * m.mag;
  mag_hist_.push(MagPoint{mag_clock_s_, m_w});
  while (mag_hist_.size() > 1 &&
         mag_clock_s_ - mag_hist_.front().t_s > 2.0 * s_.mag_stable_window_s)
    mag_hist_.pop_front();

  if (!diag_.mag_reference_set) {
    // No field at start-up: learn it over the first second of samples.
    ref_sum_ += m_w;
    if (++ref_count_ >= 8 && field_steady()) {
      learn_reference(ref_sum_ / ref_count_);
      if (!yaw_known_) heading_from_compass(ref_sum_ / ref_count_);
    }
    return;
  }
  since_mag_update_s_ += dt > 0.0 ? dt : 0.0;
  if (since_mag_update_s_ < s_.mag_update_period_s) return;
  since_mag_update_s_ = 0.0;
  // The compass's offset from a given heading's frame is the mounting's yaw, unknown until the
  // gait measures it (anchor_compass_frame). Until then a reading tells only how far the heading
  // has turned since the first one, which the gyro, its bias learnt at the start's standstill,
  // tells far better over the half minute to the lock (tenths of a degree) than a
  // compass indoors (4-5 deg from one place to the next): fused, a room's disturbance before
  // the lock stayed in the walker's heading for good (robustness walker 12_1001: 2.5 deg).
  // A walk that finds no mounting for minutes (turning every few steps) has the compass back
  // once the gyro's drift has grown past that error.
  if (frame_learnt_ && !frame_anchored_ && gyro_holds_heading()) return;

  // The gates and the heading judge the world-frame field averaged over the update period:
  // every sample counts (the sensor's white noise and, while turning, the lag's spread average
  // out), where a single sample in each period wasted the rest.
  const Vec3 f_w = field_mean(mag_clock_s_, s_.mag_update_period_s);
  const double ref = diag_.mag_ref_norm_ut;
  const double f_n = f_w.norm();
  if (std::abs(f_n - ref) > std::max(s_.mag_norm_gate_ut, s_.mag_norm_gate_rel * ref)) {
    ++diag_.mag_rej_norm;
    return;
  }
  // A turning sensor's lag spreads the field's direction by motion_spread_ut (see params.hpp):
  // its dip too, by up to that over the field's norm.
  const double spread = motion_spread_ut();
  if (std::abs(dip_of(f_w) - diag_.mag_ref_dip_rad) > s_.mag_dip_gate_rad + spread / ref) {
    ++diag_.mag_rej_dip;
    return;
  }
  // Rate of change in the world frame over the last update period.
  if (mag_hist_.size() >= 2) {
    std::size_t j = mag_hist_.size() - 1;
    while (j > 0 && mag_clock_s_ - mag_hist_[j].t_s < s_.mag_update_period_s) --j;
    const double span = mag_clock_s_ - mag_hist_[j].t_s;
    // Means of equal length at both ends (a ramp's slope is kept, the white noise is not).
    const Vec3 now = field_mean(mag_clock_s_, s_.mag_noise_average_s);
    const Vec3 before = field_mean(mag_hist_[j].t_s, s_.mag_noise_average_s);
    if (span > 0.0 && (now - before).norm() / span > s_.mag_rate_gate_ut_s + spread / span) {
      ++diag_.mag_rej_rate;
      return;
    }
  }
  if (!field_steady()) {
    ++diag_.mag_rej_unsteady;
    return;
  }
  const double horiz = std::hypot(f_w.x(), f_w.y());
  // White from one update to the next: the averaged sensor noise and, while turning, the lag's
  // spread, whose direction follows the rotation's and changes within about
  // mag_noise_average_s of hand or body motion, so that the period's mean keeps
  // sqrt(average / period) of it. The compass's correlated error is its bias state.
  const double lag_w = spread * std::sqrt(s_.mag_noise_average_s / s_.mag_update_period_s);
  const double sigma_w = (0.5 + lag_w) / std::max(horiz, 1.0);
  const double want = kPi / 2.0 - s_.declination_rad;
  const Vec3 f_s = ekf_.q().conjugate() * f_w;
  decorrelate_compass_bias();
  // An unknown heading is found whatever the innovation.
  const double gate = yaw_known_ ? s_.mag_chi2_gate : kNoChi2Gate;
  const GateResult g = ekf_.fuse_biased_heading(f_s, want, sigma_w * sigma_w, gate);
  diag_.last_mag_ratio = g.test_ratio * gate / s_.mag_chi2_gate;
  if (!g.fused) {
    ++diag_.mag_rej_chi2;
    return;
  }
  ++diag_.mag_fused;
  yaw_known_ = true;
}

void AttitudeFilter::on_still(const StillWindow& w) {
  if (!initialized_ || !has_gyro_ || w.duration_s <= 0.0) return;
  const Vec3 dev = w.gyr_mean - ekf_.bias();
  if (dev.norm() > s_.zaru_max_rate_rad_s || w.gyr_std.maxCoeff() > s_.zaru_max_std_rad_s) {
    ++diag_.zaru_rejected;  // turning on the spot, or fidgeting: not a bias
    return;
  }
  const double n_eff = std::max(1.0, w.duration_s / 0.1);
  const double sigma = std::max(w.gyr_std.maxCoeff(), 0.02 * kDegToRad) / std::sqrt(n_eff);
  // A standstill shows the bias at rest, in this orientation; it is not quite the bias the gyro
  // had while it turned, nor the one of the last standstill: a MEMS gyro's offset moves with the
  // specific force it feels (gyro_g_sensitivity per g), so with the orientation and the motion.
  // The standstill therefore updates the bias alone (per axis, its variance widened by what
  // the change of orientation since the last standstill can move it) and the attitude-bias
  // cross-covariance is dropped: fused through that covariance, built up over a fast motion, a
  // difference of 0.1 deg/s turned the heading by 1-3 degrees at each rest after it
  // (tools/attitude/stage.py).
  const Vec3 up_s = ekf_.q().conjugate() * Vec3::UnitZ();
  const double moved = s_.gyro_g_sensitivity_rad_s * (up_s - still_up_s_).norm();
  still_up_s_ = up_s;
  const Vec3 p_bb = ekf_.P().diagonal().tail<3>() + Vec3::Constant(moved * moved);
  Vec3 b = ekf_.bias();
  double var_max = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double gain = p_bb(i) / (p_bb(i) + sigma * sigma);
    b(i) += gain * dev(i);
    var_max = std::max(var_max, (1.0 - gain) * p_bb(i));
  }
  ekf_.set_bias(b, std::sqrt(var_max));
  ++diag_.zaru_fused;
}

void AttitudeFilter::fuse_yaw(double yaw, double sigma) {
  if (!initialized_) return;
  // The compass bias moves by its covariance with the heading (the EKF's augmented update).
  if (ekf_.fuse_heading(Vec3::UnitX(), yaw, sigma, kNoChi2Gate).fused) ++diag_.yaw_fixes;
  yaw_known_ = true;
}

void AttitudeFilter::rotate_heading(double delta) {
  if (!initialized_) return;
  // The heading's frame turns (the navigator moves the walker's start heading onto the
  // sensor's); the compass reads what it read, so its offset from the frame turns back. Where
  // the offset is declared (0, no variance) the compass already pulled the heading towards the
  // sensor's: the declared offset stays.
  ekf_.turn_frame(delta);
  turn_field_history(delta);
  if (!frame_learnt_) return;
  ekf_.heading_bias().value(HeadingBias::kFrame) -= delta;
  // A turn is the gait's mounting found or refined: its estimate, from the evidence the last
  // one had and more, measures the offset afresh, so the next anchor replaces the last one's
  // (kept, the compass held the walker's heading to the lock's rougher mounting).
  frame_anchored_ = false;
}

bool AttitudeFilter::gyro_holds_heading() const {
  const double compass_var = s_.mag_local_noise_rad * s_.mag_local_noise_rad +
                             s_.mag_heading_noise_rad * s_.mag_heading_noise_rad;
  return ekf_.yaw_var() - given_yaw_var_ < compass_var;
}

void AttitudeFilter::turn_field_history(double delta) {
  // The field's recent samples, kept in the world frame for the gates and the update's mean,
  // turn with it: left in the frame before, the update period's mean mixed the two and read a
  // share of the turn as the compass's (a mounting of 10 deg applied moved the heading 1 deg).
  const Mat3 R = Eigen::AngleAxisd(delta, Vec3::UnitZ()).toRotationMatrix();
  for (std::size_t i = 0; i < mag_hist_.size(); ++i) mag_hist_[i].m_w = R * mag_hist_[i].m_w;
  q_last_mag_ = (Quat(R) * q_last_mag_).normalized();  // the turn is no orientation change
}

void AttitudeFilter::anchor_compass_frame(double offset, double sigma) {
  if (!initialized_ || !frame_learnt_ || frame_anchored_) return;
  frame_anchored_ = true;
  // What the compass taught of the offset came from the start's place alone, whose disturbance
  // (a steel door, the engine beside the unit) it cannot tell from the offset: that belongs to
  // the parts that decorrelate as the walker moves. The gait measures the offset without the
  // compass, so it replaces the compass's value and its correlations.
  constexpr int f = HeadingBias::kFrame;
  HeadingBias& b = ekf_.heading_bias();
  b.value(f) = offset;
  b.var.row(f).setZero();
  b.var.col(f).setZero();
  b.var(f, f) = sigma * sigma;
  b.cov_x.col(f).setZero();
}

void AttitudeFilter::correct_yaw(double delta, double sigma) {
  fuse_yaw(heading_of(ekf_.q()) + delta, sigma);
}

}  // namespace hips::estimation
