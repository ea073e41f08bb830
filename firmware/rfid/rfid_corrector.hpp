// RFID position (and heading) corrections: docs/math.md section 5, RISING design section 4.
//
// How the reads of one pass become corrections (decided here; see README.md):
//  * Reads are grouped per tag into PASSES. A tag's pass ends when the tag has not been read for
//    `pass_gap_us` (1 s: at 5 Hz and 70 % read probability five misses in a row happen 0.2 % of
//    the time), or when it has lasted `max_pass_us` (a wearer standing beside a tag then gets a
//    fix every 10 s instead of none).
//  * Passes of different tags whose read intervals overlap (within `together_tol_us`) were read
//    TOGETHER: the wearer was in all their lobes at once. Overlapping passes form a group that is
//    processed only when all its passes have ended; inside a group, passes sharing a common
//    instant form one multi-tag fix (strategies 3 and 4), passes in sequence form single fixes in
//    time order.
//  * The PASS TIME is the midpoint of the first and last read (of the common interval, for a
//    multi-tag fix): walking past a symmetric lobe at constant speed, that is when the wearer was
//    closest to the lobe centre. RSSI is not used: readers may not report it, and a peak over
//    5-15 multipath-affected reads was not shown to do better (not measured here).
//  * The strategy is chosen, and the fix computed, on the estimate AT THE PASS TIME, taken from a
//    history ring of the navigator's positions; the current estimate is then moved by the same
//    shift, so the displacement walked since the pass time is kept and the pass does not drag
//    the wearer back. The covariance becomes the fix's plus the dead-reckoning growth since the
//    pass time.
//  * Heading: two consecutive fixes A, B more than `heading_min_baseline_m` apart, joined by a
//    mostly straight walk, measure the mean heading error as the angle from the dead-reckoned
//    displacement (p_B - p_A) to the tag displacement (T_B - T_A). It is returned as a
//    HeadingFix for the navigator to fuse into its yaw. The navigator then reports the angle it
//    actually applied (on_heading_applied), and the displacement walked since B, which was
//    dead-reckoned with the same wrong heading, is rotated by that angle about B. (Rotating by
//    the measured angle instead would over-correct whenever the navigator fuses it with a gain
//    below one.)
//  * A pass needs `min_reads_per_pass` (2) reads: a lone read may be a reflection.
//  * Trust: unknown EPCs never move the estimate; a read whose lobe is farther from the last fix
//    than the wearer can have walked since is rejected; tags read together whose lobes cannot
//    both hold the wearer are dropped from the fix. Distance from the dead-reckoned estimate is
//    never a reason to reject (that is the drift the tags are there to remove).
//
// Real-time use: no allocation after construction (the history ring and per-tag counters are
// sized in the constructor); fixed-size Eigen only.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "firmware/estimation/types.hpp"
#include "firmware/rfid/tag_map.hpp"

