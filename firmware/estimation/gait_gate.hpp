// Steps only inside a gait (issue 12). The step detector proposes candidates (one swing of the
// vertical acceleration each); the gate counts them only when they form a gait:
//
//  - Rhythm. Walking is periodic: each step follows the last at a walking cadence, and the
//    cadence changes little from one step to the next. A bout starts with a candidate that
//    comes more than max_interval after the previous one; its candidates are held until
//    confirm_steps of them follow one another within [min_interval, max_interval], each
//    interval within a factor max_ratio of the previous one. Then they all count (each with the
//    length and heading it had when it happened), and later candidates count as they come, as
//    long as the bout lasts. One event or two is not a rhythm: bending, sitting down, a knock,
//    the shuffle of a pivot.
//    The bout is confirmed only once the signal itself repeats at that cadence: the step period
//    of GaitPeriod's autocorrelation within period_tolerance of the last interval (or half of
//    it: a swinging carry repeats once per stride), its correlation at least min_correlation.
//    Peaks alone come from any motion. Until then (a few seconds) candidates stay held, the
//    oldest dropped beyond kMaxHeld.
//    Of the held candidates, leading ones much weaker than the bout's strongest (below
//    lead_swing_frac of its swing) are dropped: the weight shift before a first step.
//    In a confirmed bout a short swing (StepEvent::short_swing: a step into a U-turn, or the
//    waist fidgeting after the last step) is held, up to kMaxShort + 1 candidates in all, the
//    oldest dropped beyond (a U-turn's pivot takes 2-4 short steps, and the braking step into
//    it and the first out of it are short too: six; the seventh place holds the gait's first
//    step after them while it cannot release them yet, or a seventh short swing): they count
//    when a candidate of the gait's own swing follows in rhythm (the walk goes on), and only
//    while each comes within max_ratio of the interval before (a pivot's steps keep a rhythm,
//    the waist's fidgeting does not: a short swing much slower than the one before ends the
//    bout): one when they carried the pelvis forward (Candidate::lead, min_forward_coherence)
//    and so did it (when the walk's steps did: a crouch's first swing after a stop does not),
//    else two;
//    they are dropped when the bout ends. More of them in a row than a pivot takes are a walker
//    slowing for good, or swaying (StepEvent::new_gait, StepSettings::adopt_short_steps): the
//    last starts a bout of its own, held until confirmed as any other and carried forward (the
//    held ones are dropped: a walker slowing for good loses them).
//    A confirmed bout goes on while each interval is within the slowest cadence, and one step
//    more within max_ratio of the one before: a walker slowing to a stop takes its last step
//    later than its cadence (the slowest walkers' last step comes after more than max_interval);
//    intervals that keep growing past it are not a gait. An interval sooner than the signal's
//    step period (a braking step's peak ended early on its shallow valley) is no quicker
//    cadence: the next is judged against the period (a slow walker's pivot).
//  - Posture. The trunk is upright while walking. A candidate while the trunk leans more than
//    max_lean from its walking posture (GaitGate::Posture) ends the bout: bending, crouching,
//    sitting down and standing up move the hips up and down but are not steps.
//  - Level (StepEvent::rise_m). From rest to rest the walking pelvis comes back to its height
//    (its bob is a few cm), or rises or falls by a stair's rise (a step up from a standstill);
//    crouching, kneeling, sitting down and standing up move it by 30-50 cm. The step detector
//    integrates its signal twice from one candidate's peak to the next, the pelvis at rest
//    vertically at both (the bounce's lowest point; where a transition ends), so that a bias
//    cancels (after a pause's first peak, which may come as standing up is under way: at the
//    later one only, the bias taken out as the signal's long-run mean). On a steady climb
//    (stairs, a ramp) the pelvis moves at the climb's speed at every peak: that reads level.
//    Before a bout is confirmed, a candidate after a rise or fall beyond max_step_rise_m ends
//    the bout there and heads none: it was the end of a transition, and the held ones before it
//    (the crouch's, the sitting's) were no walk's; the walk's first step comes after it.
//    A confirmed bout is left to its rhythm (a peak missed there joins two steps' motion,
//    and a phone in a pocket rises and falls with the thigh between its steps).
//  - Bounce (GaitGate::Cues). Walking lifts and lowers the whole body once per step: at the
//    trunk the gravity-aligned acceleration carries a good share of the motion's energy
//    (vertical RMS at least half the horizontal: a share >= min_vertical_share). A unit moved,
//    turned or shaken by hand moves along whatever axis the hand chooses. The running means
//    remember a walk for seconds: each candidate's own swing (since the one before) must bounce
//    too (min_swing_vertical_share), which a hose hauled fore and aft right after a walk does not.
//  - Steady trunk (GaitGate::Cues, when there is a gyro). The walking pelvis tilts and rolls by a
//    few degrees per stride: its rotation rate about horizontal axes stays below max_tilt_rate.
//    A unit turned over by hand, a knock or a vibration spins it far faster. Turning (about
//    gravity) is not a tilt: a step taken while turning counts.
//  - Stride repetition (GaitGate::Cues, when there is a gyro). The pelvis's roll and pitch sway
//    is the same stride after stride (one stride: two steps, left and right): its tilt rate,
//    low-passed and in the levelled frame (heading removed, so turning changes nothing), minus
//    the same rate one stride earlier stays within a few deg/s (max_aperiodic_tilt_rps). A hand
//    moving, turning or shaking a unit does not repeat its rotation at the rhythm of its peaks.
//    A bout is confirmed only on a candidate whose last stride repeats the one before (then it
//    goes on as long as its rhythm: slowing to a stop, the last stride does not repeat). The first
//    strides of a walk follow a standstill and cannot: a candidate that fails keeps only the held
//    candidates of the last initiation_strides strides, so a walk's first steps count at its
//    confirmation and a hand's motion never piles up.
//
// Fixed memory (kMaxHeld and kMaxShort candidates at most are held), nothing on the heap.
#pragma once

