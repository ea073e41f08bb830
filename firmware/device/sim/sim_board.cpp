#include "firmware/device/sim/sim_board.hpp"

#include "drivers/imu/sim/sim_imu_rig.hpp"
#include "firmware/device/cmd_run.hpp"
#include "firmware/device/sim/sim_feed.hpp"
#include "hal/playback/recording_reader.hpp"

namespace hips::device::sim {
namespace {

class SimBoard final : public Board {
 public:
  SimBoard(const std::string& recording, double speed, bool mag_wired)
      : recording_(recording),
        rec_(recording, stderr),
        rig_(hal::BusKind::kI2c, 1'000'000'000),
        feed_(rec_, rig_, speed),
        mag_wired_(mag_wired) {
    rig_.lsm.set_logging(false);
    rig_.lis.set_logging(false);
  }
  bool ok(std::string* err) const {
    if (!rec_.ok()) *err = rec_.error();
    return rec_.ok();
  }
  hal::RegisterBus& imu_bus() override { return rig_.lsm_bus; }
  hal::RegisterBus* mag_bus() override { return &rig_.lis_bus; }
  hal::DataReadyLine* imu_data_ready() override { return &rig_.int1; }
  /// The LIS3MDL's DRDY where the configuration wires it.
  hal::DataReadyLine* mag_data_ready() override { return mag_wired_ ? &rig_.mag_drdy : nullptr; }
  drivers::imu::Timebase& clock() override { return rig_.clock; }
  /// The recording's tag reads, when a tag map is configured (no reader is opened).
  bool open_reader(const DeviceConfig&, bool tag_map, std::string*) override {
    reads_ = tag_map;
    return true;
  }
  drivers::rfid::TagReader* tag_reader() override { return reads_ ? &feed_ : nullptr; }
  TickHook* tick_hook() override { return &feed_; }
  std::string description(const DeviceConfig&) const override {
    return " (simulated chips: " + recording_ + ")";
  }

 private:
  std::string recording_;
  hal::RecordingReader rec_;
  drivers::imu::sim::SimImuRig rig_;
  SimFeed feed_;
  bool mag_wired_;
  bool reads_ = false;
};

}  // namespace

std::unique_ptr<Board> open_simulated_board(const std::string& recording, double speed,
                                            const DeviceConfig& dc, std::string* err) {
  auto board = std::make_unique<SimBoard>(recording, speed, dc.mag_drdy_line >= 0);
  if (!board->ok(err)) return nullptr;
  return board;
}

int cmd_run(int argc, char** argv) { return device::cmd_run(argc, argv, &open_simulated_board); }

}  // namespace hips::device::sim
