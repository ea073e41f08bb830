// `hips replay --live HOST:PORT --origin LAT,LON[,ALT]`: the replay as incident command would see
// it live. Every track row is passed on to the track writer and, paced to the recording's clock
// (or --speedup times faster), sent as a Cursor-on-Target event over UDP (rate-limited by the
// sender, default 1 Hz), the format TAK clients display.
#pragma once

#include <chrono>
#include <string>

#include "firmware/app/track.hpp"
#include "firmware/exports/cot_sender.hpp"
#include "firmware/exports/geodetic.hpp"

namespace hips::cli {

struct LiveOptions {
  std::string target;        ///< HOST:PORT
  exports::Geodetic origin;  ///< the site origin of the world frame
  double speedup = 1.0;      ///< replay this many times faster than real time (>= 1)
  double rate_hz = 1.0;      ///< CoT events per second at most
  std::string uid = "HIPS-1";
};

class LiveFeed final : public app::TrackSink {
 public:
  LiveFeed(const LiveOptions& o, app::TrackSink* next);
  /// Opens the socket. False with *err on failure.
  bool open(std::string* err);
  void on_row(const app::TrackRow& r) override;
  void on_attitude(int64_t t_us, const Quat& q) override {
    if (next_) next_->on_attitude(t_us, q);
  }
  long sent() const { return sent_; }

 private:
  LiveOptions o_;
  app::TrackSink* next_;
  exports::EnuFrame frame_;
  exports::CotUdpSender sender_;
  exports::CotIdentity id_;
  bool started_ = false;
  int64_t t0_us_ = 0;
  std::chrono::steady_clock::time_point wall0_;
  bool corrected_ = false;
  long sent_ = 0;
  bool have_sent_ = false;
  int64_t last_sent_us_ = 0;
};

}  // namespace hips::cli
