// hips::sim: a walk simulator with known truth. A waist IMU on a walker following a polyline path
// with rounded corners, stops at checkpoints, an inverted-pendulum gait with heel strikes, consumer
// MEMS sensor errors, an indoor magnetic field and RFID tag reads (docs/formats.md section 1,
// section 2, section 4).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/types.hpp"
#include "hal/playback/recording_writer.hpp"

namespace hips::sim {

/// Errors of a "consumer MEMS, calibrated unit" (LSM6DSOX + LIS3MDL class). The defaults are the
/// RANGES the per-seed values are drawn from (see draw_sensor_errors); a SensorErrors passed in
/// ScenarioOptions::errors with `use_given` is used as is.
struct SensorErrors {
  Vec3 gyro_bias_rps = Vec3::Zero();     ///< constant part of the gyro bias, rad/s
  double gyro_bias_rw = 2e-5;            ///< rate random walk, rad/s/sqrt(s)
  double gyro_noise = 6.6e-5;            ///< white noise density, rad/s/sqrt(Hz)
  Vec3 gyro_scale = Vec3::Zero();        ///< scale factor error per axis (0.001 = +0.1 %)
  Vec3 acc_bias = Vec3::Zero();          ///< m/s^2
  Vec3 acc_scale = Vec3::Zero();         ///< scale factor error per axis
  double acc_noise = 70e-6 * kGravity;   ///< white noise density, m/s^2/sqrt(Hz) (70 ug/sqrt(Hz))
  Vec3 mount_tilt_rad = Vec3::Zero();    ///< roll, pitch, yaw of the unit on the belt (yaw 0)
  double mag_noise_ut = 0.3;             ///< white noise per sample, uT (1 sigma)
  Vec3 mag_hard_iron_ut = Vec3::Zero();  ///< residual hard iron after calibration, uT
  double imu_rate_hz = 104.0;            ///< LSM6DSOX ODR (nominal)
  double mag_rate_hz = 80.0;             ///< LIS3MDL ODR (nominal)
  double imu_odr_error = 0.0;  ///< the chip's oscillator: actual rate = nominal * (1 + this)
  double mag_odr_error = 0.0;
  double acc_lsb = 0.488e-3 * kGravity;  ///< output resolution at +-16 g (0.488 mg/LSB)
  double gyro_lsb = 70e-3 * kDegToRad;   ///< at +-2000 dps (70 mdps/LSB)
  double mag_lsb_ut = 100.0 / 6842.0;    ///< LIS3MDL at +-4 gauss (6842 LSB/gauss)
  double timestamp_jitter_us = 300.0;    ///< logged t_us minus true instant, uniform +-this
  double drop_probability = 0.002;       ///< probability that an IMU sample is lost

