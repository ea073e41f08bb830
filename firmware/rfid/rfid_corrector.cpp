#include "firmware/rfid/rfid_corrector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hips::rfid {

namespace {

constexpr double kUsToS = 1e-6;

// Index conversion for the fixed arrays (indices are small non-negative ints).
constexpr std::size_t as_index(int i) { return static_cast<std::size_t>(i); }

Mat2 sym(const Mat2& m) { return 0.5 * (m + m.transpose()); }

Vec2 perp(const Vec2& v) { return Vec2(-v.y(), v.x()); }

// The symmetric part of m with its eigenvalues raised to at least `floor` (a PSD clamp when
// floor is 0), in closed form: for [a b; b c] the eigenvalues are (a+c)/2 ± hypot((a-c)/2, b).
Mat2 eig_floor(const Mat2& m, double floor) {
  const Mat2 s = sym(m);
  const double a = s(0, 0), b = s(0, 1), c = s(1, 1);
  const double mean = 0.5 * (a + c);
  const double radius = std::hypot(0.5 * (a - c), b);
  const double hi = mean + radius, lo = mean - radius;
  if (lo >= floor) return s;                           // nothing to raise
  if (radius == 0.0) return floor * Mat2::Identity();  // isotropic: every direction is below it
  // Eigenvector of `hi` from the row of the larger diagonal entry (the well-conditioned one).
  const Vec2 v_hi = a >= c ? Vec2(hi - c, b).normalized() : Vec2(b, hi - a).normalized();
  const Vec2 v_lo = perp(v_hi);
  return std::max(hi, floor) * v_hi * v_hi.transpose() +
         std::max(lo, floor) * v_lo * v_lo.transpose();
}

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

Vec2 rotate(const Vec2& v, double a) {
  const double c = std::cos(a);
  const double s = std::sin(a);
  return Vec2(c * v.x() - s * v.y(), s * v.x() + c * v.y());
}

}  // namespace

const char* to_string(RejectReason r) {
  switch (r) {
    case RejectReason::kUnknownEpc: return "unknown-epc";
    case RejectReason::kOutOfOrder: return "out-of-order";
    case RejectReason::kTooFarFromFix: return "too-far-from-last-fix";
    case RejectReason::kConflictingLobes: return "conflicting-lobes";
    case RejectReason::kNoSlot: return "no-slot";
  }
  return "?";
}

RfidCorrector::RfidCorrector(const TagMap& map, const RfidConfig& cfg)
    : map_(map),
      cfg_(cfg),
      hist_(cfg.history_size < 2 ? 2 : cfg.history_size),
      tag_stats_(map.size()) {}

void RfidCorrector::reset() {
  hist_head_ = 0;
  hist_count_ = 0;
  for (Slot& s : slots_) s = Slot{};
  n_used_ = 0;
  anchor_ = Anchor{};
  last_read_us_ = INT64_MIN;
  now_us_ = INT64_MIN;
}

void RfidCorrector::seed_fix(int64_t t_us, const Vec2& p, double sigma_m) {
  if (!(sigma_m >= 0.0)) sigma_m = 0.0;
  anchor_.valid = true;
  anchor_.t_us = t_us;
  anchor_.tags_p = p;
  anchor_.tags_cov = sigma_m * sigma_m * Mat2::Identity();
  anchor_.sigma_m = sigma_m;
  anchor_.extent_m = 0.0;
  anchor_.cov_after_fix = anchor_.tags_cov;
}

void RfidCorrector::on_position(int64_t t_us, const PositionState& s) {
  if (hist_count_ > 0) {
    HistEntry& last = hist_[hist_index(hist_count_ - 1)];
    if (t_us < last.t_us) return;  // out of order: the history must stay sorted
    if (t_us == last.t_us) {
      last.p = s.p;
      last.P = sym(s.P);
      return;
    }
  }
  if (hist_count_ < hist_.size()) {
    hist_[hist_index(hist_count_)] = HistEntry{t_us, s.p, sym(s.P)};
    ++hist_count_;
  } else {
    hist_[hist_head_] = HistEntry{t_us, s.p, sym(s.P)};
    hist_head_ = (hist_head_ + 1) % hist_.size();
  }
}

