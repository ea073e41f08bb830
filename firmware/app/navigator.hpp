// The navigator: the estimator of RISING design sections 2-4 wired together. It consumes input
// events in time order (IMU, magnetometer, tag reads, annotations) and emits track rows. The same
// object runs in the device loop and in `hips replay`, which is what makes a mission replay to the
// same track. Fixed-size state, no heap after construction.
#pragma once

#include <array>
#include <optional>

#include "firmware/app/track.hpp"
#include "firmware/calibration/calibration.hpp"
#include "firmware/estimation/activity.hpp"
#include "firmware/estimation/attitude_filter.hpp"
#include "firmware/estimation/complementary_filter.hpp"
#include "firmware/estimation/gait_gate.hpp"
#include "firmware/estimation/mount_estimator.hpp"
#include "firmware/estimation/pdr.hpp"
#include "firmware/estimation/step_detector.hpp"
#include "hal/input_event.hpp"

namespace hips::app {

enum class AttitudeKind : uint8_t { kEkf, kComplementary };

/// Position (and heading) corrections from outside the inertial system: the RFID corrector
/// implements it. Called in time order from the navigator.
class PositionCorrector {
 public:
  virtual ~PositionCorrector() = default;
  /// The dead-reckoned position (and covariance) after a step (or at start).
  virtual void on_position(int64_t t_us, const Vec2& p, const Mat2& P) = 0;
  /// A tag read. May change p and P; may ask for a heading correction (delta, sigma in rad).
  /// Returns true when the estimate was corrected (a `tag` row is written).
  virtual bool on_read(const TagRead& r, Vec2& p, Mat2& P, double* dheading,
                       double* dheading_sigma) = 0;
  /// Time passes (at every IMU sample): a pass may close. Same outputs as on_read.
  virtual bool on_time(int64_t t_us, Vec2& p, Mat2& P, double* dheading,
                       double* dheading_sigma) = 0;
  /// After a requested heading correction: the yaw change actually applied (rad). The corrector
  /// may move the position accordingly (the path walked since its last fix).
  virtual void on_heading_applied(double applied_rad, Vec2& p, Mat2& P) = 0;
};

struct NavigatorStats {
  long imu = 0, mag = 0, tags = 0, notes = 0;
  long imu_nonfinite = 0, imu_time_rejected = 0, imu_gaps = 0, mag_rejected = 0;
  long steps = 0, corrections = 0;
  double distance_m = 0.0;
  int64_t first_t_us = 0, last_t_us = 0;
  bool initialized = false;  ///< attitude initialised from a standstill or the timeout
  bool initialized_from_still = false;
  /// The mounting put the body x axis within 30 deg of vertical at the first sample, where no
  /// heading is defined: the body frame was levelled by the smallest rotation (see on_imu).
  bool mount_levelled = false;
  /// The walking direction found from the gait (MountEstimator): its angle from the body x
  /// axis (deg, CCW) and the evidence's coherence (0..1). Not estimated: 0.
  bool mount_estimated = false;
  double mount_yaw_deg = 0.0, mount_coherence = 0.0;
};

struct StartPose {
  Vec2 p = Vec2::Zero();
  std::optional<double> heading_rad;  ///< of the body x axis, CCW from world +x
  double sigma_m = 0.0;               ///< 1-sigma of the start position
};

class Navigator {
 public:
  /// q_bs rotates sensor-frame vectors into the body frame (the mounting).
  Navigator(const estimation::NavigatorSettings& s, AttitudeKind kind, const Quat& q_bs,
            const StartPose& start, TrackSink* sink, PositionCorrector* corrector = nullptr);
  Navigator(const Navigator&) = delete;
  Navigator& operator=(const Navigator&) = delete;

  /// The unit's sensor calibration, applied to every raw sample before anything else (on the
  /// device and in playback alike). Call before the first event.
  void set_calibration(const calibration::Calibration& c) {
    calib_ = c;
    have_calib_ = true;
  }

  void on_event(const hal::InputEvent& e);
  void on_tag(const TagRead& r);
  /// Writes the `end` row. Call once, after the last event.
  void finish();

  const NavigatorStats& stats() const { return stats_; }
  const estimation::AttitudeEstimator& attitude() const { return *att_; }
  Quat q_ws() const { return att_->q_ws() * q_bs_; }
  /// Heading of the walking direction (rad): the body x axis's plus the estimated mounting.
  double heading_rad() const;
  /// The mounting yaw offset the heading adds: the one the attitude carries when the start
  /// heading was given (the walker's), else the estimate.
  double mount_yaw_rad() const;
  const estimation::Pdr& pdr() const { return pdr_; }
  estimation::Activity activity() const { return activity_.activity(); }
  double step_k() const { return s_.step_k; }
  /// The Weinberg sum over all steps so far: sum (a_max - a_min)^(1/4). calibrate-step uses it.
  double weinberg_sum() const { return weinberg_sum_; }
  /// Length of the last step (m), 0 before the first.
  double last_step_len() const { return last_step_len_; }

