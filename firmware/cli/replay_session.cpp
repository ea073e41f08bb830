#include "firmware/cli/replay_session.hpp"

#include <cstdio>
#include <sstream>

#include "base/checked_int.hpp"
#include "base/parse.hpp"
#include "base/ranges.hpp"
#include "base/text_writer.hpp"
#include "firmware/app/nav_setup.hpp"
#include "firmware/device/device_config.hpp"
#include "firmware/exports/ulog_writer.hpp"
#include "firmware/version.hpp"

namespace hips::cli {
namespace {

/// A number of the recording's metadata (docs/formats.md section 1) that must lie in `range`:
/// absent is fine (false, no error); present but not a number or outside the range is an error
/// naming the key.
bool meta_in_range(const hal::RecordingReader& r, const std::string& rec, const char* key,
                   const base::Range& range, double& out, std::string* err) {
  const std::string* v = r.meta(key);
  if (!v) return false;
  double num = 0.0;
  if (!base::parse_double(*v, num)) {
    *err = rec + ": metadata '# " + key + "': " + base::quote(*v) + " is not a number";
    return false;
  }
  if (const std::string why = base::range_error(range, num); !why.empty()) {
    *err = rec + ": metadata '# " + key + "': " + why;
    return false;
  }
  out = num;
  return true;
}

/// The start a resumed unit wrote (`# start: X,Y[,HEADING_DEG]`, `# start-sigma-m`), checked.
bool resumed_start(const hal::RecordingReader& r, const std::string& rec, app::StartPose& start,
                   std::string* err) {
  std::vector<double> xyh;
  double sigma = 0.0;
  const std::string& text = *r.meta("start");
  if (!base::parse_number_list(text, xyh) || (xyh.size() != 2 && xyh.size() != 3)) {
    *err = rec + ": metadata '# start': " + base::quote(text) + ": expected X,Y[,HEADING_DEG]";
    return false;
  }
  std::string why = base::range_error(base::ranges::kPositionXY, xyh[0]);
  if (why.empty()) why = base::range_error(base::ranges::kPositionXY, xyh[1]);
  if (why.empty() && xyh.size() == 3) why = base::range_error(base::ranges::kHeadingDeg, xyh[2]);
  if (!why.empty()) {
    *err = rec + ": metadata '# start': " + why;
    return false;
  }
  if (!meta_in_range(r, rec, "start-sigma-m", base::ranges::kSigma, sigma, err)) {
    if (err->empty())
      *err = rec + ": metadata '# start-sigma-m': missing (a resumed start needs one)";
    return false;
  }
  start.p = Vec2(xyh[0], xyh[1]);
  if (xyh.size() == 3) start.heading_rad = xyh[2] * kDegToRad;
  start.sigma_m = sigma;
  return true;
}

/// What the recording adds to the configuration: the command line, then its metadata. False
/// with *err naming the metadata key at a bad value.
bool replay_overrides(const ReplayOptions& o, const hal::RecordingReader& reader,
                      app::NavOverrides& ov, std::string* err) {
  ov.step_k_cli = o.step_k;
  ov.attitude = o.attitude;
  ov.no_mag = o.no_mag;
  double v = 0.0;
  if (meta_in_range(reader, o.recording, "step-k", base::ranges::kStepK, v, err))
    ov.step_k_meta = v;
  if (!err->empty()) return false;
  if (meta_in_range(reader, o.recording, "declination-deg", base::ranges::kDeclinationDeg, v, err))
    ov.declination_meta = v;
  if (!err->empty()) return false;
  std::vector<double> rpy;
  if (const std::string* m = reader.meta("mount-rpy-deg");
      m && base::parse_number_list(*m, rpy) && rpy.size() == 3)
    ov.mount_meta = app::mount_from_rpy_deg(rpy[0], rpy[1], rpy[2]);
  return true;
}

/// The pipeline of a replay (app::build_pipeline, as `hips run` builds it) and where it starts.
bool assemble_replay(const ReplayOptions& o, const hal::RecordingReader& reader, app::Pipeline& p,
                     std::string* err) {
  app::Config cfg;
  if (!o.config_path.empty() && !device::load_replay_config(o.config_path, cfg, err)) return false;
  app::PipelineRequest req;
  req.calibration_path = o.calibration_path;
  req.tags_path = o.tags_path;
  req.warnings = o.diag;
  if (!replay_overrides(o, reader, req.overrides, err) || !app::build_pipeline(cfg, req, p, err))
    return false;
  if (o.start_p) {
    app::StartPose start;
    start.p = *o.start_p;
    if (o.start_heading_deg) start.heading_rad = *o.start_heading_deg * kDegToRad;
    p.start_at(start, 1.0);
  } else if (reader.meta("start") && reader.meta("resumed-from")) {
    // A unit that resumed after a restart wrote where it started, and how uncertain that was
    // (docs/device.md): the replay starts there too, so it reproduces the unit's track. (Other
    // recordings may carry a `start` too, the simulator's truth: that one is not the unit's.)
    app::StartPose start;
    if (!resumed_start(reader, o.recording, start, err)) return false;
    p.start_at(start, start.sigma_m);
  }
  return true;
}

/// The estimator's states as PX4 ULog rows (--ulog-out), one per IMU sample.
class UlogRecorder {
 public:
  bool open(const ReplayOptions& o, const hal::RecordingReader& reader, double step_k,
            std::string* err) {
    exports::UlogOptions uo;
    uo.ver_sw = hips::kVersion;
    uo.info.emplace_back("recording", o.recording);
    uo.params.emplace_back("step_k", static_cast<float>(step_k));
    std::string uerr;
    if (!ulog_.open(o.ulog_path,
                    static_cast<uint64_t>(std::max<int64_t>(0, reader.stats().first_t_us)), uo,
                    uerr)) {
      *err = o.ulog_path + ": " + uerr;
      return false;
    }
    return true;
  }
  bool write(const app::Navigator& nav) {
    exports::EstimatorStateRow row;
    const Quat q = nav.q_ws();
    const auto& att = nav.attitude();
    const auto& d = att.diagnostics();
    const auto& st = nav.stats();
    row.t_us = static_cast<uint64_t>(std::max<int64_t>(0, st.last_t_us));
    row.q[0] = static_cast<float>(q.w());
    row.q[1] = static_cast<float>(q.x());
    row.q[2] = static_cast<float>(q.y());
    row.q[3] = static_cast<float>(q.z());
    const Vec3 b = att.gyro_bias(), av = att.attitude_var(), bv = att.bias_var();
    for (int i = 0; i < 3; ++i) {
      row.gyro_bias[i] = static_cast<float>(b[i]);
      row.att_var[i] = static_cast<float>(av[i]);
      row.bias_var[i] = static_cast<float>(bv[i]);
    }
    row.pos[0] = static_cast<float>(nav.pdr().p().x());
    row.pos[1] = static_cast<float>(nav.pdr().p().y());
    row.heading = static_cast<float>(nav.heading_rad());
    row.pos_cov[0] = static_cast<float>(nav.pdr().P()(0, 0));
    row.pos_cov[1] = static_cast<float>(nav.pdr().P()(0, 1));
    row.pos_cov[2] = static_cast<float>(nav.pdr().P()(1, 1));
    row.acc_gate = static_cast<float>(d.last_acc_ratio);
    row.mag_gate = static_cast<float>(d.last_mag_ratio);
    row.tag_gate = std::nanf("");
    row.step_len = static_cast<float>(nav.last_step_len());
    row.steps = static_cast<uint32_t>(st.steps);
    row.activity = nav.activity() == estimation::Activity::kWalk ? 2 : 1;
    row.flags = static_cast<uint8_t>((d.acc_fused > last_fused_acc_ ? 1 : 0) |
                                     (d.mag_fused > last_fused_mag_ ? 2 : 0) |
                                     (st.corrections > last_corr_ ? 4 : 0));
    last_fused_acc_ = d.acc_fused;
    last_fused_mag_ = d.mag_fused;
    last_corr_ = st.corrections;
    return ulog_.write(row) == exports::UlogStatus::kOk;
  }
  bool close() { return ulog_.close(); }