#include <array>
#include <cmath>

#include "firmware/estimation/params.hpp"
#include "firmware/estimation/step_detector.hpp"

namespace hips::estimation {

class GaitGate {
 public:
  static constexpr int kMaxHeld = 16;
  /// A pivot's 2-4 and the steps into and out of it; the ring holds one more (kMaxShort + 1).
  static constexpr int kMaxShort = 6;
  static_assert(kMaxShort + 1 < kMaxHeld,
                "GaitGate: the held short swings and the step after them fit out");
  struct Candidate {
    StepEvent ev;
    double length_m = 0.0;
    double heading_rad = 0.0;
    /// Cues::forward_lead() and forward_lead_magnitude() over the candidate's window (both 0:
    /// no opinion).
    Vec2 lead = Vec2::Zero();
    double lead_mag = 0.0;
  };

  struct Rhythm {
    double step_period_s = 0.0;  ///< 0: no periodicity
    double correlation = 0.0;
    bool strides_repeat = true;  ///< Cues::strides_repeat (true: no opinion)
  };

  explicit GaitGate(const GaitGateSettings& s);
  /// A candidate step. Writes the steps that count now (in order) to out[0..n) and returns n:
  /// 0 while a bout is not confirmed, all held candidates when it becomes so.
  /// `rhythm`: the step period and the autocorrelation at it that the signal shows (GaitPeriod).
  int offer(const Candidate& c, bool upright, const Rhythm& rhythm,
            std::array<Candidate, kMaxHeld>* out);
  /// True once the current bout has shown its rhythm.
  bool confirmed() const { return confirmed_; }
  void reset();

  /// The bounce and steady-trunk cues, kept as running means over about a step
  /// (cue_time_constant_s): a few multiply-adds per sample, no window.
  class Cues {
   public:
    explicit Cues(const GaitGateSettings& s)
        : s_(s), tilt_lp_rate_(2.0 * kPi * s.tilt_lp_cutoff_hz) {}
    /// One sample: the detection signal (vertical acceleration, low-passed) and the horizontal
    /// acceleration low-passed alike (any horizontal frame); the rotation rate in the world
    /// frame when the sample has one (nullptr otherwise), and the cosine and sine of the
    /// heading (the stride comparison is in the levelled frame: turning changes nothing).
    void update(double dt, double a_v, const Vec2& a_h, const Vec3* gyr_w, double cos_h = 1.0,
                double sin_h = 0.0);
    /// Vertical variance / total variance of the dynamic acceleration over about a step.
    double vertical_share() const;
    /// RMS rotation rate about horizontal axes (rad/s); negative when there is no gyro.
    double tilt_rate_rps() const { return have_gyr_ ? std::sqrt(tilt2_) : -1.0; }
    /// RMS of the tilt rate's change over one stride (two steps of step_interval_s), over the
    /// last stride (rad/s); negative when there is no opinion (no gyro, no interval, too short).
    double aperiodic_tilt_rps(double step_interval_s) const;
    /// The last stride's tilt repeats the one before (or no opinion), given the interval since
    /// the last step candidate (0 when none).
    bool strides_repeat(double step_interval_s) const {
      return aperiodic_tilt_rps(step_interval_s) <= s_.max_aperiodic_tilt_rps;
    }
    /// The motion looks like a walking trunk's: bouncing, and not spinning over.
    bool gait_like() const;
    /// The swing since the last candidate moved the unit up and down too, as every step lifts
    /// and lowers the body (GaitGateSettings::min_swing_vertical_share; no samples: no opinion).
    bool swing_bounces() const;
    /// How consistently the horizontal acceleration followed the bounce's rate of change in one
    /// direction since the last step candidate (|sum of a_h da_v| / sum of |a_h da_v|, 0..1):
    /// the inverted pendulum carrying the pelvis forward over the stance foot (MountEstimator).
    /// Swaying or bobbing on the spot moves the pelvis without that phase relation: near 0.
    double forward_coherence() const { return lead_mag_ > 0.0 ? lead_.norm() / lead_mag_ : 0.0; }
    const Vec2& forward_lead() const { return lead_; }
    double forward_lead_magnitude() const { return lead_mag_; }
    /// The input had a gap: the stride comparison and forward_coherence() start over (a stride
    /// is not compared with one before the gap, nor a swing summed across it). The running means
    /// are kept: they forget within about a step.
    void reset();
    /// A step candidate `step_interval_s` after the last (0: none): forward_coherence() starts
    /// over for the next one, and the next stride is this step and the next.
    void on_candidate(double step_interval_s = 0.0) {
      lead_ = Vec2::Zero();
      lead_mag_ = 0.0;
      swing_v2_ = swing_h2_ = 0.0;
      last_interval_s_ = step_interval_s;
    }

