#include "firmware/rfid/rfid_corrector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hips::rfid {

namespace {

constexpr double kUsToS = 1e-6;

// Index conversion for the fixed arrays (indices are small non-negative ints).
constexpr std::size_t ix(int i) { return static_cast<std::size_t>(i); }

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
  if (lo >= floor) return s;  // nothing to raise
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
    case RejectReason::kUnknownEpc:
      return "unknown-epc";
    case RejectReason::kOutOfOrder:
      return "out-of-order";
    case RejectReason::kTooFarFromFix:
      return "too-far-from-last-fix";
    case RejectReason::kConflictingLobes:
      return "conflicting-lobes";
    case RejectReason::kNoSlot:
      return "no-slot";
  }
  return "?";
}

RfidCorrector::RfidCorrector(const TagMap& map, const RfidConfig& cfg)
    : map_(map), cfg_(cfg), hist_(cfg.history_size < 2 ? 2 : cfg.history_size),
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
  anchor_.F = p;
  anchor_.C = sigma_m * sigma_m * Mat2::Identity();
  anchor_.sigma_m = sigma_m;
  anchor_.extent_m = 0.0;
  anchor_.P_dr = anchor_.C;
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
  RejectRecord& r = rejects_[ix(reject_head_)];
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
  return rejects_[ix((oldest + i) % kMaxRejects)];
}