bool RfidCorrector::hist_at(int64_t t_us, Vec2& p, Mat2& P) const {
  if (hist_count_ == 0) return false;
  const HistEntry& first = hist_[hist_index(0)];
  const HistEntry& last = hist_[hist_index(hist_count_ - 1)];
  if (t_us <= first.t_us) {
    p = first.p;
    P = first.P;
    return true;
  }
  if (t_us >= last.t_us) {
    p = last.p;
    P = last.P;
    return true;
  }
  // First entry with time >= t_us (exists, and is not entry 0).
  std::size_t lo = 0;
  std::size_t hi = hist_count_ - 1;
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (hist_[hist_index(mid)].t_us < t_us) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  const HistEntry& b = hist_[hist_index(lo)];
  const HistEntry& a = hist_[hist_index(lo - 1)];
  const double w = static_cast<double>(t_us - a.t_us) / static_cast<double>(b.t_us - a.t_us);
  p = a.p + w * (b.p - a.p);
  P = a.P + w * (b.P - a.P);
  return true;
}

double RfidCorrector::hist_path_length(int64_t t0_us, int64_t t1_us) const {
  Vec2 prev;
  Mat2 unused;
  if (!hist_at(t0_us, prev, unused)) return 0.0;
  double len = 0.0;
  for (std::size_t i = 0; i < hist_count_; ++i) {
    const HistEntry& e = hist_[hist_index(i)];
    if (e.t_us <= t0_us) continue;
    if (e.t_us >= t1_us) break;
    len += (e.p - prev).norm();
    prev = e.p;
  }
  Vec2 end;
  hist_at(t1_us, end, unused);
  return len + (end - prev).norm();
}

void RfidCorrector::note_reject(int64_t t_us, const Epc& epc, RejectReason why, double excess_m) {
  RejectRecord& r = rejects_[as_index(reject_head_)];
  r.t_us = t_us;
  r.epc = epc;
  r.reason = why;
  r.excess_m = excess_m;
  reject_head_ = (reject_head_ + 1) % kMaxRejects;
  if (reject_count_ < kMaxRejects) ++reject_count_;
}

int RfidCorrector::n_rejects() const { return reject_count_; }

const RejectRecord& RfidCorrector::reject(int i) const {
  const int oldest = reject_count_ < kMaxRejects ? 0 : reject_head_;
  return rejects_[as_index((oldest + i) % kMaxRejects)];
}

void RfidCorrector::note_unknown(const Epc& epc) {
  for (int i = 0; i < n_unknown_; ++i) {
    if (unknown_[as_index(i)].epc == epc) {
      ++unknown_[as_index(i)].count;
      return;
    }
  }
  if (n_unknown_ < kMaxUnknown) {
    unknown_[as_index(n_unknown_)] = UnknownEpcCount{epc, 1};
    ++n_unknown_;
  }
}

int RfidCorrector::on_read(const TagRead& r, PositionState& s, RfidOutput* out) {
  if (out) out->clear();
  ++stats_.reads;
  if (r.t_us < last_read_us_) {
    ++stats_.out_of_order;
    note_reject(r.t_us, r.epc, RejectReason::kOutOfOrder, 0.0);
    return 0;
  }
  last_read_us_ = r.t_us;
  const int n = advance(r.t_us, s, out);

  const int idx = map_.index_of(r.epc);
  if (idx < 0) {
    // Never trusted: an EPC we cannot place says nothing about where the wearer is.
    // (Counted in their own table, not in the rejection log, which they would flood.)
    ++stats_.unknown_epc;
    note_unknown(r.epc);
    return n;
  }
  const std::size_t ui = as_index(idx);
  const Tag& tag = map_.tag(ui);
  ++tag_stats_[ui].reads;

  if (anchor_.valid) {
    // Speed bound from the last fix: the wearer was within extent of tags_p at the fix, has
    // walked at most v*dt since, and is within the lobe radius of this tag's lobe centre now.
    // Both accuracies widen it for map errors. Being far from the dead-reckoned estimate is NOT a
    // reason: that is the drift a fix removes.
    const double dt = static_cast<double>(std::max<int64_t>(0, r.t_us - anchor_.t_us)) * kUsToS;
    const double bound = cfg_.max_speed_mps * dt + tag.accuracy_m + anchor_.sigma_m +
                         tag.lobe_radius_m + anchor_.extent_m;
    const double dist = (tag.lobe_centre - anchor_.tags_p).norm();
    if (dist > bound) {
      ++stats_.rejected_far;
      ++tag_stats_[ui].rejected;
      note_reject(r.t_us, r.epc, RejectReason::kTooFarFromFix, dist - bound);
      return n;
    }
  }

  Slot* slot = nullptr;
  Slot* free_slot = nullptr;
  for (Slot& sl : slots_) {
    if (sl.used && sl.open && sl.tag == idx) {
      slot = &sl;
      break;
    }
    if (!sl.used && free_slot == nullptr) free_slot = &sl;
  }
  if (slot == nullptr) {
    if (free_slot == nullptr) {
      ++stats_.no_slot;
      ++tag_stats_[ui].rejected;
      note_reject(r.t_us, r.epc, RejectReason::kNoSlot, 0.0);
      return n;
    }
    slot = free_slot;
    *slot = Slot{true, true, idx, r.t_us, r.t_us, 0};
    ++n_used_;
  }
  slot->last_us = r.t_us;
  ++slot->n;
  ++stats_.accepted_reads;
  return n;
}

