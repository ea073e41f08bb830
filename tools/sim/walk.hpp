// The walker's motion as a function of time: distance along the path d(t) (cosine speed ramps
// into and out of every stop), the step phase phi(t) (a foot contact at every integer phi), and the
// pose of the waist unit with the gait on top (inverted-pendulum bounce, forward surge, lateral
// sway, pelvis rotations, heel-strike transients). Everything is a closed form of t, so the IMU
// signals can be taken as central differences at any instant.
#pragma once

#include <string>
#include <vector>

#include "base/types.hpp"
#include "tools/sim/path.hpp"
#include "tools/sim/rng.hpp"
#include "tools/sim/sim.hpp"

namespace hips::sim {

/// Non-walking motion while standing (Scenario::kWork, kWalkWork): the trunk moves, the feet do
/// not. Each is a smooth closed form of time (raised-cosine transitions), so the IMU signals stay
/// exact second derivatives.
struct Chore {
  enum class Kind : uint8_t {
    kPivot,        ///< turn on the spot by `amp` rad and back (feet shuffle, no step forward)
    kTrunkTwist,   ///< trunk yaw +-amp at `freq` (working a hose, reaching sideways)
    kBend,         ///< bend forward by `amp` rad at the hips, hold, straighten
    kCrouch,       ///< hips down by `amp` m with the trunk leaning, hold, up
    kSitStand,     ///< sit down on a seat (hips `amp` m lower), stay, stand up
    kWeightShift,  ///< hips sway sideways +-amp m at `freq` (shifting weight foot to foot)
    kHoseWork,     ///< fore-aft pulls of +-amp m at `freq` with trunk pitch (hauling a hose)
  };
  Kind kind = Kind::kPivot;
  double t0 = 0.0, dur = 0.0;  ///< s since the walk's origin
  double amp = 0.0, freq = 0.0;
};
const char* chore_name(Chore::Kind k);

/// An out-and-back walk with a turn between the legs (Scenario::kUturn): the walker slows into
/// the turn over the last second (steps shorten), walks the turn at the speed and cadence below,
/// and speeds up again after it, without stopping.
struct UTurnPlan {
  bool on = false;
  double leg_m = 10.0;
  double turn_len_m = 1.0;     ///< the waist's path in the turn
  double turn_rad = kPi;       ///< + = left
  double cadence_ratio = 1.0;  ///< the turn's cadence / the walker's cruise cadence
  double turn_steps = 0.0;     ///< > 0: the turn takes this many steps (a pivot-like turn)
  double speed_ratio = 0.7;    ///< else: the turn's speed / the cruise speed (a walking arc)
};

/// A chore right after a walk (Scenario::kWalkWork): at the stop of waypoint `waypoint`, `chore`
/// (its t0 set by Walk::build) begins `after_step_s` after the walk's last foot contact, while
/// the pelvis may still be settling from it, and the stop lasts until `stand_after_s` after the
/// chore ends (then the walk goes on, setting off as from any stop).
struct StopChore {
  std::size_t waypoint = 0;
  Chore chore;
  double after_step_s = 0.0;
  double stand_after_s = 0.0;
};

struct WalkPlan {
  std::vector<Waypoint> waypoints;
  double speed_mps = 1.0;
  double initial_stand_s = 6.0;  ///< ignored when start_walking
  double final_stand_s = 5.0;
  bool start_walking = false;
  double corner_radius_m = 0.5;
  std::vector<Chore> chores;           ///< inside standstills (work scenario)
  std::vector<StopChore> stop_chores;  ///< at stops, right after the walk to them (walk-work)
  UTurnPlan uturn;  ///< on: the path is Path::build_out_and_back (waypoints 0, 1)
};

/// A stop of the walk (the initial standstill is stop 0 unless start_walking).
struct Stop {
  double t0 = 0.0, t1 = 0.0;  ///< seconds since the walk's origin
  std::size_t waypoint = 0;
  bool checkpoint = false;
};

class Walk {
 public:
  /// `rng` draws the step-to-step variability of the heel strikes.
  bool build(const WalkPlan& plan, const WalkerProfile& walker, Rng& rng, std::string* err);

  struct Base {
    double d = 0.0;        ///< distance along the path, m
    double v = 0.0;        ///< speed along the path, m/s
    double phi = 0.0;      ///< step phase (contacts at integers)
    double heading = 0.0;  ///< walker's forward direction, rad
    double cadence = 0.0;  ///< steps per second where it is not sqrt(v) / c (a turn), else 0
  };
  /// The walker's progression without the gait (t in seconds since the origin, clamped).
  Base base(double t) const;

  struct Pose {
    Vec3 p = Vec3::Zero();         ///< waist position, world
    Quat q_wb = Quat::Identity();  ///< pelvis (body) -> world, without the unit's mounting tilt
    double heading = 0.0;          ///< walker's forward direction (path tangent)
  };
  Pose pose(double t) const;

