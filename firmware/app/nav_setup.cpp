#include "firmware/app/nav_setup.hpp"

#include <vector>

#include "firmware/calibration/calibration_file.hpp"

namespace hips::app {

NavChoice choose_navigator(const Config& cfg, const calibration::Calibration& calibration,
                           const NavOverrides& o) {
  NavChoice c;
  c.settings = cfg.nav;
  // Step constant: the most specific source wins.
  c.settings.step_k = c.settings.step.k_default;
  if (o.step_k_meta && *o.step_k_meta > 0.0) {
    c.settings.step_k = *o.step_k_meta;
    c.step_k_source = "recording";
  }
  if (calibration.walker.step_k_valid) {
    c.settings.step_k = calibration.walker.step_k;
    c.step_k_source = "calibration";
  }
  if (cfg.step_k) {
    c.settings.step_k = *cfg.step_k;
    c.step_k_source = "config";
  }
  if (o.step_k_cli) {
    c.settings.step_k = *o.step_k_cli;
    c.step_k_source = "--step-k";
  }
  if (calibration.walker.activity_valid)
    c.settings.activity.variance_threshold_m2s4 = calibration.walker.activity_threshold;
  if (cfg.activity_threshold) c.settings.activity.variance_threshold_m2s4 = *cfg.activity_threshold;
  c.declination_deg = cfg.declination_deg.value_or(o.declination_meta.value_or(0.0));
  c.settings.attitude.declination_rad = c.declination_deg * kDegToRad;
  c.q_bs = cfg.mount_set ? cfg.q_bs : o.mount_meta.value_or(cfg.q_bs);
  c.kind = o.attitude.value_or(cfg.attitude);
  if (o.no_mag) c.settings.attitude.use_magnetometer = false;
  return c;
}

void Pipeline::start_at(const StartPose& start, double seed_sigma_m) {
  nav.start = start;
  if (link) link->seed(start.p, seed_sigma_m);
}

bool build_pipeline(const Config& cfg, const PipelineRequest& req, Pipeline& out,
                    std::string* err) {
  out.calibration_path =
      !req.calibration_path.empty() ? req.calibration_path : cfg.calibration_path;
  if (!out.calibration_path.empty()) {
    if (!calibration::read_calibration(out.calibration_path, &out.calibration, err)) return false;
    out.nav.calibration = out.calibration;
  }
  out.choice = choose_navigator(cfg, out.calibration, req.overrides);
  out.nav.settings = out.choice.settings;
  out.nav.kind = out.choice.kind;
  out.nav.q_bs = out.choice.q_bs;
  out.tags_path = !req.tags_path.empty() ? req.tags_path : cfg.tags_path;
  if (!out.tags_path.empty()) {
    std::vector<std::string> warnings;
    if (!rfid::load_tag_map(out.tags_path, out.map, err, &warnings)) return false;
    if (req.warnings)
      for (const auto& w : warnings)
        std::fprintf(req.warnings, "%s%s\n", req.warning_prefix, w.c_str());
    out.link.emplace(out.map, unit_rfid_config());
    out.nav.corrector = &*out.link;
  }
  return true;
}

}  // namespace hips::app