void RfidCorrector::on_heading_applied(double applied_rad, PositionState& s) {
  if (!anchor_.valid || !std::isfinite(applied_rad) || applied_rad == 0.0) return;
  // The stretch walked since the last fix was dead-reckoned with the heading error the
  // navigator just removed (in part or in full): rotate it about the fix by what was removed.
  Vec2 pivot = s.p;
  Mat2 unused;
  if (!hist_at(anchor_.t_us, pivot, unused)) return;
  for (std::size_t i = 0; i < hist_count_; ++i) {
    HistEntry& e = hist_[hist_index(i)];
    if (e.t_us > anchor_.t_us) e.p = pivot + rotate(e.p - pivot, applied_rad);
  }
  s.p = pivot + rotate(s.p - pivot, applied_rad);
}

int RfidCorrector::on_time(int64_t t_us, PositionState& s, RfidOutput* out) {
  if (out) out->clear();
  return advance(t_us, s, out);
}

const Tag& RfidCorrector::map_tag(int index) const { return map_.tag(as_index(index)); }

int RfidCorrector::advance(int64_t t_us, PositionState& s, RfidOutput* out) {
  if (t_us < now_us_) t_us = now_us_;  // time never runs back for the pass logic
  now_us_ = t_us;
  if (n_used_ == 0) return 0;  // no pass (most samples)
  // Only an ended pass can make a fix: without one (most samples) there is nothing to group.
  if (!end_due_passes(t_us)) return 0;
  const PassGroups groups = group_overlapping_passes();
  std::array<int, kMaxSlots> ready{};
  const int n_ready = collect_ready_passes(t_us, groups, ready);
  if (n_ready == 0) return 0;
  std::array<Cluster, kMaxSlots> clusters{};
  const int n_clusters = form_clusters(groups, ready, n_ready, clusters);

  const uint64_t before = stats_.fixes;
  for (int c = 0; c < n_clusters; ++c) {
    apply_cluster(t_us, clusters[as_index(c)], s, out);
  }
  for (int k = 0; k < n_ready; ++k) slots_[as_index(ready[as_index(k)])] = Slot{};
  n_used_ -= n_ready;
  return static_cast<int>(stats_.fixes - before);
}

// Closes the passes that are due at t_us; true if any pass (new or earlier) has ended.
bool RfidCorrector::end_due_passes(int64_t t_us) {
  bool any_ended = false;
  for (Slot& sl : slots_) {
    if (!sl.used) continue;
    if (sl.open &&
        (t_us - sl.last_us > cfg_.pass_gap_us || t_us - sl.first_us >= cfg_.max_pass_us)) {
      sl.open = false;
      ++stats_.passes;
      ++tag_stats_[as_index(sl.tag)].passes;
    }
    any_ended = any_ended || !sl.open;
  }
  return any_ended;
}

int RfidCorrector::PassGroups::root(int i) const {
  while (parent[as_index(i)] != i) i = parent[as_index(i)];
  return i;
}

