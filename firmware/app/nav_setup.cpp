#include "firmware/app/nav_setup.hpp"

namespace hips::app {

NavChoice choose_navigator(const Config& cfg, const calib::Calibration& calibration,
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
  return c;
}

}  // namespace hips::app
