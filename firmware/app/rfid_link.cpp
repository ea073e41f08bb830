#include "firmware/app/rfid_link.hpp"

#include <cmath>

namespace hips::app {

void RfidLink::on_position(int64_t t_us, const Vec2& p, const Mat2& P) {
  if (seed_pending_) {
    seed_pending_ = false;
    corr_.seed_fix(t_us, seed_p_, seed_sigma_);
  }
  rfid::PositionState s;
  s.p = p;
  s.P = P;
  corr_.on_position(t_us, s);
}

template <typename Call>
bool RfidLink::run(Call&& call, Vec2& p, Mat2& P, double* dh, double* dhs) {
  rfid::PositionState s;
  s.p = p;
  s.P = P;
  out_.clear();
  const int n = call(s);
  p = s.p;
  P = s.P;
  if (out_.has_heading && out_.heading.var_rad2 > 0.0) {
    *dh = out_.heading.delta_rad;
    *dhs = std::sqrt(out_.heading.var_rad2);
  } else {
    *dh = 0.0;
    *dhs = 0.0;
  }
  return n > 0;
}

bool RfidLink::on_read(const TagRead& r, Vec2& p, Mat2& P, double* dheading,
                       double* dheading_sigma) {
  return run([&](rfid::PositionState& s) { return corr_.on_read(r, s, &out_); }, p, P, dheading,
             dheading_sigma);
}

bool RfidLink::on_time(int64_t t_us, Vec2& p, Mat2& P, double* dheading, double* dheading_sigma) {
  return run([&](rfid::PositionState& s) { return corr_.on_time(t_us, s, &out_); }, p, P, dheading,
             dheading_sigma);
}

void RfidLink::on_heading_applied(double applied_rad, Vec2& p, Mat2& P) {
  rfid::PositionState s;
  s.p = p;
  s.P = P;
  corr_.on_heading_applied(applied_rad, s);
  p = s.p;
  P = s.P;
}

}  // namespace hips::app
