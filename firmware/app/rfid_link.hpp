// Connects the RFID corrector (firmware/rfid) to the navigator's PositionCorrector hook.
#pragma once

#include "firmware/app/navigator.hpp"
#include "firmware/rfid/rfid_corrector.hpp"

namespace hips::app {

class RfidLink final : public PositionCorrector {
 public:
  RfidLink(const rfid::TagMap& map, const rfid::RfidConfig& cfg) : corr_(map, cfg) {}
  /// A known start position: the first bound for the speed check on tag reads. It takes effect
  /// at the first position the navigator reports (its first IMU sample).
  void seed(const Vec2& p, double sigma_m) {
    seed_pending_ = true;
    seed_p_ = p;
    seed_sigma_ = sigma_m;
  }

  void on_position(int64_t t_us, const Vec2& p, const Mat2& P) override;
  bool on_read(const TagRead& r, Vec2& p, Mat2& P, double* dheading,
               double* dheading_sigma) override;
  bool on_time(int64_t t_us, Vec2& p, Mat2& P, double* dheading, double* dheading_sigma) override;
  void on_heading_applied(double applied_rad, Vec2& p, Mat2& P) override;

  const rfid::RfidCorrector& corrector() const { return corr_; }

 private:
  /// Runs one corrector call on (p, P) and hands back its heading request.
  template <typename Call>
  bool run(Call&& call, Vec2& p, Mat2& P, double* dh, double* dhs);
  rfid::RfidCorrector corr_;
  rfid::RfidOutput out_;
  bool seed_pending_ = false;
  Vec2 seed_p_ = Vec2::Zero();
  double seed_sigma_ = 1.0;
};

}  // namespace hips::app
