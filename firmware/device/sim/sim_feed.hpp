// A recording played into the simulated chips (drivers/imu/sim SimImuRig, register level) as the
// loop's input: `hips run --simulate REC` and tests/device. Before every tick it loads the next
// IMU sample (and the magnetometer samples due by then) into the chips and queues the tag reads
// up to that time, which the loop then polls as from a reader.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "drivers/imu/sim/sim_imu_rig.hpp"
#include "drivers/rfid/tag_reader.hpp"
#include "firmware/device/device_loop.hpp"
#include "hal/input_event.hpp"

namespace hips::device::sim {

class SimFeed final : public TickHook, public drivers::rfid::TagReader {
 public:
  /// source: any EventSource (a RecordingReader). speed: 0 = as fast as possible, 1 = real time
  /// (sleeps on CLOCK_MONOTONIC between samples).
  SimFeed(hal::EventSource& source, drivers::imu::sim::SimImuRig& rig, double speed = 0.0)
      : src_(source), rig_(rig), speed_(speed) {}

  bool before_tick() override;
  bool poll(TagRead& out) override;
  void service(int64_t) override {}
  drivers::rfid::ReaderHealth health() const override;

  /// Tests: the reader "disappears" (reads are discarded, health says disconnected).
  void set_reader_gone(bool gone) { reader_gone_ = gone; }
  /// Tests: skip feeding this many IMU samples (a gap in the chip's output).
  void drop_next_samples(int n) { drop_ = n; }
  /// Tests: do not feed this tick at all (the chip stays silent for one wait).
  void hold(int ticks) { hold_ = ticks; }
  long fed_imu() const { return fed_imu_; }
  long fed_tags() const { return fed_tags_; }

 private:
  hal::EventSource& src_;
  drivers::imu::sim::SimImuRig& rig_;
  double speed_;
  bool have_peek_ = false;
  hal::InputEvent peek_;
  static constexpr std::size_t kQ = 64;
  std::array<TagRead, kQ> q_{};
  std::size_t q_head_ = 0, q_n_ = 0;
  bool reader_gone_ = false;
  int drop_ = 0, hold_ = 0;
  long fed_imu_ = 0, fed_tags_ = 0;
  uint64_t dropped_tags_ = 0;
  bool paced_ = false;
  int64_t wall0_ns_ = 0, t0_us_ = 0;
};

}  // namespace hips::device::sim