void RfidCorrector::note_unknown(const Epc& epc) {
  for (int i = 0; i < n_unknown_; ++i) {
    if (unknown_[ix(i)].epc == epc) {
      ++unknown_[ix(i)].count;
      return;
    }
  }
  if (n_unknown_ < kMaxUnknown) {
    unknown_[ix(n_unknown_)] = UnknownEpcCount{epc, 1};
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
  const std::size_t ui = ix(idx);
  const Tag& tag = map_.tag(ui);
  ++tag_stats_[ui].reads;

  if (anchor_.valid) {
    // Speed bound from the last fix: the wearer was within extent of F at the fix, has walked
    // at most v*dt since, and is within the lobe radius of this tag's lobe centre now. Both
    // accuracies widen it for map errors. Being far from the dead-reckoned estimate is NOT a
    // reason: that is the drift a fix removes.
    const double dt = static_cast<double>(std::max<int64_t>(0, r.t_us - anchor_.t_us)) * kUsToS;
    const double bound = cfg_.max_speed_mps * dt + tag.accuracy_m + anchor_.sigma_m +
                         tag.lobe_radius_m + anchor_.extent_m;
    const double dist = (tag.lobe_centre - anchor_.F).norm();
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

int RfidCorrector::advance(int64_t t_us, PositionState& s, RfidOutput* out) {
  if (t_us < now_us_) t_us = now_us_;  // time never runs back for the pass logic
  now_us_ = t_us;
  if (n_used_ == 0) return 0;  // no pass (most samples)

  // 1. End the passes that are due. Only an ended pass can make a fix: without one (most
  //    samples) there is nothing to group.
  bool any_ended = false;
  for (Slot& sl : slots_) {
    if (!sl.used) continue;
    if (sl.open &&
        (t_us - sl.last_us > cfg_.pass_gap_us || t_us - sl.first_us >= cfg_.max_pass_us)) {
      sl.open = false;
      ++stats_.passes;
      ++tag_stats_[ix(sl.tag)].passes;
    }
    any_ended = any_ended || !sl.open;
  }
  if (!any_ended) return 0;

  // 2. Group overlapping passes (union-find over at most kMaxSlots). An open pass may still
  //    grow at its end, so it overlaps every pass that ended after it began.
  std::array<int, kMaxSlots> parent{};
  for (int i = 0; i < kMaxSlots; ++i) parent[ix(i)] = i;
  auto find = [&parent](int i) {
    while (parent[ix(i)] != i) i = parent[ix(i)];
    return i;
  };
  const int64_t tol = cfg_.together_tol_us;
  auto overlaps = [tol](const Slot& a, const Slot& b) {
    const int64_t a_last = a.open ? INT64_MAX / 2 : a.last_us;
    const int64_t b_last = b.open ? INT64_MAX / 2 : b.last_us;
    return a.first_us <= b_last + tol && b.first_us <= a_last + tol;
  };
  for (int i = 0; i < kMaxSlots; ++i) {
    const Slot& a = slots_[ix(i)];
    if (!a.used) continue;
    for (int j = i + 1; j < kMaxSlots; ++j) {
      const Slot& b = slots_[ix(j)];
      if (b.used && overlaps(a, b)) parent[ix(find(j))] = find(i);
    }
  }
  std::array<bool, kMaxSlots> root_busy{};
  bool any_ready = false;
  for (int i = 0; i < kMaxSlots; ++i) {
    const Slot& a = slots_[ix(i)];
    if (a.used && a.open) root_busy[ix(find(i))] = true;
  }
  std::array<int, kMaxSlots> ready{};
  int n_ready = 0;
  for (int i = 0; i < kMaxSlots; ++i) {
    const Slot& a = slots_[ix(i)];
    // A group whose passes keep chaining (a dense deployment with some tag always in range)
    // would never close: an ended pass waits at most max_pass for the rest of its group.
    const bool stale = !a.open && t_us - a.last_us > cfg_.max_pass_us;
    if (a.used && !a.open && (!root_busy[ix(find(i))] || stale)) {
      ready[ix(n_ready++)] = i;
      any_ready = true;
    }
  }
  if (!any_ready) return 0;

  // 3. Inside each ready group, passes sharing a common instant form one fix; sort by pass
  //    midpoint and grow clusters greedily while the common interval stays non-empty.
  auto mid = [this](int i) {
    const Slot& a = slots_[ix(i)];
    return a.first_us + (a.last_us - a.first_us) / 2;
  };
  std::sort(ready.begin(), ready.begin() + n_ready, [&](int a, int b) {
    const int64_t ma = mid(a);
    const int64_t mb = mid(b);
    return ma != mb ? ma < mb : a < b;
  });
  std::array<Cluster, kMaxSlots> clusters{};
  int n_clusters = 0;
  std::array<bool, kMaxSlots> done{};
  // Clusters never mix groups: each group is walked separately, in midpoint order.
  for (int k = 0; k < n_ready; ++k) {
    const int first = ready[ix(k)];
    if (done[ix(first)]) continue;
    const int root = find(first);
    Cluster* cur = nullptr;
    for (int m = k; m < n_ready; ++m) {
      const int i = ready[ix(m)];
      if (done[ix(i)] || find(i) != root) continue;
      const Slot& a = slots_[ix(i)];
      const bool joins = cur != nullptr && cur->n < kMaxTagsPerFix &&
                         a.first_us <= cur->hi_us + tol && a.last_us >= cur->lo_us - tol;
      if (joins) {
        cur->slot[ix(cur->n++)] = i;
        cur->lo_us = std::max(cur->lo_us, a.first_us);
        cur->hi_us = std::min(cur->hi_us, a.last_us);
      } else {
        cur = &clusters[ix(n_clusters++)];
        cur->n = 1;
        cur->slot[0] = i;
        cur->lo_us = a.first_us;
        cur->hi_us = a.last_us;
      }
      done[ix(i)] = true;
    }
  }
  for (int c = 0; c < n_clusters; ++c) {
    Cluster& cl = clusters[ix(c)];
    // With the tolerance the "common" interval may be inverted; its midpoint is still the
    // instant between the passes.
    cl.t_pass_us = cl.lo_us + (cl.hi_us - cl.lo_us) / 2;
  }
  std::sort(clusters.begin(), clusters.begin() + n_clusters,
            [](const Cluster& a, const Cluster& b) { return a.t_pass_us < b.t_pass_us; });

  const uint64_t before = stats_.fixes;
  for (int c = 0; c < n_clusters; ++c) {
    apply_cluster(t_us, clusters[ix(c)], s, out);
  }
  for (int k = 0; k < n_ready; ++k) slots_[ix(ready[ix(k)])] = Slot{};
  n_used_ -= n_ready;
  return static_cast<int>(stats_.fixes - before);
}

void RfidCorrector::apply_cluster(int64_t now_us, Cluster& c, PositionState& s,
                                  RfidOutput* out) {
  // Tags of the cluster.
  std::array<int, kMaxTagsPerFix> tag_idx{};
  std::array<bool, kMaxTagsPerFix> keep{};
  int n = c.n;
  for (int k = 0; k < n; ++k) {
    const Slot& sl = slots_[ix(c.slot[ix(k)])];
    tag_idx[ix(k)] = sl.tag;
    // A lone read is as likely a reflection as a pass (and, if real, was at the lobe's edge):
    // too little to move the estimate on.
    keep[ix(k)] = sl.n >= cfg_.min_reads_per_pass;
    if (!keep[ix(k)]) ++stats_.short_passes;
  }
  auto tag_of = [&](int k) -> const Tag& {
    return map_.tag(ix(tag_idx[ix(k)]));
  };

  // Lobes read together must be able to hold the wearer at once. Drop the tag with the most
  // conflicts until none is left; on a tie all tied tags go (with two tags, we cannot tell
  // which one is wrong, so neither is trusted).
  const double slack = cfg_.conflict_margin_m +
                       cfg_.max_speed_mps * static_cast<double>(cfg_.together_tol_us) * kUsToS;
  for (;;) {
    std::array<int, kMaxTagsPerFix> conflicts{};
    std::array<double, kMaxTagsPerFix> excess{};
    int worst = 0;
    for (int i = 0; i < n; ++i) {
      if (!keep[ix(i)]) continue;
      for (int j = i + 1; j < n; ++j) {
        if (!keep[ix(j)]) continue;
        const Tag& a = tag_of(i);
        const Tag& b = tag_of(j);
        const double e = (a.lobe_centre - b.lobe_centre).norm() -
                         (a.lobe_radius_m + b.lobe_radius_m + slack);
        if (e > 0.0) {
          ++conflicts[ix(i)];
          ++conflicts[ix(j)];
          excess[ix(i)] = std::max(excess[ix(i)], e);
          excess[ix(j)] = std::max(excess[ix(j)], e);
        }
      }
    }
    for (int i = 0; i < n; ++i) worst = std::max(worst, conflicts[ix(i)]);
    if (worst == 0) break;
    for (int i = 0; i < n; ++i) {
      if (conflicts[ix(i)] == worst) {
        keep[ix(i)] = false;
        ++stats_.rejected_conflict;
        ++tag_stats_[ix(tag_idx[ix(i)])].rejected;
        note_reject(now_us, tag_of(i).epc.unpacked(), RejectReason::kConflictingLobes,
                    excess[ix(i)]);
      }
    }
  }
  // Compact the kept tags and recompute the common interval and pass time.
  int m = 0;
  int64_t lo = INT64_MIN;
  int64_t hi = INT64_MAX;
  for (int k = 0; k < n; ++k) {
    if (!keep[ix(k)]) continue;
    const Slot& sl = slots_[ix(c.slot[ix(k)])];
    lo = std::max(lo, sl.first_us);
    hi = std::min(hi, sl.last_us);
    tag_idx[ix(m++)] = tag_idx[ix(k)];
  }
  n = m;
  if (n == 0) return;
  const int64_t t_pass = lo + (hi - lo) / 2;

  // The estimate at the pass time.
  Vec2 p_c = s.p;
  Mat2 P_c = sym(s.P);
  if (hist_count_ > 0) {
    if (t_pass < hist_[hist_index(0)].t_us) ++stats_.history_misses;
    hist_at(t_pass, p_c, P_c);
  }

  // Strategy (docs/math.md section 5 numbering), on the estimate at the pass time.
  bool inside_any = false;
  double min_var = std::numeric_limits<double>::infinity();
  double info = 0.0;         // sum of 1/sigma_i^2
  Vec2 info_T = Vec2::Zero();  // sum of T_i/sigma_i^2
  Vec2 mean_T = Vec2::Zero();
  for (int k = 0; k < n; ++k) {
    const Tag& t = tag_of(k);
    if ((p_c - t.lobe_centre).norm() <= t.lobe_radius_m) inside_any = true;
    const double var = t.accuracy_m * t.accuracy_m;
    min_var = std::min(min_var, var);
    info += 1.0 / var;
    info_T += t.lobe_centre / var;
    mean_T += t.lobe_centre;
  }
  mean_T /= static_cast<double>(n);

  int strategy = 0;
  Vec2 p_new = p_c;
  Mat2 P_new = P_c;
  Vec2 F = Vec2::Zero();  // what the tags alone vouch for
  Mat2 C = Mat2::Zero();
  if (n == 1) {
    const Tag& t = tag_of(0);
    const double var = t.accuracy_m * t.accuracy_m;
    F = t.lobe_centre;
    C = var * Mat2::Identity();
    if (!inside_any) {
      strategy = 1;
      if (!cfg_.single_tag_fuse) {
        p_new = t.lobe_centre;
        P_new = C;
      } else {
      // The seed resets to the lobe centre (p := T, P := sigma^2 I): the limit of a Kalman
      // update with the lobe centre as measurement when the prediction is far less certain
      // than the tag. HIPS makes that update itself, so that an accurate dead reckoning is not
      // thrown away for a lobe-sized fix; then, since the tag WAS read, a result still outside
      // the lobe is moved onto its edge. With a large P this is the design's reset.
      const Mat2 K = P_c * (P_c + C).inverse();
      const Mat2 IK = Mat2::Identity() - K;
      p_new = p_c + K * (t.lobe_centre - p_c);
      P_new = sym(IK * P_c * IK.transpose() + K * C * K.transpose());
      const Vec2 off = p_new - t.lobe_centre;
      if (off.norm() > t.lobe_radius_m) p_new = t.lobe_centre + off * (t.lobe_radius_m / off.norm());
      }
    } else {
      strategy = 2;
      if (P_c.trace() > 2.0 * var) P_new = C;
    }
  } else if (!inside_any) {
    strategy = 3;
    // Equal weights w_i = 1/r: docs/math.md section 5's p := T-bar is the plain mean of the read
    // lobe centres, and the spread about it is the matching sample covariance. Floor: eigenvalues
    // raised to at least min sigma_i^2, so two tags in a line do not claim certainty across it.
    Mat2 spread = Mat2::Zero();
    for (int k = 0; k < n; ++k) {
      const Vec2 d = tag_of(k).lobe_centre - mean_T;
      spread += d * d.transpose();
    }
    spread /= static_cast<double>(n);
    p_new = mean_T;
    P_new = eig_floor(spread, min_var);
    F = p_new;
    C = P_new;
  } else {
    strategy = 4;
    // Kalman update with z = [T_1..T_r], H = [I;..;I], R = blockdiag(sigma_i^2 I). With H made
    // of identities the stacked update equals one update with the inverse-variance mean of the
    // T_i, z' = sum(T_i/sigma_i^2) / sum(1/sigma_i^2), R' = I / sum(1/sigma_i^2): the same
    // result in fixed 2x2 sizes whatever r is, and no inverse of P (which may be singular).
    F = info_T / info;
    C = (1.0 / info) * Mat2::Identity();
    const Mat2 K = P_c * (P_c + C).inverse();
    const Mat2 IK = Mat2::Identity() - K;
    p_new = p_c + K * (F - p_c);
    P_new = sym(IK * P_c * IK.transpose() + K * C * K.transpose());  // Joseph form
  }
  double extent = std::numeric_limits<double>::infinity();  // the wearer was in every lobe read
  for (int k = 0; k < n; ++k) {
    const Tag& t = tag_of(k);
    extent = std::min(extent, (t.lobe_centre - F).norm() + t.lobe_radius_m);
  }

  // Heading from the previous fix A to this one B, measured before the shift (shifts are rigid,
  // so the dead-reckoned displacement is the same either way).
  bool heading_ok = false;
  double delta = 0.0;
  double hvar = 0.0;
  double baseline = 0.0;
  if (anchor_.valid) {
    Vec2 p_a;
    Mat2 P_a;
    const bool covered = hist_count_ > 0 && anchor_.t_us >= hist_[hist_index(0)].t_us &&
                         t_pass > anchor_.t_us && hist_at(anchor_.t_us, p_a, P_a);
    if (covered) {
      const Vec2 d_dr = p_c - p_a;
      const Vec2 d_t = F - anchor_.F;
      baseline = d_t.norm();
      const double l_dr = d_dr.norm();
      const double path = hist_path_length(anchor_.t_us, t_pass);
      const bool straight = path > 0.0 && l_dr / path >= cfg_.heading_min_straightness;
      if (baseline >= cfg_.heading_min_baseline_m && l_dr >= cfg_.heading_min_baseline_m &&
          straight) {
        delta = std::atan2(cross2(d_dr, d_t), d_dr.dot(d_t));
        // Across-track errors of both tag positions, and of the dead reckoning (its covariance
        // growth between the fixes), turn into angle over the baseline.
        const Vec2 n_t = perp(d_t / baseline);
        const Vec2 n_d = perp(d_dr / l_dr);
        const Mat2 growth = eig_floor(P_c - anchor_.P_dr, 0.0);
        hvar = n_t.dot((anchor_.C + C) * n_t) / (baseline * baseline) +
               n_d.dot(growth * n_d) / (l_dr * l_dr);
        heading_ok = std::abs(delta) <= cfg_.heading_max_abs_rad;
      }
    }
    if (!heading_ok) ++stats_.heading_skipped;
  }

  // Apply: same shift to the current estimate and the whole history; covariance = the fix's
  // plus the dead-reckoning growth since the pass time.
  const Vec2 shift = p_new - p_c;
  const bool P_changed = !(P_new == P_c);
  const Vec2 before = s.p;
  s.p += shift;
  if (P_changed) s.P = sym(P_new + eig_floor(s.P - P_c, 0.0));
  for (std::size_t i = 0; i < hist_count_; ++i) {
    HistEntry& e = hist_[hist_index(i)];
    e.p += shift;
    if (P_changed && e.t_us >= t_pass) e.P = sym(P_new + eig_floor(e.P - P_c, 0.0));
  }
  const int64_t t_prev_fix = anchor_.t_us;
  anchor_.valid = true;
  anchor_.t_us = t_pass;
  anchor_.F = F;
  anchor_.C = C;
  anchor_.sigma_m = std::sqrt(0.5 * C.trace());
  anchor_.extent_m = extent;
  anchor_.P_dr = P_new;

  ++stats_.fixes;
  ++stats_.per_strategy[ix(strategy)];
  for (int k = 0; k < n; ++k) ++tag_stats_[ix(tag_idx[ix(k)])].fixes;
  if (heading_ok) ++stats_.heading_fixes;

  if (out == nullptr) return;
  if (heading_ok) {
    HeadingFix& h = out->heading;
    if (!out->has_heading) {
      h = HeadingFix{};
      h.t_from_us = t_prev_fix;
      h.delta_rad = delta;
      h.var_rad2 = hvar;
    } else {
      // Several fixes in one call measure the same error on the same, not yet rotated, track:
      // combine them by inverse variance (treated as independent, though they share a tag).
      const double w1 = 1.0 / h.var_rad2;
      const double w2 = 1.0 / hvar;
      h.delta_rad = (w1 * h.delta_rad + w2 * delta) / (w1 + w2);
      h.var_rad2 = 1.0 / (w1 + w2);
    }
    h.t_us = now_us;
    h.t_to_us = t_pass;
    h.baseline_m = baseline;
    h.pivot = p_new;
    out->has_heading = true;
  }
  if (out->n_events >= RfidOutput::kMaxEvents) {
    ++stats_.events_dropped;
    return;
  }
  CorrectionEvent& ev = out->events[ix(out->n_events++)];
  ev.t_us = now_us;
  ev.t_pass_us = t_pass;
  ev.strategy = strategy;
  ev.n_tags = n;
  ev.tags = tag_idx;
  ev.before = before;
  ev.after = s.p;
  ev.pass_before = p_c;
  ev.pass_after = p_new;
  ev.P_after = s.P;
  ev.heading_fix = heading_ok;
}

}  // namespace hips::rfid