// Groups overlapping passes (union-find over at most kMaxSlots). An open pass may still grow at
// its end, so it overlaps every pass that ended after it began.
RfidCorrector::PassGroups RfidCorrector::group_overlapping_passes() const {
  PassGroups g;
  for (int i = 0; i < kMaxSlots; ++i) g.parent[as_index(i)] = i;
  const int64_t tol = cfg_.together_tol_us;
  auto overlaps = [tol](const Slot& a, const Slot& b) {
    const int64_t a_last = a.open ? INT64_MAX / 2 : a.last_us;
    const int64_t b_last = b.open ? INT64_MAX / 2 : b.last_us;
    return a.first_us <= b_last + tol && b.first_us <= a_last + tol;
  };
  for (int i = 0; i < kMaxSlots; ++i) {
    const Slot& a = slots_[as_index(i)];
    if (!a.used) continue;
    for (int j = i + 1; j < kMaxSlots; ++j) {
      const Slot& b = slots_[as_index(j)];
      if (b.used && overlaps(a, b)) g.parent[as_index(g.root(j))] = g.root(i);
    }
  }
  return g;
}

// The ended passes whose group has no open pass left; returns how many.
int RfidCorrector::collect_ready_passes(int64_t t_us, const PassGroups& groups,
                                        std::array<int, kMaxSlots>& ready) const {
  std::array<bool, kMaxSlots> group_open{};
  for (int i = 0; i < kMaxSlots; ++i) {
    const Slot& a = slots_[as_index(i)];
    if (a.used && a.open) group_open[as_index(groups.root(i))] = true;
  }
  int n_ready = 0;
  for (int i = 0; i < kMaxSlots; ++i) {
    const Slot& a = slots_[as_index(i)];
    // A group whose passes keep chaining (a dense deployment with some tag always in range)
    // would never close: an ended pass waits at most max_pass for the rest of its group.
    const bool stale = !a.open && t_us - a.last_us > cfg_.max_pass_us;
    if (a.used && !a.open && (!group_open[as_index(groups.root(i))] || stale)) {
      ready[as_index(n_ready++)] = i;
    }
  }
  return n_ready;
}

// Inside each ready group, passes sharing a common instant form one fix: sorted by pass
// midpoint, clusters grow greedily while the common interval stays non-empty. Clusters never
// mix groups. Returns the number of clusters, sorted by pass time.
int RfidCorrector::form_clusters(const PassGroups& groups, std::array<int, kMaxSlots>& ready,
                                 int n_ready, std::array<Cluster, kMaxSlots>& clusters) const {
  auto mid = [this](int i) {
    const Slot& a = slots_[as_index(i)];
    return a.first_us + (a.last_us - a.first_us) / 2;
  };
  std::sort(ready.begin(), ready.begin() + n_ready, [&](int a, int b) {
    const int64_t mid_a = mid(a);
    const int64_t mid_b = mid(b);
    return mid_a != mid_b ? mid_a < mid_b : a < b;
  });
  const int64_t tol = cfg_.together_tol_us;
  int n_clusters = 0;
  std::array<bool, kMaxSlots> done{};
  for (int k = 0; k < n_ready; ++k) {
    const int first = ready[as_index(k)];
    if (done[as_index(first)]) continue;
    const int root = groups.root(first);
    Cluster* cur = nullptr;
    for (int m = k; m < n_ready; ++m) {
      const int i = ready[as_index(m)];
      if (done[as_index(i)] || groups.root(i) != root) continue;
      const Slot& a = slots_[as_index(i)];
      const bool joins = cur != nullptr && cur->n < kMaxTagsPerFix &&
                         a.first_us <= cur->hi_us + tol && a.last_us >= cur->lo_us - tol;
      if (joins) {
        cur->slot[as_index(cur->n++)] = i;
        cur->lo_us = std::max(cur->lo_us, a.first_us);
        cur->hi_us = std::min(cur->hi_us, a.last_us);
      } else {
        cur = &clusters[as_index(n_clusters++)];
        cur->n = 1;
        cur->slot[0] = i;
        cur->lo_us = a.first_us;
        cur->hi_us = a.last_us;
      }
      done[as_index(i)] = true;
    }
  }
  for (int c = 0; c < n_clusters; ++c) {
    Cluster& cl = clusters[as_index(c)];
    // With the tolerance the "common" interval may be inverted; its midpoint is still the
    // instant between the passes.
    cl.t_pass_us = cl.lo_us + (cl.hi_us - cl.lo_us) / 2;
  }
  std::sort(clusters.begin(), clusters.begin() + n_clusters,
            [](const Cluster& a, const Cluster& b) { return a.t_pass_us < b.t_pass_us; });
  return n_clusters;
}

