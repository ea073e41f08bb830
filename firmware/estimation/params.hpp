// Estimator settings. Every time constant, window, gate and threshold is in physical units
// (s, m/s^2, rad/s, uT, uT/s) so that one parameter set serves any sample rate from 50 to 500 Hz
// (docs/math.md section 1). The defaults are chosen from the physics of a waist-worn consumer MEMS
// unit; the comments give the reasoning, not a fit to any one file.
#pragma once

#include "firmware/estimation/types.hpp"

namespace hips::estimation {

struct AttitudeSettings {
  // Process noise. LSM6DSOX gyro noise density ~3.8 mdeg/s/sqrt(Hz) = 6.6e-5 rad/s/sqrt(Hz);
  // a wearer's body adds vibration, so the filter assumes 4x that.
  double gyro_noise_rad_s_sqrt_hz = 2.6e-4;
  // Bias instability as a rate random walk: 2e-5 rad/s/sqrt(s) drifts ~0.07 deg/s in an hour.
  double gyro_bias_rw_rad_s2_sqrt_hz = 2.0e-5;
  // Scale factor and axis misalignment: a residual of sigma (fraction) turns a rotation A into
  // an angle error sigma*A. It is modelled as an angle error whose variance grows by
  // sigma^2 * corr_angle per radian turned: the coherent error after one turn, growing slower
  // after that (back-and-forth rotations cancel their scale error). LSM6DSOX: sensitivity
  // tolerance +-1 % uncalibrated; 0.3 % is what a calibrated unit keeps.
  double gyro_scale_sigma = 0.003;
  double gyro_scale_corr_angle_rad = 2.0 * kPi;
  double init_tilt_sigma_rad = 5.0 * kDegToRad;
  double init_yaw_sigma_rad = 180.0 * kDegToRad;  ///< no heading known
  double given_yaw_sigma_rad = 2.0 * kDegToRad;   ///< heading given with --start
  // A given heading is the walker's in the map's frame; the compass reads the sensor's. They
  // differ by the mounting's yaw, which a configuration declares only as a prior (the unit may
  // be worn anywhere round the belt) until the gait finds it: the offset between the compass's
  // north and the given heading's frame is a constant the filter estimates (the third part of
  // the compass's bias), unknown at first (1-sigma: any yaw).
  double given_yaw_compass_offset_sigma_rad = 180.0 * kDegToRad;
  double init_bias_sigma_rad_s = 1.0 * kDegToRad;  ///< consumer MEMS zero-rate level ~ +-1 deg/s

  // Accelerometer (tilt) update. The accelerometer is low-passed in a gyro-integrated frame
  // (linear accelerations of walking or of a hand average out over seconds, gravity does not),
  // then compared with gravity. Gate |‖a_lp‖ - g| < acc_gate (the design's eps_a, with the |.|).
  // A translation of amplitude x at f leaves x (2 pi f)^2 / (2 pi f tau) after the low-pass: a
  // hand's 0.2 m at 2 Hz still 1.3 m/s^2 (7 deg of tilt) with tau 3 s; the gyro-integrated
  // frame keeps the lag out (issue 12: 1.5 s let hand translations tilt the estimate by 2-3
  // deg in the staged fast rotations with translations, tools/attitude/stage.py).
  double acc_lp_time_constant_s = 3.0;
  double acc_gate_mps2 = 0.6;
  double acc_noise_mps2 = 0.5;        ///< per update; the filtered vector still wanders with motion
  double acc_raw_gate_mps2 = 4.0;     ///< the raw sample too: a knock or a fall is not gravity
  double acc_update_period_s = 0.02;  ///< fuse at most at 50 Hz: updates are correlated anyway
  // While walking, the low-passed specific force keeps a residual of the gait's acceleration
  // (the waist's vertical and forward swing, 1-3 m/s^2 at the step frequency) that is not white:
  // the pelvis's tilt and yaw swing with the same phase, so an error of the gyro-integrated frame
  // times that acceleration leaves a mean error that lasts as long as the gait, and every update
  // repeats it. Each update then weighs with the gait's own variance, acc_noise^2 plus the
  // low-passed squared deviation of the specific force from its mean, as long as a step was
  // counted within acc_gait_hold_s (a stride of the slowest walkers, 0.3 m/s: ~2 s). Hand motion
  // has no gait and keeps acc_noise (BROAD: the same weighting for any motion took the attached
  // magnet trials from 1.87 to 2.83 deg; the accelerometer's tilt teaches the gyro bias there).
  double acc_gait_hold_s = 2.0;

