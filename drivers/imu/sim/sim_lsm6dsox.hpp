// Simulated LSM6DSOX, written from the register crib (../shared/style/imu_registers.md §2) and the
// datasheet: reset values, WHO_AM_I, CTRL3_C.IF_INC auto-increment, SW_RESET and BOOT that clear
// after a configurable number of reads, STATUS_REG XLDA/GDA/TDA, output registers fed from SI
// samples at the full scale the registers select, INT1 data-ready (pulsed/latched), and:
//  - the FIFO: FIFO_CTRL1-4 (watermark, BDR_XL/BDR_GY, FIFO_MODE, ODR_T_BATCH, DEC_TS_BATCH),
//    416 tagged 7-byte words (tag byte = TAG_SENSOR<<3 | TAG_CNT<<1), FIFO_STATUS1/2 (DIFF_FIFO,
//    WTM_IA, OVR_IA, FULL_IA, OVR_LATCHED cleared on read), continuous / FIFO / bypass modes,
//    FIFO_DATA_OUT_TAG..Z_H read port (reading 0x7E pops the word; bursts wrap 0x7E -> 0x78),
//    INT1_FIFO_TH / INT1_FIFO_OVR / INT1_FIFO_FULL routing;
//  - the timestamp counter TIMESTAMP0-3 (25 us/LSB from the chip's own oscillator, which may run
//    off nominal: set_oscillator_error_ppm), enabled by CTRL10_C.TIMESTAMP_EN, reset by writing
//    0xAA to TIMESTAMP2, batched into the FIFO per DEC_TS_BATCH;
//  - the I3C trap: INT1 is sampled at reset/boot to select I3C; a SW_RESET or BOOT while INT1 is
//    high leaves the chip I3C-only, deaf on I2C/SPI until power_cycle().
// Simplification: the FIFO tag parity bit is left 0; batching uses BDR = ODR when BDR >= ODR and
// keeps every 2^(ODR-BDR)th sample otherwise.
#pragma once

#include <array>
#include <cstdint>

#include "base/types.hpp"
#include "drivers/imu/lsm6dsox_regs.hpp"
#include "drivers/imu/sim/sim_chip.hpp"

namespace hips::drivers::imu::sim {

class SimLsm6dsox final : public SimRegisterChip {
 public:
  using Word = std::array<uint8_t, lsm6dsox::kFifoWordLen>;

  SimLsm6dsox();

  /// Produces one sample at t_ns from SI values (sensor frame): acc m/s^2, gyr rad/s, °C.
  /// Sensors in power-down (ODR = 0) produce nothing. Batches into the FIFO as configured and
  /// drives INT1. Returns true when any output register changed.
  bool push_sample(int64_t t_ns, const Vec3& acc_mps2, const Vec3& gyr_rads, double temp_c = 25.0);

  /// Connects INT1 to a simulated GPIO (nullptr = not wired).
  void attach_int1(SimDataReadyLine* line) { int1_ = line; }
  /// The clock the timestamp counter runs against (nullptr: the counter reads 0).
  void attach_clock(hal::MonotonicClock* clock) { clock_ = clock; }
  /// The chip's oscillator runs this many ppm fast (negative: slow) against CLOCK_MONOTONIC.
  void set_oscillator_error_ppm(double ppm) { osc_ppm_ = ppm; }
  /// Reads of CTRL3_C during which SW_RESET (and BOOT) still read 1 (-1: never clears).
  void set_reset_busy_reads(int n) { reset_busy_reads_ = n; }
  /// The INT1 pin level now (any routed source active).
  bool int1_level() const { return int1_high_; }
  /// True once a reset with INT1 high put the chip into I3C-only mode.
  bool i3c_only() const { return i3c_only_; }
  /// Unread FIFO words, words lost to overrun since power-up.
  std::size_t fifo_level() const { return fifo_n_; }
  uint64_t fifo_words_lost() const { return fifo_lost_; }
  /// The counter value the chip would report at t_ns.
  uint32_t timestamp_at(int64_t t_ns) const;

 protected:
  void decode(hal::BusKind kind, uint8_t addr, uint8_t& reg, bool& autoinc,
              bool& spi_read) const override;
  void on_write(uint8_t reg, uint8_t value) override;
  uint8_t on_read(uint8_t reg) override;
  void on_reset() override;
  uint8_t next_register(uint8_t reg) const override;

 private:
  int64_t now() const { return clock_ != nullptr ? clock_->now_ns() : 0; }
  void write_ctrl3(uint8_t value);
  void write_ctrl10(uint8_t value);
  void fifo_clear();
  void fifo_push(uint8_t tag, const uint8_t* data6);
  void batch(int64_t t_ns, bool g_on, bool xl_on);
  bool batch_this(uint8_t bdr_code, uint8_t odr_code) const;
  uint8_t fifo_status2();
  uint8_t read_fifo_port(uint8_t reg);
  void update_int1(int64_t t_ns);
  bool fifo_mode_batches() const;

  SimDataReadyLine* int1_ = nullptr;
  hal::MonotonicClock* clock_ = nullptr;
  double osc_ppm_ = 0.0;
  int reset_busy_reads_ = 2;
  int reset_reads_left_ = 0;
  int boot_reads_left_ = 0;
  bool drdy_latched_high_ = false;
  bool int1_high_ = false;
  bool i3c_only_ = false;

  std::array<Word, lsm6dsox::kFifoWords> fifo_{};
  std::size_t fifo_head_ = 0, fifo_n_ = 0;
  bool ovr_latched_ = false, ovr_ia_ = false;
  uint64_t fifo_lost_ = 0;
  uint32_t slot_ = 0;         ///< batch events since the FIFO was enabled (TAG_CNT, DEC_TS)
  uint32_t odr_samples_ = 0;  ///< samples produced (BDR decimation)
  int64_t last_temp_batch_ns_ = INT64_MIN;
  uint32_t ts_base_ = 0;  ///< counter value at ts_origin_ns_
  int64_t ts_origin_ns_ = 0;
  bool ts_running_ = false;
};

}  // namespace hips::drivers::imu::sim