void RfidCorrector::apply_cluster(int64_t now_us, const Cluster& c, PositionState& s,
                                  RfidOutput* out) {
  const FixTags tags = trusted_tags(now_us, c);
  if (tags.n == 0) return;
  Vec2 p_c = s.p;
  Mat2 P_c = sym(s.P);
  estimate_at_pass(tags.t_pass_us, p_c, P_c);
  const Fix fix = compute_fix(tags, p_c, P_c);
  // Heading from the previous fix A to this one B, measured before the shift (shifts are rigid,
  // so the dead-reckoned displacement is the same either way).
  const HeadingMeasure heading = measure_heading(tags.t_pass_us, p_c, P_c, fix);
  const Vec2 before = s.p;
  shift_track(tags.t_pass_us, p_c, P_c, fix, s);
  const int64_t t_prev_fix = anchor_.t_us;
  anchor_.valid = true;
  anchor_.t_us = tags.t_pass_us;
  anchor_.tags_p = fix.tags_p;
  anchor_.tags_cov = fix.tags_cov;
  anchor_.sigma_m = std::sqrt(0.5 * fix.tags_cov.trace());
  anchor_.extent_m = fix.extent_m;
  anchor_.cov_after_fix = fix.P;
  count_fix(tags, fix.strategy, heading.ok);

  if (out == nullptr) return;
  if (heading.ok) report_heading(now_us, t_prev_fix, tags.t_pass_us, fix, heading, *out);
  report_correction(now_us, tags, fix, before, p_c, s, heading.ok, *out);
}

// The cluster's tags with enough reads and lobes that can hold the wearer together, with the
// pass time of their common interval.
RfidCorrector::FixTags RfidCorrector::trusted_tags(int64_t now_us, const Cluster& c) {
  std::array<int, kMaxTagsPerFix> tag_idx{};
  std::array<bool, kMaxTagsPerFix> keep{};
  for (int k = 0; k < c.n; ++k) {
    const Slot& sl = slots_[as_index(c.slot[as_index(k)])];
    tag_idx[as_index(k)] = sl.tag;
    // A lone read is as likely a reflection as a pass (and, if real, was at the lobe's edge):
    // too little to move the estimate on.
    keep[as_index(k)] = sl.n >= cfg_.min_reads_per_pass;
    if (!keep[as_index(k)]) ++stats_.short_passes;
  }
  drop_conflicting_lobes(now_us, c.n, tag_idx, keep);
  FixTags tags;
  int64_t lo = INT64_MIN;
  int64_t hi = INT64_MAX;
  for (int k = 0; k < c.n; ++k) {
    if (!keep[as_index(k)]) continue;
    const Slot& sl = slots_[as_index(c.slot[as_index(k)])];
    lo = std::max(lo, sl.first_us);
    hi = std::min(hi, sl.last_us);
    tags.tag[as_index(tags.n++)] = tag_idx[as_index(k)];
  }
  if (tags.n > 0) tags.t_pass_us = lo + (hi - lo) / 2;
  return tags;
}