  // Magnetometer (heading) update, with the design's two gates (field strength, rate of change) and
  // a dip-angle and chi-square check. The rate is measured in the world frame (the field of a
  // clean place does not change when the wearer turns; the design's sensor-frame difference would
  // reject every turn).
  double mag_norm_gate_ut = 3.0;    ///< |‖m‖ - ‖d‖| < eps_m
  double mag_norm_gate_rel = 0.06;  ///< ... or this fraction of ‖d‖, whichever is larger
  double mag_dip_gate_rad = 3.5 * kDegToRad;
  double mag_rate_gate_ut_s = 6.0;   ///< ‖dm_w/dt‖ < eps_dm (low-passed)
  double mag_stable_window_s = 1.0;  ///< the world-frame field must have been steady this long
  double mag_stable_tol_ut = 2.5;    ///< ... within this (max deviation from its mean); real
                                     ///< units with a residual hard iron need ~2-3 uT
  // While the sensor turns, the magnetometer's reading in the world frame is off by about
  // |m| |w| lag (its output filter, its sampling skew against the gyro, a residual soft iron):
  // the rate and steadiness gates widen by that much, so fast rotation alone is not taken for
  // a disturbance (BROAD: 200-400 deg/s give 2-6 uT of such spread).
  double mag_motion_lag_s = 0.02;
  // Indoors the compass error is not white: steel, wiring, objects passed and a residual
  // calibration bias its heading. The filter keeps that bias b as three states beside the
  // attitude (their estimates, covariance and covariances with the error state) that add,
  // each a Gauss-Markov process in the distance walked (the navigator's steps; a unit that does
  // not walk has not moved, so in one place b is their sum, fixed however long and however it
  // turns: BROAD's hand-moved IMU):
  // - a local part, 1-sigma mag_local_noise over mag_local_corr_m: objects passed (a door frame,
  //   a radiator, a cabinet within a metre or two of the path), whose field falls off over about
  //   their distance. Measured on the simulated ring and office walks (the field rotated by the
  //   true attitude, the updates that pass the gates: tools/attitude/walk_compass.py), the
  //   compass's error decorrelates within 1.5-2.5 m and holds 2-6 deg of spread (that is the
  //   simulator's walls and objects: no real walking magnetometer data backs either length);
  // - the place's part, 1-sigma mag_heading_noise over mag_place_corr_m: the building's own
  //   field (its steel and services) and what does not decorrelate within metres; beyond the
  //   local 2.5 m the simulated walks' variogram is flat to 65 m. The benchmark's walkers
  //   gain up to 50 m; 30 m leaves the ring's "the compass does no harm" its margin (ring 1001:
  //   0.95 m with the compass against 0.73 m without, bound 1.00; 50 m: 1.01, at the bound;
  //   100 m fails it).
  //   Local 4 deg and place 3 deg keep the one-place total at 5 deg (5.2 with the sensor's), as
  //   before.
  // - the sensor's (residual hard and soft iron after calibration), 1-sigma mag_sensor_noise,
  //   which turns with the sensor and so changes with its orientation: its variance per
  //   mag_sensor_corr_angle_rad of orientation change is added to the place's part (its
  //   variance at most the sum of theirs: see AttitudeFilter).
  // At a rest after motion in the same place the compass's bias is the one learnt before, so
  // its readings correct the gyro's drift; walking past an object the local part absorbs it.
  // Measured (issue 12, magb5): with a single part over 10 m, walk tests failed at 2, 5, 20 and
  // 50 m; with the two, every walk test passes for a place's length of 10-50 m, a local length
  // of 1-3 m and a split of 4/3 or 3.5/3.5 deg (3/4 over 30 m: the start while walking fails).
  double mag_local_noise_rad = 4.0 * kDegToRad;
  double mag_local_corr_m = 1.5;
  double mag_heading_noise_rad = 3.0 * kDegToRad;
  double mag_place_corr_m = 30.0;
  double mag_sensor_noise_rad = 1.5 * kDegToRad;
  double mag_sensor_corr_angle_rad = 1.0;
  // The steadiness gate compares means over pieces this long: a magnetometer's white noise
  // (BROAD's: ~1 uT per axis and sample) averages out, a disturbance lasts longer. Also the time
  // over which a turning sensor's lag error changes direction (hand and body motion).
  double mag_noise_average_s = 0.1;
  double mag_update_period_s = 0.5;
  double mag_chi2_gate = 9.0;    ///< 3 sigma on the innovation vs P + noise^2
  double declination_rad = 0.0;  ///< magnetic north = true north + declination (east +)
  bool use_magnetometer = true;

