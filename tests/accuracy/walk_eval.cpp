#include "tests/accuracy/walk_eval.hpp"

#include "firmware/cli/replay_session.hpp"
#include "tests/support/scratch.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>

namespace hips::test {
namespace {

class Collect final : public app::TrackSink {
 public:
  void on_row(const app::TrackRow& r) override { rows.push_back(r); }
  std::vector<app::TrackRow> rows;
};

/// The track's last row at or before t_us (nullptr before its first).
const app::TrackRow* row_at(const std::vector<app::TrackRow>& rows, int64_t t_us) {
  const app::TrackRow* last = nullptr;
  for (const auto& r : rows) {
    if (r.t_us > t_us) break;
    last = &r;
  }
  return last;
}

/// The direction walked between consecutive checkpoints more than 5 m apart: the track's against
/// the truth's, RMS and worst over the legs (deg).
void score_legs(const std::vector<sim::Checkpoint>& cps, const std::vector<app::TrackRow>& rows,
                WalkScore* out) {
  double sum_sq = 0.0;
  int n = 0;
  for (std::size_t i = 1; i < cps.size(); ++i) {
    const double tx = cps[i].x - cps[i - 1].x, ty = cps[i].y - cps[i - 1].y;
    const app::TrackRow *a = row_at(rows, cps[i - 1].t_us), *b = row_at(rows, cps[i].t_us);
    if (std::hypot(tx, ty) <= 5.0 || !a || !b) continue;
    const double ex = b->x - a->x, ey = b->y - a->y;
    const double d = std::atan2(ex * ty - ey * tx, ex * tx + ey * ty) * kRadToDeg;
    sum_sq += d * d;
    out->leg_heading_worst_deg = std::max(out->leg_heading_worst_deg, std::abs(d));
    ++n;
  }
  if (n > 0) out->leg_heading_rms_deg = std::sqrt(sum_sq / n);
}

}  // namespace

bool score_walk(const WalkRun& run, const std::string& tag, WalkScore* out, std::string* err) {
  const std::string dir = scratch_dir("acc_" + tag);
  const std::string cal_dir = dir + "/cal";
  ::mkdir(cal_dir.c_str(), 0755);
  sim::WalkResult walk, cal;
  if (!sim::write_walk(run.opt, dir, &walk, err)) return false;
  // The step-length calibration walk: the same walker (same seed) on a straight 30 m at the
  // speed of the walk.
  sim::ScenarioOptions copt = run.opt;
  copt.scenario = sim::Scenario::kStraight30m;
  copt.tags = sim::TagSet::kNone;
  copt.start_walking = false;
  copt.speed_mps = walk.speed_mps;
  if (!sim::write_walk(copt, cal_dir, &cal, err)) return false;

  cli::ReplayOptions co;
  co.recording = cal_dir + "/recording.csv";
  co.step_k = 1.0;
  co.diag = nullptr;
  cli::ReplayResult cr;
  if (cli::run_replay(co, nullptr, &cr, err) != cli::kExitOk) return false;
  if (cr.weinberg_sum <= 0.0) {
    *err = "calibration walk: no steps";
    return false;
  }
  out->k = cal.path_length_m / cr.weinberg_sum;

  cli::ReplayOptions o;
  o.recording = dir + "/recording.csv";
  o.start_p = Vec2(walk.start_x, walk.start_y);
  if (run.give_heading) o.start_heading_deg = walk.start_heading_deg + run.heading_offset_deg;
  o.step_k = out->k * run.k_scale;
  o.no_mag = run.no_mag;
  if (run.use_tags) o.tags_path = dir + "/tags.csv";
  o.diag = nullptr;
  Collect rows;
  cli::ReplayResult rr;
  if (cli::run_replay(o, &rows, &rr, err) != cli::kExitOk) return false;

  out->path_m = walk.path_length_m;
  out->true_steps = walk.true_steps;
  out->steps = rr.nav.steps;
  out->corrections = rr.corrections;
  out->mount_estimated = rr.nav.mount_estimated;
  out->mount_summary_deg = rr.nav.mount_yaw_deg;
  if (!rows.rows.empty()) {
    out->mount_first_row_deg = rows.rows.front().mount_deg;
    out->mount_last_row_deg = rows.rows.back().mount_deg;
  }
  double sum = 0.0, mx = 0.0;
  int n = 0;
  for (const auto& cp : walk.checkpoints) {
    const app::TrackRow* last = row_at(rows.rows, cp.t_us);
    if (!last) continue;
    const double e = std::hypot(last->x - cp.x, last->y - cp.y);
    sum += e;
    mx = std::max(mx, e);
    ++n;
  }
  if (n == 0) {
    *err = "no checkpoint scored";
    return false;
  }
  out->checkpoints = n;
  out->mean_err_m = sum / n;
  out->max_err_m = mx;
  score_legs(walk.checkpoints, rows.rows, out);
  return true;
}

}  // namespace hips::test
