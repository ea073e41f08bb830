// The unit's hardware as `hips run` sees it, behind one interface: the chips' buses and
// data-ready lines, the clock they are read by, and where tag reads come from. Two boards: the
// Linux buses (open_linux_board, in the mission library) and the simulated chips fed from a
// recording (firmware/device/sim, linked by the `hips` executable, never by the mission library).
#pragma once

#include <memory>
#include <string>

#include "drivers/imu/timebase.hpp"
#include "drivers/rfid/tag_reader.hpp"
#include "firmware/device/device_config.hpp"
#include "firmware/device/device_loop.hpp"
#include "hal/data_ready.hpp"
#include "hal/register_bus.hpp"

namespace hips::device {

class Board {
 public:
  virtual ~Board() = default;
  virtual hal::RegisterBus& imu_bus() = 0;
  virtual hal::RegisterBus* mag_bus() = 0;           ///< nullptr: no magnetometer
  virtual hal::DataReadyLine* imu_data_ready() = 0;  ///< nullptr: the FIFO is polled
  virtual hal::DataReadyLine* mag_data_ready() = 0;  ///< nullptr: mag samples stamped at read time
  virtual drivers::imu::Timebase& clock() = 0;
  /// Opens the tag reader (on its own thread; the loop only pops reads), when there is one.
  /// `tag_map`: a tag map is configured. False with *err when a configured reader cannot open.
  virtual bool open_reader(const DeviceConfig& dc, bool tag_map, std::string* err) = 0;
  virtual drivers::rfid::TagReader* tag_reader() = 0;  ///< nullptr: none
  virtual void stop_reader() {}
  /// Called before every tick (the simulated input); nullptr: none.
  virtual TickHook* tick_hook() { return nullptr; }
  /// The recording's `device` metadata after "hips run, unit ID".
  virtual std::string description(const DeviceConfig& dc) const = 0;
};

/// Makes the board of `hips run --simulate RECORDING --sim-speed SPEED`; nullptr with *err.
using SimulatedBoardMaker = std::unique_ptr<Board> (*)(const std::string& recording, double speed,
                                                       const DeviceConfig& dc, std::string* err);

/// The unit's chips on the Linux buses of `dc` (i2c-dev or spidev, libgpiod lines). nullptr with
/// *err naming the device when a bus cannot be opened (a line that cannot is a warning: polled),
/// or when this build has no Linux bus support.
std::unique_ptr<Board> open_linux_board(const DeviceConfig& dc, std::string* err);

}  // namespace hips::device