// Lobes read together must be able to hold the wearer at once. Drops the tag with the most
// conflicts until none is left; on a tie all tied tags go (with two tags, we cannot tell which
// one is wrong, so neither is trusted).
void RfidCorrector::drop_conflicting_lobes(int64_t now_us, int n,
                                           const std::array<int, kMaxTagsPerFix>& tags,
                                           std::array<bool, kMaxTagsPerFix>& keep) {
  const double slack = cfg_.conflict_margin_m +
                       cfg_.max_speed_mps * static_cast<double>(cfg_.together_tol_us) * kUsToS;
  for (;;) {
    std::array<int, kMaxTagsPerFix> conflicts{};
    std::array<double, kMaxTagsPerFix> excess{};
    for (int i = 0; i < n; ++i) {
      if (!keep[as_index(i)]) continue;
      for (int j = i + 1; j < n; ++j) {
        if (!keep[as_index(j)]) continue;
        const Tag& a = map_tag(tags[as_index(i)]);
        const Tag& b = map_tag(tags[as_index(j)]);
        const double e =
            (a.lobe_centre - b.lobe_centre).norm() - (a.lobe_radius_m + b.lobe_radius_m + slack);
        if (e > 0.0) {
          ++conflicts[as_index(i)];
          ++conflicts[as_index(j)];
          excess[as_index(i)] = std::max(excess[as_index(i)], e);
          excess[as_index(j)] = std::max(excess[as_index(j)], e);
        }
      }
    }
    int worst = 0;
    for (int i = 0; i < n; ++i) worst = std::max(worst, conflicts[as_index(i)]);
    if (worst == 0) return;
    for (int i = 0; i < n; ++i) {
      if (conflicts[as_index(i)] != worst) continue;
      keep[as_index(i)] = false;
      ++stats_.rejected_conflict;
      ++tag_stats_[as_index(tags[as_index(i)])].rejected;
      note_reject(now_us, map_tag(tags[as_index(i)]).epc.unpacked(),
                  RejectReason::kConflictingLobes, excess[as_index(i)]);
    }
  }
}

// The estimate at the pass time, from the history (p, P keep the current one without history).
void RfidCorrector::estimate_at_pass(int64_t t_pass_us, Vec2& p, Mat2& P) {
  if (hist_count_ == 0) return;
  if (t_pass_us < hist_[hist_index(0)].t_us) ++stats_.history_misses;
  hist_at(t_pass_us, p, P);
}

// Strategy (docs/math.md section 5 numbering), chosen on the estimate at the pass time.
RfidCorrector::Fix RfidCorrector::compute_fix(const FixTags& tags, const Vec2& p_c,
                                              const Mat2& P_c) const {
  bool inside_any = false;
  for (int k = 0; k < tags.n; ++k) {
    const Tag& t = map_tag(tags.tag[as_index(k)]);
    if ((p_c - t.lobe_centre).norm() <= t.lobe_radius_m) inside_any = true;
  }
  Fix fix = tags.n == 1  ? single_tag_fix(map_tag(tags.tag[0]), inside_any, p_c, P_c)
            : inside_any ? fused_fix(tags, p_c, P_c)
                         : lobe_mean_fix(tags);
  // The wearer was in every lobe read.
  fix.extent_m = std::numeric_limits<double>::infinity();
  for (int k = 0; k < tags.n; ++k) {
    const Tag& t = map_tag(tags.tag[as_index(k)]);
    fix.extent_m = std::min(fix.extent_m, (t.lobe_centre - fix.tags_p).norm() + t.lobe_radius_m);
  }
  return fix;
}

// Strategies 1 (prediction outside the lobe) and 2 (inside it).
RfidCorrector::Fix RfidCorrector::single_tag_fix(const Tag& t, bool inside, const Vec2& p_c,
                                                 const Mat2& P_c) const {
  const double var = t.accuracy_m * t.accuracy_m;
  Fix fix;
  fix.p = p_c;
  fix.P = P_c;
  fix.tags_p = t.lobe_centre;
  fix.tags_cov = var * Mat2::Identity();
  if (inside) {
    fix.strategy = 2;
    if (P_c.trace() > 2.0 * var) fix.P = fix.tags_cov;
    return fix;
  }
  fix.strategy = 1;
  if (!cfg_.single_tag_fuse) {
    fix.p = t.lobe_centre;
    fix.P = fix.tags_cov;
    return fix;
  }
  // The design resets to the lobe centre (p := T, P := sigma^2 I): the limit of a Kalman update
  // with the lobe centre as measurement when the prediction is far less certain than the tag.
  // HIPS makes that update itself, so that an accurate dead reckoning is not thrown away for a
  // lobe-sized fix; then, since the tag WAS read, a result still outside the lobe is moved onto
  // its edge. With a large P this is the design's reset.
  const Mat2 K = P_c * (P_c + fix.tags_cov).inverse();
  const Mat2 IK = Mat2::Identity() - K;
  fix.p = p_c + K * (t.lobe_centre - p_c);
  fix.P = sym(IK * P_c * IK.transpose() + K * fix.tags_cov * K.transpose());
  const Vec2 off = fix.p - t.lobe_centre;
  if (off.norm() > t.lobe_radius_m) fix.p = t.lobe_centre + off * (t.lobe_radius_m / off.norm());
  return fix;
}