  /// No errors at all (ideal sensors, exact timestamps, no drops): for tests of the kinematics.
  static SensorErrors ideal();
};

/// The walker. step length s = step_coeff * sqrt(v) (v in m/s, s in m).
/// The shape of a walker's gait at the waist (Walk::pose). The defaults are the simulator's first
/// gait: pure sinusoids of fixed amplitude and phase, left and right steps alike, ~2.5 % step-time
/// variability. draw_gait_shape() gives a walker its own within the healthy-adult ranges
/// (tools/sim/README.md, Gait variety). Phases are offsets from the defaults' (rad of the
/// component's own frequency); "left" steps are those ending at odd gait phases.
struct GaitShape {
  double yaw_rad = 4.0 * kDegToRad;    ///< pelvis transverse rotation, stride frequency
  double yaw_phase = 0.0;              ///< default: 0 at contact, extreme at mid-stance
  double roll_rad = 2.0 * kDegToRad;   ///< pelvis obliquity, stride frequency
  double roll_phase = 0.0;             ///< default: extreme at contact
  double pitch_rad = 1.5 * kDegToRad;  ///< pelvis tilt, step frequency
  double pitch_phase = 0.0;            ///< default: 0 at contact, nose down before mid-stance
  double surge_frac = 0.10;            ///< forward speed modulation, fraction of the speed
  double surge_phase = 0.0;            ///< default: fastest at contact
  /// Second harmonic of the bounce: the waist's drop below its top is the pendulum's
  /// (1 + cos a)(1 + r cos(a + psi)) / (1 + r cos psi) at step angle a (contact 0), r <= 0.3
  /// (one low point a step), psi in [-pi, 0] (the low point at or after contact).
  double bounce2 = 0.0, bounce2_phase = 0.0;
  double asym_amp = 0.0;        ///< right steps' bounce and heel strike x (1 + a), left x (1 - a)
  double asym_time = 0.0;       ///< left steps last (1 + a) x the mean step time, right (1 - a)
  double step_time_cv = 0.025;  ///< step-to-step variability of the step time (its sd / mean)
};

/// A walker's own gait shape, drawn from `seed` within the healthy-adult ranges.
GaitShape draw_gait_shape(uint64_t seed);

struct WalkerProfile {
  GaitShape gait;
  double leg_length_m = 0.95;     ///< inverted pendulum length L (hip height)
  double step_coeff = 0.72;       ///< s = step_coeff * sqrt(v)
  double heel_strike_gain = 1.0;  ///< scales the heel strike amplitude (per walker)
  /// Standing is the inverted pendulum's top (legs straight, as at mid-stance): each walk sets
  /// off from mid-stance, its first contact half a step later, ends at a mid-stance (the walk
  /// paced to arrive there), and the bounce lowers the body from its standing height (never
  /// above it). false: the gait phase runs on from where the
  /// last walk stopped and the bounce is centred on the standing height (the bundled data).
  bool stand_upright = false;
};

enum class Scenario {
  kRingCorridor,
  kOffice,
  kSteelBuilding,
  kStraight30m,
  kCustom,
  kWork,
  kUturn,
  kWalkWork
};

/// How the walker of Scenario::kUturn turns round: drawn from the seed, a tight pivot-like turn
/// of 2-4 short steps, or a wider walking arc.
enum class TurnStyle { kDrawn, kPivot, kArc };

/// Which of the ring's 9 tags are deployed (ring), or the crossing tags (steel).
enum class TagSet { kNone, kAll, kAllButOne, kCorners, kCorridor };

/// One waypoint of a custom path (Scenario::kCustom). A waypoint with stop_s > 0 is a stop (the
/// walker decelerates to it, stands stop_s seconds, starts again); spin_deg != 0 turns on the spot
/// during that stop (the corner is then sharp). `checkpoint` names a checkpoint at the stop.
struct Waypoint {
  double x = 0.0, y = 0.0;
  double stop_s = 0.0;
  double spin_deg = 0.0;
  bool checkpoint = false;
};

struct ScenarioOptions {
  Scenario scenario = Scenario::kRingCorridor;
  uint64_t seed = 1;
  double speed_mps = 0.0;  ///< 0 = scenario default (ring 0.7, office 1.0, steel 1.2, straight 1.0)
  bool with_mag = true;    ///< false: no mag rows (--no-mag)
  double duration_scale = 1.0;  ///< scales the walked distance (laps, rooms, km)
  bool start_walking = false;   ///< no initial standstill: the recording starts in full walk
  TagSet tags = TagSet::kNone;  ///< ring: kAll/kAllButOne/kCorners/kCorridor; steel: kCorners
  double initial_standstill_s =
      0.0;                        ///< 0 = scenario default (ring 10 s, others 6 s, straight 5 s)
  bool use_given_errors = false;  ///< use `errors` as is instead of drawing them from the seed
  SensorErrors errors;
  bool use_given_walker = false;  ///< use `walker` as is instead of drawing it from the seed
  WalkerProfile walker;
  std::vector<Waypoint> custom;  ///< Scenario::kCustom: the path (first waypoint = start)
  double corner_radius_m = 0.5;
  /// Optional per-walk modifiers for tests.
  bool mag_disturbances = true;  ///< false: Earth field only (plus sensor errors)
  /// Walker overrides (the robustness benchmark draws walkers across the whole human range).
  /// walker_k > 0: the walker's steps follow Weinberg's law with this K: the step coefficient is
  /// chosen so that K (a_max - a_min)^(1/4) of the pendulum bounce gives the step length (see
  /// walker_k_step_coeff). heel_strike_gain >= 0 replaces the drawn one (0: a smooth shuffle).
  double walker_k = 0.0;
  double heel_strike_gain = -1.0;
  bool stand_upright = false;  ///< WalkerProfile::stand_upright
  /// The unit worn rotated from what the recording's `mount` says (roll, pitch, yaw in rad, on
  /// top of the drawn belt tilt): the mounting the estimator is not told about.
  Vec3 mount_error_rpy_rad = Vec3::Zero();
  TurnStyle turn_style = TurnStyle::kDrawn;  ///< Scenario::kUturn
  /// The walker's gait shape drawn (draw_gait_shape) from gait_seed (0: from seed) instead of
  /// the default one: a walker's trials under different seeds share its gait.
  bool gait_variety = false;
  uint64_t gait_seed = 0;
};

/// The step coefficient c (s = c sqrt(v)) of a walker whose inverted-pendulum bounce obeys
/// Weinberg's s = K (a_max - a_min)^(1/4): the bounce's peak-to-peak acceleration is
/// (s^2 / 8L)(2 pi f)^2 = pi^2 v^2 / (2L) (f = v / s), so c = K (pi^2 / 2L)^(1/4).
double walker_k_step_coeff(double k, double leg_length_m);

/// A deployed tag (docs/formats.md section 2). facing_deg NaN = omnidirectional.
struct TagSite {
  std::string epc;
  double x = 0.0, y = 0.0, z = 0.0;
  double facing_deg = 0.0;
  double range_m = 2.5;
  double accuracy_m = 0.0;  ///< 0 = empty column (default r/2)
  /// True when the 2-D point (px, py) is inside the lobe of this tag.
  bool in_lobe(double px, double py) const;
};

struct Checkpoint {
  std::string name;
  int64_t t_us = 0;
  double x = 0.0, y = 0.0;
};

struct TruthSample {
  int64_t t_us = 0;
  Vec3 p = Vec3::Zero();         ///< sensor position, world ENU (z = hip height + bounce)
  Quat q_ws = Quat::Identity();  ///< sensor -> world
  double heading_rad = 0.0;      ///< walker's forward direction (path tangent), CCW from +x
  long steps = 0;                ///< foot contacts so far
};

/// A chore of the work or walk-work scenario on the recording clock (DIR/chores.csv).
struct ChoreSpan {
  std::string kind;
  int64_t t0_us = 0, t1_us = 0;
};

/// The truth of a Scenario::kUturn walk (DIR/uturn.csv): the legs and the turn between them.
struct UTurnTruth {
  bool on = false;
  std::string style;                   ///< "pivot" or "arc"
  double turn_deg = 0.0;               ///< heading of leg 2 minus leg 1's (signed, + = left)
  double turn_path_m = 0.0;            ///< the waist's path length in the turn
  double leg_m = 0.0;                  ///< each straight leg
  double turn_speed_mps = 0.0;         ///< the waist's speed in the turn
  double turn_cadence_hz = 0.0;        ///< steps per second in the turn
  int64_t walk0_us = 0, walk1_us = 0;  ///< the walker sets off / stands still
  int64_t turn0_us = 0, turn1_us = 0;  ///< the path's turn: entered / left
  long steps_in_turn = 0;              ///< contacts between turn0 and turn1
};

struct WalkResult {
  std::vector<Checkpoint> checkpoints;
  std::vector<TruthSample> truth;  ///< 10 Hz, true times
  std::vector<TagSite> tags;       ///< the deployed tags (empty without --tags)
  std::vector<int64_t> step_t_us;  ///< true instant of every foot contact (recording clock)
  std::vector<ChoreSpan> chores;   ///< the standing chores (work, walk-work)
  UTurnTruth uturn;                ///< Scenario::kUturn
  long true_steps = 0;
  double path_length_m = 0.0;
  double duration_s = 0.0;
  double start_x = 0.0, start_y = 0.0, start_heading_deg = 0.0;
  int64_t t0_us = 0;           ///< t_us of the walk's time origin
  double speed_mps = 0.0;      ///< commanded walking speed
  double step_length_m = 0.0;  ///< step length at the commanded speed
  WalkerProfile walker;
  SensorErrors errors;                 ///< the values actually used
  Vec3 earth_field_ut = Vec3::Zero();  ///< undisturbed field, world frame
  long imu_rows = 0, mag_rows = 0, tag_rows = 0, dropped_imu = 0;
  bool ok = false;
  std::string error;  ///< why it failed (ok == false)
};

/// Runs the walk and writes every recording row (acc+gyr, mag, tag, evt) in time order to `out`,
/// which must be open (the caller writes the header; see recording_metadata()).
WalkResult simulate(const ScenarioOptions& opt, hal::RecordingWriter& out);

/// The header metadata of a recording of this walk (device, mount, sim-seed, start, ...). Needs
/// the start pose, so it runs the path set-up (cheap) without writing rows.
std::vector<std::pair<std::string, std::string>> recording_metadata(const ScenarioOptions& opt);

/// Draws the per-seed sensor errors and walker (what simulate() uses unless told otherwise).
SensorErrors draw_sensor_errors(uint64_t seed);
WalkerProfile draw_walker(uint64_t seed);

/// Writers of the side files. False with *err naming the file on failure.
bool write_checkpoints_csv(const std::string& path, const WalkResult& r, std::string* err);
bool write_truth_csv(const std::string& path, const WalkResult& r, std::string* err);
/// DIR/steps.csv: `step,t_us`, the true instant of every foot contact.
bool write_steps_csv(const std::string& path, const WalkResult& r, std::string* err);
bool write_tags_csv(const std::string& path, const std::vector<TagSite>& tags, std::string* err);
/// DIR/chores.csv: `chore,t0_us,t1_us` (work, walk-work).
bool write_chores_csv(const std::string& path, const WalkResult& r, std::string* err);

/// DIR/uturn.csv: one row of UTurnTruth (uturn scenario).
bool write_uturn_csv(const std::string& path, const WalkResult& r, std::string* err);

/// Name <-> enum for the command line. False on an unknown name.
bool parse_scenario(const std::string& name, Scenario* out);
bool parse_tag_set(const std::string& name, TagSet* out);
bool parse_turn_style(const std::string& name, TurnStyle* out);
const char* scenario_name(Scenario s);

}  // namespace hips::sim

namespace hips::sim {
/// Everything hips-sim does: DIR/recording.csv (+ checkpoints.csv, truth.csv, steps.csv, and
/// tags.csv when tags are deployed). DIR must exist. False with *err on failure; *result filled
/// either way.
bool write_walk(const ScenarioOptions& opt, const std::string& dir, WalkResult* result,
                std::string* err);
}  // namespace hips::sim