namespace hips::rfid {

/// The navigator's horizontal position estimate: world ENU (m) and its covariance (m^2).
struct PositionState {
  Vec2 p = Vec2::Zero();
  Mat2 P = Mat2::Identity();
};

/// A measured heading error: add delta_rad to the heading estimate (fuse it as a yaw
/// measurement of variance var_rad2).
struct HeadingFix {
  int64_t t_us = 0;           ///< when it was produced (the call's time)
  int64_t t_from_us = 0;      ///< pass time of fix A
  int64_t t_to_us = 0;        ///< pass time of fix B
  double delta_rad = 0.0;     ///< correction to add to the heading, rad (CCW positive)
  double var_rad2 = 0.0;      ///< its variance, rad^2
  double baseline_m = 0.0;    ///< |T_B - T_A|
  Vec2 pivot = Vec2::Zero();  ///< the estimate at t_to_us (after its fix)
};

inline constexpr int kMaxTagsPerFix = 8;

/// One applied position correction.
struct CorrectionEvent {
  int64_t t_us = 0;       ///< when applied (the time of the call that closed the pass)
  int64_t t_pass_us = 0;  ///< the pass time the fix refers to
  int strategy = 0;       ///< 1..4, docs/math.md section 5 numbering
  int n_tags = 0;
  std::array<int, kMaxTagsPerFix> tags{};  ///< TagMap indices of the tags that took part
  Vec2 before = Vec2::Zero();              ///< current estimate before the correction
  Vec2 after = Vec2::Zero();               ///< and after
  Vec2 pass_before = Vec2::Zero();         ///< the estimate at t_pass_us, before
  Vec2 pass_after = Vec2::Zero();          ///< and after (the fix itself)
  Mat2 P_after = Mat2::Zero();             ///< current covariance after
  bool heading_fix = false;                ///< this fix also produced the call's HeadingFix
};

/// What one on_read / on_time call did.
struct RfidOutput {
  static constexpr int kMaxEvents = 8;
  int n_events = 0;
  std::array<CorrectionEvent, kMaxEvents> events{};
  bool has_heading = false;  ///< heading holds a fix to apply (the sum, if several)
  HeadingFix heading{};
  void clear() {
    n_events = 0;
    has_heading = false;
  }
};

enum class RejectReason : uint8_t {
  kUnknownEpc,        ///< EPC not in the map
  kOutOfOrder,        ///< read earlier than the previous input
  kTooFarFromFix,     ///< lobe farther from the last fix than the wearer can have walked
  kConflictingLobes,  ///< read together with tags whose lobes it cannot share
  kNoSlot,            ///< more tags in range at once than the corrector tracks
};
const char* to_string(RejectReason r);

/// One rejection, for the log.
struct RejectRecord {
  int64_t t_us = 0;
  Epc epc;
  RejectReason reason = RejectReason::kUnknownEpc;
  double excess_m = 0.0;  ///< how far beyond the bound (kTooFarFromFix, kConflictingLobes)
};

struct RfidStats {
  uint64_t reads = 0;           ///< every on_read call
  uint64_t accepted_reads = 0;  ///< reads that joined a pass
  uint64_t unknown_epc = 0;
  uint64_t out_of_order = 0;
  uint64_t rejected_far = 0;       ///< reads rejected by the speed bound
  uint64_t rejected_conflict = 0;  ///< tag passes dropped from a fix for conflicting lobes
  uint64_t no_slot = 0;
  uint64_t passes = 0;        ///< tag passes ended
  uint64_t short_passes = 0;  ///< passes with fewer than min_reads_per_pass reads (unused)
  uint64_t fixes = 0;         ///< corrections applied
  std::array<uint64_t, 5> per_strategy{};  ///< [1..4]
  uint64_t heading_fixes = 0;
  uint64_t heading_skipped = 0;  ///< consecutive fixes that could not measure heading
  uint64_t history_misses = 0;   ///< pass time older than the history ring
  uint64_t events_dropped = 0;   ///< corrections applied but not reported (RfidOutput full)
};

struct TagStats {
  uint32_t reads = 0;
  uint32_t rejected = 0;
  uint32_t passes = 0;
  uint32_t fixes = 0;
};

struct UnknownEpcCount {
  Epc epc;
  uint32_t count = 0;
};

struct RfidConfig {
  int64_t pass_gap_us = 1'000'000;        ///< a tag's pass ends after this long without a read
  int64_t max_pass_us = 10'000'000;       ///< and is cut after this long
  uint32_t min_reads_per_pass = 2;        ///< a pass of a single read does not correct
  int64_t together_tol_us = 0;            ///< slack on "read intervals overlap" (0: a real overlap)
  double max_speed_mps = 2.5;             ///< the wearer's speed bound
  double conflict_margin_m = 0.5;         ///< slack on "lobes can both hold the wearer"
  double heading_min_baseline_m = 5.0;    ///< shorter stretches say little about heading
  double heading_min_straightness = 0.8;  ///< chord / path length of the dead-reckoned stretch
  double heading_max_abs_rad = 45.0 * kDegToRad;  ///< larger measured errors are not trusted
  std::size_t history_size = 2048;                ///< positions kept (steps: ~17 min at 2 steps/s)
  /// Strategy 1 (one tag, prediction outside its lobe). false: the design's reset to the lobe
  /// centre (docs/math.md section 5). true: a Kalman update with the lobe centre, then onto the
  /// lobe's edge if still outside -- the design's reset when the prediction is uncertain, without
  /// throwing away an accurate dead reckoning. The navigator uses true (firmware/rfid/README.md).
  bool single_tag_fuse = false;
};

class RfidCorrector {
 public:
  /// `map` must outlive the corrector. Allocates the history ring and per-tag counters here.
  explicit RfidCorrector(const TagMap& map, const RfidConfig& cfg = RfidConfig{});