// Strategy 3 (several tags, prediction in none of their lobes). Equal weights w_i = 1/r:
// docs/math.md section 5's p := T-bar is the plain mean of the read lobe centres, and the spread
// about it is the matching sample covariance. Floor: eigenvalues raised to at least min
// sigma_i^2, so two tags in a line do not claim certainty across it.
RfidCorrector::Fix RfidCorrector::lobe_mean_fix(const FixTags& tags) const {
  double min_var = std::numeric_limits<double>::infinity();
  Vec2 mean_T = Vec2::Zero();
  for (int k = 0; k < tags.n; ++k) {
    const Tag& t = map_tag(tags.tag[as_index(k)]);
    min_var = std::min(min_var, t.accuracy_m * t.accuracy_m);
    mean_T += t.lobe_centre;
  }
  mean_T /= static_cast<double>(tags.n);
  Mat2 spread = Mat2::Zero();
  for (int k = 0; k < tags.n; ++k) {
    const Vec2 d = map_tag(tags.tag[as_index(k)]).lobe_centre - mean_T;
    spread += d * d.transpose();
  }
  spread /= static_cast<double>(tags.n);
  Fix fix;
  fix.strategy = 3;
  fix.p = mean_T;
  fix.P = eig_floor(spread, min_var);
  fix.tags_p = fix.p;
  fix.tags_cov = fix.P;
  return fix;
}

// Strategy 4 (several tags, prediction inside a lobe): Kalman update with z = [T_1..T_r],
// H = [I;..;I], R = blockdiag(sigma_i^2 I). With H made of identities the stacked update equals
// one update with the inverse-variance mean of the T_i, z' = sum(T_i/sigma_i^2) /
// sum(1/sigma_i^2), R' = I / sum(1/sigma_i^2): the same result in fixed 2x2 sizes whatever r
// is, and no inverse of P (which may be singular).
RfidCorrector::Fix RfidCorrector::fused_fix(const FixTags& tags, const Vec2& p_c,
                                            const Mat2& P_c) const {
  double info = 0.0;           // sum of 1/sigma_i^2
  Vec2 info_T = Vec2::Zero();  // sum of T_i/sigma_i^2
  for (int k = 0; k < tags.n; ++k) {
    const Tag& t = map_tag(tags.tag[as_index(k)]);
    const double var = t.accuracy_m * t.accuracy_m;
    info += 1.0 / var;
    info_T += t.lobe_centre / var;
  }
  Fix fix;
  fix.strategy = 4;
  fix.tags_p = info_T / info;
  fix.tags_cov = (1.0 / info) * Mat2::Identity();
  const Mat2 K = P_c * (P_c + fix.tags_cov).inverse();
  const Mat2 IK = Mat2::Identity() - K;
  fix.p = p_c + K * (fix.tags_p - p_c);
  fix.P = sym(IK * P_c * IK.transpose() + K * fix.tags_cov * K.transpose());  // Joseph form
  return fix;
}