  // Zero-rate update of the gyro bias while standing still (RISING design section 3.3: "the biases
  // are updated"). Guarded so that standing still while turning on the spot is not taken for bias.
  double zaru_noise_rad_s = 1.0 * kDegToRad;  ///< human sway while standing
  double zaru_max_rate_rad_s = 3.0 * kDegToRad;
  double zaru_max_std_rad_s = 1.0 * kDegToRad;
  // Linear-acceleration sensitivity of a consumer MEMS gyro (~0.1 deg/s per g, e.g. Bosch
  // BMI160): its offset moves by this per g of change in the specific force it feels, so a
  // standstill in a new orientation shows a bias up to ~2x this away from the last one.
  double gyro_g_sensitivity_rad_s = 0.1 * kDegToRad;
};

struct ActivitySettings {
  // Threshold alpha on the variance of vertical acceleration (m^2/s^4). Sensor noise at rest is
  // ~1e-4; the slowest walking (0.5 m/s, ~1.4 m/s^2 peak to peak) is ~0.2. 0.03 sits between.
  double variance_threshold_m2s4 = 0.03;
  double window_min_s = 1.0;  ///< adaptive window: 2 step periods, within these bounds
  double window_max_s = 2.5;
  double walk_hold_s = 1.6;  ///< walking while a step happened within max(this, 1.5 periods)
};

struct StepSettings {
  double lp_cutoff_hz = 4.0;       ///< detection signal: vertical acceleration, 2 one-pole stages
  double len_lp_cutoff_hz = 12.0;  ///< step-length extremes: lighter filtering
  // Peak-to-valley of a step: at least the floor, and within a bout at least
  // min_short_amplitude_frac of the walker's recent steps'. Floor: Weinberg puts a 0.25 m step
  // at K 0.5 at 0.06 m/s^2; the detection signal's sensor noise (70 ug/sqrt(Hz) in ~3 Hz,
  // quantisation 0.005) is ~0.01 peak to peak. Whatever moves the hips that little without
  // walking is left to the gait gate (rhythm, posture), not to an amplitude.
  double min_amplitude_mps2 = 0.05;
  /// A walker slowing into a U-turn shortens its steps from ~0.9 m to ~0.3 m within one or two:
  /// a step a third as long as the recent ones ((1/3)^4 = 0.012 by Weinberg) is still a step.
  double min_short_amplitude_frac = 0.012;
  /// Below this fraction of the recent swing (a step < ~70 % as long as the recent ones, 0.7^4)
  /// a swing is short (StepEvent::short_swing): it does not change the recent swing, and the
  /// gait gate counts it only when a step of the gait's own swing follows in rhythm.
  double min_amplitude_frac = 0.25;
  /// This many short swings in a row are the walker's new gait (slowing for good): a U-turn's
  /// pivot takes 2-4 short steps, 6 with the steps into and out of it (the gait gate holds 7
  /// candidates: GaitGate::kMaxShort + 1). The recent swing becomes theirs.
  int adopt_short_steps = 8;
  /// ... each interval within this of the one before (a gait's step-to-step variation is a few
  /// per cent; fidgeting after a stop is irregular).
  double adopt_interval_tolerance = 0.1;
  double hysteresis_frac = 0.35;  ///< a peak is confirmed when the signal fell this fraction back
  double min_period_s = 0.26;     ///< fastest steps ~3.8 Hz (running)
  double max_period_s = 2.0;      ///< slower than this is not a gait cycle
  double min_period_frac = 0.6;  ///< a step comes no sooner than this fraction of the recent period
  /// ... and no sooner than this fraction of the step period the signal's autocorrelation shows
  /// (GaitPeriod): one step's extra peaks (a phone in a pocket) are not steps.
  double period_guard_frac = 0.7;
  double period_guard_strong_frac = 0.6;  ///< the same for a peak as strong as the last step's
  double k_default = 0.45;  ///< Weinberg K, m/(m/s^2)^(1/4), when nothing else gives one
  double length_sigma_frac =
      0.08;  ///< step length 1-sigma, fraction of the length (a walker varies ~8 %)
  double min_length_m = 0.15, max_length_m = 1.6;
};

/// The longest interval between two steps of a gait (s): the slowest cadence, ~0.55 steps/s.
/// A walker creeping at 0.3-0.35 m/s steps every ~1.45 s, and a gait's left and right steps
/// differ by up to ~10 % (1.3 / 1.6 s): a bound at 1.5 s restarted the bout at every longer
/// step, and a walk's first steps (held until three in a row) were lost, 4-7 of them on each
/// of the robustness benchmark's slowest walkers' legs. As GaitPeriod::kMaxLagS.
inline constexpr double kSlowestStepS = 1.8;

/// Steps only inside a gait (GaitGate).
struct GaitGateSettings {
  // Rhythm: confirm_steps candidates in a row at a walking cadence, each interval within
  // max_ratio of the previous. Two intervals that agree are the least that shows a period.
  int confirm_steps = 3;
  double min_interval_s = 0.26;  ///< fastest steps ~3.8 Hz (running)
  /// Slowest walking cadence ~0.55 steps/s (kSlowestStepS; GaitGate::Cues' ring holds two of
  /// its strides, which a compile-time check ties to it: raise both together).
  double max_interval_s = kSlowestStepS;
  double max_ratio = 1.8;  ///< a walker's cadence does not change by more from one step to the next
  double period_tolerance = 0.3;  ///< the last interval within this of the signal's step period
  /// A gait repeats stride after stride: the detection signal's autocorrelation at its period
  /// is >= 0.67 in the 5th percentile of every Oxford placement (0.87 and more simulated at the
  /// waist); a hand moving, turning or vibrating a unit: median 0.16-0.46 (BROAD).
  double min_correlation = 0.65;
  /// A bout's first candidates below this fraction of its strongest swing are the weight shift
  /// before the first step: by Weinberg a step of less than 0.6 (~ 0.15^(1/4)) of the others'
  /// (a first step from standstill is 0.6-0.8 of a cruising one).
  double lead_swing_frac = 0.15;
  // Posture: a lean this far from the walking posture is not walking (people walk with the
  // trunk within ~15-20 deg of their usual lean; bending, crouching and sitting down go past 30).
  double max_lean_rad = 30.0 * kDegToRad;
  double posture_time_constant_s = 10.0;
  double posture_average_s =
      1.0;  ///< the lean is judged over about a stride (swinging limbs average out)
  /// This many candidates in a row at a cadence while leaning: the unit was re-seated (a phone
  /// put into a pocket), the posture is learnt anew. A bend or a sit-down gives one or two.
  int relearn_steps = 6;
  // Bounce: vertical variance / total variance of the dynamic acceleration, over about a step.
  // Walking moves the body's centre of mass up and down every step: at the waist the vertical
  // RMS is about that of the horizontal (share ~0.5-0.9 from 0.3 to 2 m/s), and every carry of
  // a phone on the body keeps at least ~0.25 of it (Oxford: 5th percentile of each placement
  // 0.22-0.78). A hand moving or turning the unit: a median share of 0.07-0.48 (BROAD).
  double min_vertical_share = 0.15;
  /// The same share over each candidate's own swing (since the one before): the running means
  /// above hold a walk for seconds (cue_time_constant_s), so a hose hauled fore and aft right
  /// after a walk (its vertical a sixth of its horizontal: a share of 0.02) passed on the walk's
  /// bounce, a candidate at the walk's cadence each pull. A swing is noisier than the running
  /// mean: a third of its bound. Chosen on the benchmark's walk-work row and Oxford's even half
  /// (at 0.10 and 0.15 phones swung in the hand or carried in a purse lost steps).
  double min_swing_vertical_share = 0.05;
  /// Steady trunk: the walking pelvis tilts and rolls by ~5 deg at the stride rate (~1 Hz):
  /// ~30 deg/s RMS about horizontal axes, ~50 deg/s brisk. A unit turned over by hand: 20-300.
  double max_tilt_rate_rps = 60.0 * kDegToRad;
  /// Stride repetition: the pelvis sways by ~3-5 deg in roll and ~2 deg in pitch per stride
  /// (~10-25 deg/s RMS), and the next stride repeats it: stride-to-stride variability of trunk
  /// rotation is ~10-30 % of it, a few deg/s. A hand moving a unit at a walking rhythm: its
  /// rotation does not repeat, 13-50 deg/s RMS from one cycle to the next (BROAD).
  /// Measured margins (limit swept): simulated walkers lose a first step at 7 deg/s (1 of
  /// 11,731), BROAD's hand motion counts a first step at 13 (3; 35 without the cue). 10 is their
  /// geometric middle (x1.3 each way): another fixed limit trades one margin for the other, and a
  /// limit relative to the unit's own tilt rate does not separate: the share is 0.016-1.3 on
  /// walkers (median 0.2) and 0.017 on BROAD's vibrated phone, which repeats its rotation.
  double max_aperiodic_tilt_rps = 10.0 * kDegToRad;
  /// Setting off takes the first stride or two to reach the steady sway (gait initiation), and
  /// the comparison needs one more: the candidates of this many strides are held while the
  /// strides do not repeat yet.
  int initiation_strides = 3;
  double tilt_lp_cutoff_hz = 3.0;    ///< the sway is below ~3 Hz; a heel strike's jolt is ~30 Hz
  double cue_time_constant_s = 2.0;  ///< the cues' running means: about a step and a half
  /// A gait carries the pelvis forward over each stance foot: its horizontal acceleration
  /// follows the bounce's rate in one direction (Cues::forward_coherence: ~0.9 walking, 0.35-0.5
  /// a pivot's short steps on the simulator; swaying or bobbing on the spot, no such phase:
  /// noise, ~1/sqrt(samples)). As MountSettings::min_coherence: below, no clear forward axis.
  double min_forward_coherence = 0.3;
  /// Level: from rest to rest the walking pelvis returns to its height (a bob of a few cm), or
  /// rises or falls by one stair (<= ~18-20 cm by building codes; a steady climb reads level).
  /// Crouching, kneeling, sitting down and standing up move it by 30-50 cm.
  double max_step_rise_m = 0.25;
};

/// The walking direction in the body frame from the gait (MountEstimator).
struct MountSettings {
  double lp_cutoff_hz = 4.0;  ///< as StepSettings::lp_cutoff_hz: the same lag on both signals
  double memory_s = 30.0;  ///< the evidence forgets over ~30-50 steps (a unit slides on the belt)
  long lock_steps = 20;    ///< the issue's "within about 20 steps" (straight or not)
  /// A step is evidence only while the walker goes straight: its heading within this of the
  /// heading one stride (two steps) before, and the next step's too. In a turn the centripetal
  /// acceleration v * omega (several m/s^2 in a brisk 90 deg turn, more than the gait's forward
  /// swing) is lateral and comes and goes within a step or two: its step-rate content makes lateral
  /// evidence of either sign (a brisk office walk's estimate went 7-9 deg off). The pelvis's yaw
  /// sway repeats every stride, so it is out of this comparison at any amplitude. 5-20 deg measured
  /// alike on the robustness benchmark's walks.
  double max_stride_turn_rad = 10.0 * kDegToRad;
  /// Locked only on the evidence of this many straight steps at least (and lock_steps counted):
  /// two strides. One step's evidence is off by the pelvis's yaw sway (+-8-10 deg, alternating,
  /// on the simulated walkers), which cancels over a stride; an odd count leaves one step's sway
  /// over the count. On the simulated walkers the estimate was up to 10 deg off after 1 straight
  /// step, 3.5 after 3, and within 2.5 from 4 on: the estimate's spread below.
  long min_straight_steps = 4;
  double min_coherence = 0.3;  ///< below: the gait shows no clear forward axis (a phone in a bag)
  /// The estimate's own spread (~1-2 deg over the simulated walkers): an offset within a few of
  /// these of the configured mounting is no evidence against it. The offset used is shrunk by
  /// e^2 / (e^2 + spread^2): a declared mounting that is right stays right, a wrong one is
  /// replaced.
  double estimate_spread_rad = 3.0 * kDegToRad;
};

struct NavigatorSettings {
  AttitudeSettings attitude;
  ActivitySettings activity;
  StepSettings step;
  GaitGateSettings gait;
  MountSettings mount;
  double step_k = 0.45;
  double heading_gait_sigma_rad = 2.0 * kDegToRad;  ///< per-step heading noise on top of the EKF's
  double init_still_s = 1.0;    ///< a standstill this long initialises attitude and bias
  double init_timeout_s = 3.0;  ///< no standstill by then: initialise from the mean so far
  double max_gap_s = 0.5;       ///< a larger forward gap in the IMU stream is bridged, counted
};

}  // namespace hips::estimation