   private:
    static constexpr double kRingRateHz = 50.0;  ///< the pelvis's sway is below ~3 Hz
    static constexpr std::size_t kRing = 512;    ///< > two of the slowest strides (2 x 2 x 1.8 s)
    // aperiodic_tilt_rps compares the last stride with the one before: two of the slowest
    // strides (two steps of kSlowestStepS each) must fit in the ring.
    static_assert(2.0 * (2.0 * kSlowestStepS * kRingRateHz + 0.5) <= static_cast<double>(kRing),
                  "GaitGate::Cues: the ring must hold two of the slowest strides");
    GaitGateSettings s_;
    double tilt_lp_rate_;  ///< 2 pi x the tilt low-pass's cut-off
    double v_ = 0.0, v2_ = 0.0, h2_ = 0.0, tilt2_ = 0.0;
    Vec2 h_ = Vec2::Zero();
    double prev_av_ = 0.0;
    bool have_av_ = false;      ///< prev_av_ is the last sample's (not before a gap)
    Vec2 lead_ = Vec2::Zero();  ///< sum of a_h da_v since the last candidate (forward_coherence)
    double lead_mag_ = 0.0;     ///< sum of |a_h da_v|
    /// Since the last candidate: the integrals of the squared vertical and horizontal
    /// acceleration about their running means (swing_bounces).
    double swing_v2_ = 0.0, swing_h2_ = 0.0;
    bool have_gyr_ = false;
    double since_gyr_s_ = 0.0;
    Vec2 tilt_lp_ = Vec2::Zero();  ///< levelled tilt rate, low-passed (heel-strike jolts out)
    double since_push_s_ = 0.0;
    double last_interval_s_ = 0.0;  ///< the step before the current one (on_candidate)
    std::size_t pushed_ = 0;        ///< ring samples since the gyro (re)appeared
    std::array<std::array<float, 2>, kRing> ring_{};
  };

  /// The walking posture: the direction of "up" in the body frame while walking (a low-pass
  /// over the confirmed bouts; at first the direction at the initial standstill). upright()
  /// compares the current one with it.
  class Posture {
   public:
    explicit Posture(const GaitGateSettings& s) : s_(s) {}
    void set(const Vec3& up_b) {
      ref_ = up_b.normalized();
      have_ = true;
    }
    /// One sample while walking: the posture follows slowly (a walker's lean changes over
    /// tens of seconds, a bend within one).
    void learn(const Vec3& up_b, double dt);
    bool upright(const Vec3& up_b) const;
    /// Two directions of up within half the allowed lean of each other.
    bool close(const Vec3& a, const Vec3& b) const;
    bool known() const { return have_; }
    const Vec3& reference() const { return ref_; }

   private:
    GaitGateSettings s_;
    Vec3 ref_ = Vec3::UnitZ();
    bool have_ = false;
  };

 private:
  void restart(const Candidate& c);
  /// The bout ends at c, which starts none (its peak is the next interval's start): 0 released.
  int end_bout_at(const Candidate& c);
  /// A candidate in rhythm in a confirmed bout: held when short, else it and the held ones count.
  int go_on(const Candidate& c, std::array<Candidate, kMaxHeld>* out);
  /// Candidates [first, first + n) carried the pelvis forward as a gait does
  /// (GaitGateSettings::min_forward_coherence), or no candidate has an opinion.
  bool progress(const Candidate* first, int n) const;
  /// The first of candidates [first, first + n) has an opinion, and they carried the pelvis
  /// forward.
  bool carried_forward(const Candidate* first, int n) const;
  /// The signal repeats at the last interval (or at half of it: a stride) as a gait does.
  bool periodic(const Rhythm& rhythm) const;
  /// Keeps the held candidates whose peak is at or after t_us.
  void keep_since(int64_t t_us);
  static double swing(const Candidate& c);
  GaitGateSettings s_;
  std::array<Candidate, kMaxHeld> held_{};
  int n_held_ = 0;
  /// A confirmed bout's short swings, held, and a candidate of the gait's swing after them.
  std::array<Candidate, kMaxShort + 1> short_{};
  int n_short_ = 0;
  int n_long_held_ = 0;  ///< of them, not short
  bool confirmed_ = false;
  bool adopted_ = false;        ///< short swings were adopted as a new gait, not confirmed since
  bool steps_forward_ = false;  ///< the bout's last counted step carried the pelvis forward
  bool have_last_ = false;
  int64_t last_peak_us_ = 0;
  double rise_m_ = 0.0;     ///< the pelvis's rise since the last candidate's peak
  bool rise_known_ = true;  ///< every candidate since had a known rise
  double last_interval_s_ = 0.0;
};

}  // namespace hips::estimation