  /// Number of foot contacts at or before t.
  long steps_at(double t) const;
  long total_steps() const { return static_cast<long>(contacts_.size()); }
  double duration() const { return duration_; }
  double path_length() const { return path_.length(); }
  double speed() const { return speed_; }
  double step_length_at(double v) const;
  const std::vector<Stop>& stops() const { return stops_; }
  /// The plan's chores, then its stop chores (their t0 resolved).
  const std::vector<Chore>& chores() const { return chores_; }
  const Path& path() const { return path_; }
  const std::vector<double>& contact_times() const { return contacts_; }
  /// An out-and-back walk: when the path's turn is entered and left (s), its speed and cadence.
  double turn_t0() const { return turn_t0_; }
  double turn_t1() const { return turn_t1_; }
  double turn_speed() const { return turn_v_; }
  double turn_cadence() const { return turn_f_; }

 private:
  /// A stretch of an out-and-back move: a ramp up from standing (v 0 -> v1) or down to it
  /// (v0 -> 0), both with cadence sqrt(v) / c as in every walk, a hold, or a raised-cosine blend
  /// of speed and cadence (v0, f0 -> v1, f1). d0, phi0: where it starts.
  struct Piece {
    enum class Kind : uint8_t { kRampUp, kHold, kBlend, kRampDown };
    Kind kind = Kind::kHold;
    double dur = 0.0, v0 = 0.0, v1 = 0.0, f0 = 0.0, f1 = 0.0, d0 = 0.0, phi0 = 0.0;
  };
  struct Segment {
    bool moving = false;
    double t0 = 0.0, t1 = 0.0;
    double d0 = 0.0, d1 = 0.0;
    double v = 0.0;                       ///< cruise speed
    double ta = 0.0, tc = 0.0, td = 0.0;  ///< ramp up, cruise, ramp down durations
    double phi0 = 0.0;
    double h0 = 0.0, dh = 0.0;             ///< standing heading and spin angle
    double spin_t0 = 0.0, spin_dur = 0.0;  ///< spin window relative to t0
    std::vector<Piece> pieces;             ///< an out-and-back move (else the ramps above)
  };
  void eval_move(const Segment& s, double tau, double* d, double* v, double* phi,
                 double* cadence = nullptr) const;
  void eval_piece(const Piece& p, double u, double* d, double* v, double* phi, double* f) const;
  /// Lays out the out-and-back move (leg, blend, turn, blend, leg) with the return leg at pace
  /// x the walker's speed.
  void time_out_and_back(Segment* s, const UTurnPlan& u, double pace) const;
  /// The turn's speed and cadence (turn_v_, turn_f_). False with *err when the legs are short.
  bool time_turn(const UTurnPlan& u, std::string* err);
  /// The path of the plan (an out-and-back one: and its turn's timing). False with *err.
  bool build_path(const WalkPlan& plan, std::string* err);
  /// Times the move s (from its t0, d0, phi0) over len metres: paced to end at a mid-stance when
  /// standing upright.
  void time_walk(Segment* s, const WalkPlan& plan, double len, double ta0);
  /// Places the plan's chores at waypoint wp's stop, which begins at t: each starts its delay
  /// after the last contact. Returns how long the stop must last to hold them (0: none).
  double place_stop_chores(const WalkPlan& plan, std::size_t wp, double t);
  /// The contacts of a move from phase phi to phi_end (integer gait phases crossed).
  void add_contacts(const Segment& s, double phi, double phi_end, Rng& rng);
  /// Times a move of len metres at pace x the walker's speed (a short hop, which never reaches
  /// it: ramps 1/pace as long), its ramp up ta0 at pace 1.
  void time_move(Segment* s, double len, double pace, double ta0) const;
  /// The gait phase at the end of a move.
  double end_phase(const Segment& s) const;
  /// Standing upright: the pace at which the move ends at a mid-stance (Walk::build).
  double pace_to_mid_stance(Segment s, double len, double ta0) const;
  template <typename PhaseAt>
  double pace_to_end_at_mid_stance(double phi0, PhaseAt phase_at) const;
  double sqrt_v_integral(const Segment& s, double tau) const;

  Path path_;
  WalkerProfile walker_;
  double speed_ = 1.0;
  double duration_ = 0.0;
  std::vector<Segment> segs_;
  std::vector<Stop> stops_;
  std::vector<double> contacts_;     ///< contact times, s
  std::vector<double> contact_amp_;  ///< heel strike peak vertical acceleration, m/s^2
  double turn_t0_ = 0.0, turn_t1_ = 0.0, turn_v_ = 0.0, turn_f_ = 0.0;
  double hs_norm_ = 1.0;  ///< peak of the heel strike shape's second derivative
  /// The base phase over which the gait phase surely gains a step (mid_stance_phase_from).
  double phase_span_ = 1.2;
  /// The waist's height below L at step angle a2 (contact 0), in units of half the pendulum's
  /// bounce: (stand_upright ? 1 : 0) + cos a2 without a second harmonic (GaitShape::bounce2).
  double waist_drop(double a2) const;
  /// Step-to-step variability: the gait runs on phi_g = phi + eps(phi), eps a smooth random
  /// function (a few sines of 2-12 steps period), so contacts are not perfectly regular.
  double gait_phase(double phi) const;
  /// The first phase at or after phi where the gait phase is half a step past a contact.
  double mid_stance_phase_from(double phi) const;
  /// The chores' offsets at t: position (body frame: forward, left, up) and trunk yaw, pitch, roll.
  void chore_offset(double t, Vec3* dp_b, Vec3* ypr) const;
  std::vector<Chore> chores_;
  struct Wobble {
    double amp, period, phase;
  };
  Wobble wobble_[4] = {};
};

}  // namespace hips::sim