  /// Forgets passes, history and the last fix (stats are kept).
  void reset();

  /// Declares a known position (e.g. `--start X,Y`) with standard deviation sigma_m: it acts
  /// as the last fix for the speed bound. Without it, no read is rejected as too far until the
  /// first fix.
  void seed_fix(int64_t t_us, const Vec2& p, double sigma_m);

  /// The navigator's estimate after each step (and at start), in time order.
  void on_position(int64_t t_us, const PositionState& s);

  /// One tag read. Ends passes that are due (at r.t_us), applies their corrections to s, then
  /// files the read. Returns the number of corrections applied.
  int on_read(const TagRead& r, PositionState& s, RfidOutput* out);

  /// The passage of time (call it after each step or sample): ends passes that are due.
  int on_time(int64_t t_us, PositionState& s, RfidOutput* out);

  /// After fusing a HeadingFix, the navigator reports the yaw change it applied (rad, CCW; e.g.
  /// K * delta_rad for a Kalman gain K). The estimate walked since the last fix's pass time is
  /// rotated by it about that fix (s.p and the history). Call it before the next on_position.
  void on_heading_applied(double applied_rad, PositionState& s);

  const RfidStats& stats() const { return stats_; }
  const TagStats& tag_stats(std::size_t tag_index) const { return tag_stats_[tag_index]; }
  /// Distinct unknown EPCs seen (up to kMaxUnknown; the count in stats() is complete).
  static constexpr int kMaxUnknown = 16;
  int n_unknown_epcs() const { return n_unknown_; }
  const UnknownEpcCount& unknown_epc(int i) const { return unknown_[static_cast<std::size_t>(i)]; }
  /// The last rejections (ring of kMaxRejects; oldest first).
  static constexpr int kMaxRejects = 32;
  int n_rejects() const;
  const RejectRecord& reject(int i) const;

  const RfidConfig& config() const { return cfg_; }

 private:
  static constexpr int kMaxSlots = 16;
  struct Slot {
    bool used = false;
    bool open = false;
    int tag = -1;
    int64_t first_us = 0;
    int64_t last_us = 0;
    uint32_t n = 0;
  };
  struct HistEntry {
    int64_t t_us = 0;
    Vec2 p = Vec2::Zero();
    Mat2 P = Mat2::Zero();
  };
  /// The last applied fix: the tag-only position it vouched for.
  struct Anchor {
    bool valid = false;
    int64_t t_us = 0;
    Vec2 tags_p = Vec2::Zero();    ///< tag-only position (lobe centre, or mean of centres)
    Mat2 tags_cov = Mat2::Zero();  ///< its covariance
    double sigma_m = 0.0;          ///< an accuracy for the speed bound
    double extent_m = 0.0;         ///< how far from tags_p the wearer may have been (lobe radius)
    Mat2 cov_after_fix = Mat2::Zero();  ///< history covariance at t_us after the fix (DR growth)
  };
  struct Cluster {
    int n = 0;
    std::array<int, kMaxTagsPerFix> slot{};
    int64_t lo_us = 0, hi_us = 0;  ///< common interval
    int64_t t_pass_us = 0;
  };
  /// Passes that overlap in time, as a union-find over the slots.
  struct PassGroups {
    std::array<int, kMaxSlots> parent{};
    int root(int i) const;
  };
  /// The tags of a cluster that are trusted for its fix.
  struct FixTags {
    int n = 0;
    std::array<int, kMaxTagsPerFix> tag{};  ///< TagMap indices
    int64_t t_pass_us = 0;                  ///< midpoint of their common interval
  };
  /// A computed fix, at the pass time.
  struct Fix {
    int strategy = 0;
    Vec2 p = Vec2::Zero();  ///< the estimate at the pass time after the fix
    Mat2 P = Mat2::Zero();
    Vec2 tags_p = Vec2::Zero();  ///< what the tags alone vouch for
    Mat2 tags_cov = Mat2::Zero();
    double extent_m = 0.0;  ///< how far from tags_p the wearer may have been
  };
  struct HeadingMeasure {
    bool ok = false;
    double delta_rad = 0.0;
    double var_rad2 = 0.0;
    double baseline_m = 0.0;
  };