 private:
  // on_event's per-sample paths, inlined into it (a call costs more than a part of their work).
  void on_imu(const ImuSample& s);
  void on_mag(const MagSample& m);
  void emit(int64_t t_us, TrackEvent ev, double step_len = std::nan(""));
  void initial_alignment(const ImuSample& b, double dt);
  /// Levels (and, with the compass, heads) the attitude from the mean of the samples gathered:
  /// the standstill's when from_still, else all of them.
  void align_from_mean_gravity(bool from_still);
  void level_mount_if_degenerate(const Vec3& acc_s);
  // The steps of on_imu, in order.
  /// Calibrated, checked (false: nothing usable) and rotated into the body frame.
  bool to_body_frame(const ImuSample& raw_in, ImuSample& b);
  void start_at(const ImuSample& b);  ///< the first sample with gravity: the track starts
  /// Time checks (false: refused), dt (s; a gap is bridged) and the attitude's step.
  bool advance_attitude(const ImuSample& b, double& dt);
  void follow_posture(const Quat& q_wb, const ImuSample& b, double dt, double cos_h,
                      double sin_h);                     ///< gait cues, up
  int offer_candidate(const estimation::StepEvent& ev);  ///< to the gait gate: the steps released
  /// At a candidate: the step's heading from the window so far, and when the next one opens.
  double close_window(const estimation::StepEvent& ev);
  /// The body x axis's heading at t_us from the recent samples (`fallback` if older than them).
  double heading_at(int64_t t_us, double fallback) const;
  void keep_recent_heading(int64_t t_us, double c, double s);
  /// The attitude's heading turned by delta (a mounting applied, a tag's correction): the kept
  /// headings with it, so a held step's heading at its contact is in the frame of its offset.
  void turn_recent_headings(double delta);
  void zero_rate_update(const ImuSample& b, double dt, estimation::Activity act);
  bool upright_at(const estimation::StepEvent& ev);
  /// With a start heading: the attitude follows the mounting found, the compass frame with it.
  void follow_mounting();
  /// a_w: the specific force in the world; c, s: cosine and sine of the body's heading.
  void update_mount(const Vec3& a_w, double c, double s, double dt, bool walking);
  void count_step(int64_t t_us, const estimation::GaitGate::Candidate& c);
  void apply_correction(int64_t t_us, bool corrected, double dheading, double dheading_sigma);

  estimation::NavigatorSettings s_;
  calibration::Calibration calib_;
  bool have_calib_ = false;
  Quat q_bs_;
  Mat3 R_bs_;  ///< q_bs_ as a matrix (set where q_bs_ is)
  StartPose start_;
  TrackSink* sink_;
  PositionCorrector* corrector_;
  estimation::AttitudeFilter ekf_;
  estimation::ComplementaryFilter cf_;
  estimation::AttitudeEstimator* att_;
  estimation::ActivityClassifier activity_;
  estimation::StepDetector steps_;
  estimation::GaitGate gate_;
  estimation::MountEstimator mount_;
  double mount_applied_rad_ = 0.0;  ///< the mounting offset the attitude carries (start heading)
  estimation::GaitGate::Posture posture_;
  estimation::GaitGate::Cues cues_;
  double inv_posture_average_s_;  ///< 1 / s_.gait.posture_average_s: no division per sample
  int64_t contact_delay_us_;      ///< the step detector's low-pass delay: peak minus contact
  Vec3 up_lp_ = Vec3::UnitZ();    ///< body-frame up, averaged over about a stride
  int64_t last_candidate_us_ = 0;
  int lean_run_ = 0;
  Vec3 lean_anchor_ = Vec3::UnitZ();  ///< the lean at the start of that run            ///<
                                      ///< candidates in a row at a cadence refused for the lean
  std::array<estimation::GaitGate::Candidate, estimation::GaitGate::kMaxHeld> released_{};
  estimation::Pdr pdr_;
  NavigatorStats stats_;

  bool have_imu_ = false;
  int64_t last_imu_us_ = 0;
  bool have_mag_ = false;
  int64_t last_mag_us_ = 0;
  Vec3 last_acc_b_ = Vec3::UnitZ() * kGravity;

  // Initial alignment: consecutive still chunks of 0.25 s.
  struct Accum {
    Vec3 acc = Vec3::Zero(), acc2 = Vec3::Zero(), gyr = Vec3::Zero(), gyr2 = Vec3::Zero();
    Vec3 mag = Vec3::Zero();
    long n = 0, n_gyr = 0, n_mag = 0;
    double dur_s = 0.0;
    void add(const Accum& o);
  };
  Accum chunk_, still_run_, all_;

  // Zero-rate updates while standing still.
  Accum zaru_;

  // Heading averaged over the current step's window (circular mean): from the mid-stance before
  // its foot contact to its recognition (close_window).
  double head_c_ = 0.0, head_s_ = 0.0;
  bool head_instant_ = false;  ///< standing: head_c_/head_s_ are the latest sample's alone
  /// The body x axis's heading over the last second or more, for a held candidate's heading at
  /// its contact (its recognition, at the valley after it, comes within half the slowest step
  /// and the low-pass's delay): a sample every 8 ms at most, so the span does not shrink at a
  /// higher output data rate (every sample at 104 Hz: 1.2 s).
  struct HeadingAt {
    int64_t t_us;
    double c, s;
  };
  static constexpr int64_t kRecentSpacingUs = 8000;
  std::array<HeadingAt, 128> recent_heading_{};
  std::size_t recent_next_ = 0, recent_filled_ = 0;
  int64_t window_start_us_ = kNoWindowStart;  ///< when the next step's window opens
  static constexpr int64_t kNoWindowStart = INT64_MAX;
  estimation::Activity last_activity_ = estimation::Activity::kStill;
  double weinberg_sum_ = 0.0;
  double last_step_len_ = 0.0;
};

}  // namespace hips::app