 private:
  exports::UlogWriter ulog_;
  long last_fused_acc_ = 0, last_fused_mag_ = 0, last_corr_ = 0;
};

/// "\rreplaying REC: NN %" on stdout when the percentage changes (every 65536 events).
class Progress {
 public:
  Progress(const ReplayOptions& o, const hal::RecordingReader& reader) : o_(o), reader_(reader) {}
  void event() {
    if (!o_.progress || (++n_ & 0xFFFF) != 0) return;
    const int pct = static_cast<int>(reader_.progress() * 100.0);
    if (pct == last_pct_) return;
    std::fprintf(stdout, "\rreplaying %s: %3d %%", o_.recording.c_str(), pct);
    std::fflush(stdout);
    last_pct_ = pct;
  }
  void done() const {
    if (o_.progress && last_pct_ >= 0) std::fprintf(stdout, "\r%*s\r", 60, "");
  }

 private:
  const ReplayOptions& o_;
  const hal::RecordingReader& reader_;
  long n_ = 0;
  int last_pct_ = -1;
};

std::string rfid_summary(const rfid::RfidCorrector& corrector) {
  const auto& st = corrector.stats();
  return base::format_string(
      "RFID: %llu reads, %llu of unknown tags ignored, %llu rejected as impossible "
      "(%llu too far from the last fix, %llu conflicting lobes), %llu passes, %llu "
      "corrections (strategy 1: %llu, 2: %llu, 3: %llu, 4: %llu), %llu heading "
      "fixes.",
      static_cast<unsigned long long>(st.reads), static_cast<unsigned long long>(st.unknown_epc),
      static_cast<unsigned long long>(st.rejected_far + st.rejected_conflict),
      static_cast<unsigned long long>(st.rejected_far),
      static_cast<unsigned long long>(st.rejected_conflict),
      static_cast<unsigned long long>(st.passes), static_cast<unsigned long long>(st.fixes),
      static_cast<unsigned long long>(st.per_strategy[1]),
      static_cast<unsigned long long>(st.per_strategy[2]),
      static_cast<unsigned long long>(st.per_strategy[3]),
      static_cast<unsigned long long>(st.per_strategy[4]),
      static_cast<unsigned long long>(st.heading_fixes));
}

void fill_result(const app::Navigator& nav, const app::Pipeline& p,
                 const hal::RecordingReader& reader, ReplayResult* out) {
  out->nav = nav.stats();
  out->rec = reader.stats();
  out->step_k = p.nav.settings.step_k;
  out->step_k_source = p.choice.step_k_source;
  out->weinberg_sum = nav.weinberg_sum();
  out->p = nav.pdr().p();
  out->P = nav.pdr().P();
  out->heading_deg = nav.heading_rad() * kRadToDeg;
  out->corrections = nav.stats().corrections;
  out->att = nav.attitude().diagnostics();
  if (p.link) out->rfid_summary = rfid_summary(p.link->corrector());
  out->gyro_bias = nav.attitude().gyro_bias();
}

}  // namespace

int run_replay(const ReplayOptions& o, app::TrackSink* sink, ReplayResult* out, std::string* err) {
  err->clear();
  hal::RecordingReader reader(o.recording, o.diag);
  if (!reader.ok()) {
    *err = reader.error();
    return kExitInput;
  }
  app::Pipeline p;
  if (!assemble_replay(o, reader, p, err)) return kExitInput;
  const app::NavSetup& ns = p.nav;
  app::Navigator nav(ns.settings, ns.kind, ns.q_bs, ns.start, sink, ns.corrector);
  if (ns.calibration) nav.set_calibration(*ns.calibration);
  UlogRecorder ulog;
  const bool with_ulog = !o.ulog_path.empty();
  if (with_ulog) {
    if (!ulog.open(o, reader, ns.settings.step_k, err)) return kExitInput;
    out->ulog_created = true;
  }
  hal::InputEvent e;
  Progress progress(o, reader);
  while (reader.next(e)) {
    nav.on_event(e);
    if (with_ulog && e.kind == hal::EventKind::kImu && nav.stats().imu > 0 && !ulog.write(nav)) {
      *err = o.ulog_path + ": write failed";
      return kExitInput;
    }
    progress.event();
  }
  progress.done();
  nav.finish();
  if (with_ulog && !ulog.close()) {
    *err = o.ulog_path + ": write failed";
    return kExitInput;
  }
  reader.report_summary();
  fill_result(nav, p, reader, out);
  if (out->nav.imu == 0) {
    *err = o.recording + ": no usable IMU sample (" + std::to_string(out->rec.rows_bad) +
           " malformed rows, " + std::to_string(out->rec.rows_ok) + " rows read)";
    return kExitInput;
  }
  return kExitOk;
}

std::string replay_summary(const ReplayOptions& o, const ReplayResult& r) {
  // In integer microseconds, saturated: a recording's clock may jump by ~9e18 us.
  const int64_t dur_us =
      std::max<int64_t>(0, base::saturating_sub(r.nav.last_t_us, r.nav.first_t_us));
  const long long minutes = dur_us / 60'000'000;
  const double seconds = static_cast<double>(dur_us % 60'000'000) * 1e-6;
  const double sigma = std::sqrt(std::max(0.0, 0.5 * (r.P(0, 0) + r.P(1, 1))));
  std::string text = base::format_string(
      "Replayed %s: %lld min %04.1f s of recording, %ld steps, %.1f m walked "
      "(step constant K=%.4f from %s). Final position x=%.2f m, y=%.2f m, heading "
      "%.1f deg, 1-sigma %.2f m; %ld tag corrections. Input: %ld IMU samples, %ld "
      "magnetometer samples, %ld tag reads; %ld rows skipped as damaged, %ld out of "
      "time order, %ld IMU gaps bridged.%s\n",
      o.recording.c_str(), minutes, seconds, r.nav.steps, r.nav.distance_m, r.step_k,
      r.step_k_source, r.p.x(), r.p.y(), r.heading_deg, sigma, r.corrections, r.nav.imu, r.nav.mag,
      r.nav.tags, r.rec.rows_bad, r.rec.rows_backwards, r.nav.imu_gaps,
      r.nav.initialized_from_still
          ? ""
          : " The wearer never stood still at the start: the attitude was initialised "
            "from the first seconds.");
  if (r.nav.mount_levelled)
    text +=
        "The sensor's x axis pointed near the vertical (worn otherwise than x forward): the "
        "body frame was levelled, so the track's directions are rotated by a constant; set "
        "the mounting ([mount] rpy_deg) to fix them.\n";
  if (r.nav.mount_estimated) {
    text += base::format_string(
        "Mounting estimated from the gait: walking direction %.1f deg from the body x axis "
        "(coherence %.2f).\n",
        r.nav.mount_yaw_deg, r.nav.mount_coherence);
  }
  if (!r.rfid_summary.empty()) text += r.rfid_summary + "\n";
  if (o.diagnostics) {
    const auto& a = r.att;
    text += base::format_string(
        "Diagnostics: accelerometer updates %ld fused, %ld gated; magnetometer %ld "
        "fused, rejected %ld field strength, %ld dip, %ld rate, %ld unsteady, %ld "
        "innovation; zero-rate updates %ld fused, %ld rejected; gyro bias "
        "(%.4f, %.4f, %.4f) deg/s; reference field %.1f uT, dip %.1f deg.\n",
        a.acc_fused, a.acc_rejected, a.mag_fused, a.mag_rej_norm, a.mag_rej_dip, a.mag_rej_rate,
        a.mag_rej_unsteady, a.mag_rej_chi2, a.zaru_fused, a.zaru_rejected,
        r.gyro_bias.x() * kRadToDeg, r.gyro_bias.y() * kRadToDeg, r.gyro_bias.z() * kRadToDeg,
        a.mag_ref_norm_ut, a.mag_ref_dip_rad * kRadToDeg);
  }
  return text;
}

}  // namespace hips::cli