  int advance(int64_t t_us, PositionState& s, RfidOutput* out);
  bool end_due_passes(int64_t t_us);
  PassGroups group_overlapping_passes() const;
  int collect_ready_passes(int64_t t_us, const PassGroups& groups,
                           std::array<int, kMaxSlots>& ready) const;
  int form_clusters(const PassGroups& groups, std::array<int, kMaxSlots>& ready, int n_ready,
                    std::array<Cluster, kMaxSlots>& clusters) const;

  void apply_cluster(int64_t now_us, const Cluster& c, PositionState& s, RfidOutput* out);
  FixTags trusted_tags(int64_t now_us, const Cluster& c);
  void drop_conflicting_lobes(int64_t now_us, int n, const std::array<int, kMaxTagsPerFix>& tags,
                              std::array<bool, kMaxTagsPerFix>& keep);
  void estimate_at_pass(int64_t t_pass_us, Vec2& p, Mat2& P);
  Fix compute_fix(const FixTags& tags, const Vec2& p_c, const Mat2& P_c) const;
  Fix single_tag_fix(const Tag& t, bool inside, const Vec2& p_c, const Mat2& P_c) const;
  Fix lobe_mean_fix(const FixTags& tags) const;
  Fix fused_fix(const FixTags& tags, const Vec2& p_c, const Mat2& P_c) const;
  HeadingMeasure measure_heading(int64_t t_pass_us, const Vec2& p_c, const Mat2& P_c,
                                 const Fix& fix);
  void shift_track(int64_t t_pass_us, const Vec2& p_c, const Mat2& P_c, const Fix& fix,
                   PositionState& s);
  void count_fix(const FixTags& tags, int strategy, bool heading_ok);
  void report_heading(int64_t now_us, int64_t t_prev_fix, int64_t t_pass_us, const Fix& fix,
                      const HeadingMeasure& h, RfidOutput& out) const;
  void report_correction(int64_t now_us, const FixTags& tags, const Fix& fix, const Vec2& before,
                         const Vec2& p_c, const PositionState& s, bool heading_ok, RfidOutput& out);
  const Tag& map_tag(int index) const;
  void note_reject(int64_t t_us, const Epc& epc, RejectReason why, double excess_m);
  void note_unknown(const Epc& epc);

  // History ring.
  std::size_t hist_index(std::size_t logical) const {
    return (hist_head_ + logical) % hist_.size();
  }
  bool hist_at(int64_t t_us, Vec2& p, Mat2& P) const;
  double hist_path_length(int64_t t0_us, int64_t t1_us) const;

  const TagMap& map_;
  RfidConfig cfg_;
  std::vector<HistEntry> hist_;
  std::size_t hist_head_ = 0;
  std::size_t hist_count_ = 0;
  std::array<Slot, kMaxSlots> slots_{};
  int n_used_ = 0;  ///< slots in use
  Anchor anchor_{};
  int64_t last_read_us_ = INT64_MIN;  ///< reads must come in time order
  int64_t now_us_ = INT64_MIN;        ///< latest time seen by on_read / on_time
  RfidStats stats_{};
  std::vector<TagStats> tag_stats_;
  std::array<UnknownEpcCount, kMaxUnknown> unknown_{};
  int n_unknown_ = 0;
  std::array<RejectRecord, kMaxRejects> rejects_{};
  int reject_head_ = 0;
  int reject_count_ = 0;
};

}  // namespace hips::rfid