// The mean heading error between the previous fix and this one, if the walk between them was
// long and straight enough and the history covers it.
RfidCorrector::HeadingMeasure RfidCorrector::measure_heading(int64_t t_pass_us, const Vec2& p_c,
                                                             const Mat2& P_c, const Fix& fix) {
  HeadingMeasure h;
  if (!anchor_.valid) return h;
  Vec2 p_a;
  Mat2 P_a;
  const bool covered = hist_count_ > 0 && anchor_.t_us >= hist_[hist_index(0)].t_us &&
                       t_pass_us > anchor_.t_us && hist_at(anchor_.t_us, p_a, P_a);
  if (covered) {
    const Vec2 d_dr = p_c - p_a;
    const Vec2 d_t = fix.tags_p - anchor_.tags_p;
    h.baseline_m = d_t.norm();
    const double l_dr = d_dr.norm();
    const double path = hist_path_length(anchor_.t_us, t_pass_us);
    const bool straight = path > 0.0 && l_dr / path >= cfg_.heading_min_straightness;
    if (h.baseline_m >= cfg_.heading_min_baseline_m && l_dr >= cfg_.heading_min_baseline_m &&
        straight) {
      h.delta_rad = std::atan2(cross2(d_dr, d_t), d_dr.dot(d_t));
      // Across-track errors of both tag positions, and of the dead reckoning (its covariance
      // growth between the fixes), turn into angle over the baseline.
      const Vec2 n_t = perp(d_t / h.baseline_m);
      const Vec2 n_d = perp(d_dr / l_dr);
      const Mat2 growth = eig_floor(P_c - anchor_.cov_after_fix, 0.0);
      h.var_rad2 =
          n_t.dot((anchor_.tags_cov + fix.tags_cov) * n_t) / (h.baseline_m * h.baseline_m) +
          n_d.dot(growth * n_d) / (l_dr * l_dr);
      h.ok = std::abs(h.delta_rad) <= cfg_.heading_max_abs_rad;
    }
  }
  if (!h.ok) ++stats_.heading_skipped;
  return h;
}

// Applies the fix: the same shift to the current estimate and the whole history; covariance =
// the fix's plus the dead-reckoning growth since the pass time.
void RfidCorrector::shift_track(int64_t t_pass_us, const Vec2& p_c, const Mat2& P_c, const Fix& fix,
                                PositionState& s) {
  const Vec2 shift = fix.p - p_c;
  const bool P_changed = !(fix.P == P_c);
  s.p += shift;
  if (P_changed) s.P = sym(fix.P + eig_floor(s.P - P_c, 0.0));
  for (std::size_t i = 0; i < hist_count_; ++i) {
    HistEntry& e = hist_[hist_index(i)];
    e.p += shift;
    if (P_changed && e.t_us >= t_pass_us) e.P = sym(fix.P + eig_floor(e.P - P_c, 0.0));
  }
}

void RfidCorrector::count_fix(const FixTags& tags, int strategy, bool heading_ok) {
  ++stats_.fixes;
  ++stats_.per_strategy[as_index(strategy)];
  for (int k = 0; k < tags.n; ++k) ++tag_stats_[as_index(tags.tag[as_index(k)])].fixes;
  if (heading_ok) ++stats_.heading_fixes;
}

void RfidCorrector::report_heading(int64_t now_us, int64_t t_prev_fix, int64_t t_pass_us,
                                   const Fix& fix, const HeadingMeasure& m, RfidOutput& out) const {
  HeadingFix& h = out.heading;
  if (!out.has_heading) {
    h = HeadingFix{};
    h.t_from_us = t_prev_fix;
    h.delta_rad = m.delta_rad;
    h.var_rad2 = m.var_rad2;
  } else {
    // Several fixes in one call measure the same error on the same, not yet rotated, track:
    // combine them by inverse variance (treated as independent, though they share a tag).
    const double w1 = 1.0 / h.var_rad2;
    const double w2 = 1.0 / m.var_rad2;
    h.delta_rad = (w1 * h.delta_rad + w2 * m.delta_rad) / (w1 + w2);
    h.var_rad2 = 1.0 / (w1 + w2);
  }
  h.t_us = now_us;
  h.t_to_us = t_pass_us;
  h.baseline_m = m.baseline_m;
  h.pivot = fix.p;
  out.has_heading = true;
}

void RfidCorrector::report_correction(int64_t now_us, const FixTags& tags, const Fix& fix,
                                      const Vec2& before, const Vec2& p_c, const PositionState& s,
                                      bool heading_ok, RfidOutput& out) {
  if (out.n_events >= RfidOutput::kMaxEvents) {
    ++stats_.events_dropped;
    return;
  }
  CorrectionEvent& ev = out.events[as_index(out.n_events++)];
  ev.t_us = now_us;
  ev.t_pass_us = tags.t_pass_us;
  ev.strategy = fix.strategy;
  ev.n_tags = tags.n;
  ev.tags = tags.tag;
  ev.before = before;
  ev.after = s.p;
  ev.pass_before = p_c;
  ev.pass_after = fix.p;
  ev.P_after = s.P;
  ev.heading_fix = heading_ok;
}

}  // namespace hips::rfid
