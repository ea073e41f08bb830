// The Linux buses without hardware: the pure message builders byte by byte, then the bus classes
// end to end through a fake ioctl layer that hands the messages to a simulated chip (so the real
// drivers run over the real I2C_RDWR / SPI_IOC_MESSAGE construction).
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <linux/spi/spidev.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstring>

#include "drivers/imu/lis3mdl.hpp"
#include "drivers/imu/lsm6dsox.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"
#include "hal/linux/bus/i2c_register_bus.hpp"
#include "hal/linux/bus/spi_register_bus.hpp"
#if defined(HIPS_HAVE_GPIOD)
#include "hal/linux/bus/gpiod_data_ready.hpp"
#endif

namespace hips::hal::linux_bus {
namespace {

namespace ap = address_policy;

TEST(I2cMessages, RegisterReadIsWritePointerThenRepeatedStartRead) {
  uint8_t rx[12];
  uint8_t sub = 0xEE;
  std::array<i2c_msg, 2> m{};
  ASSERT_EQ(build_i2c_read(0x6A, ap::kLsm6dsoxI2c, 0x22, rx, 12, sub, m), Status::kOk);
  EXPECT_EQ(sub, 0x22);  // no address bits: IF_INC does the increment
  EXPECT_EQ(m[0].addr, 0x6A);
  EXPECT_EQ(m[0].flags, 0);
  EXPECT_EQ(m[0].len, 1);
  EXPECT_EQ(m[0].buf, &sub);
  EXPECT_EQ(m[1].addr, 0x6A);
  EXPECT_EQ(m[1].flags, I2C_M_RD);
  EXPECT_EQ(m[1].len, 12);
  EXPECT_EQ(m[1].buf, rx);
}

TEST(I2cMessages, Lis3mdlBurstSetsBit7OfTheSubAddressSingleReadsDoNot) {
  uint8_t rx[7];
  uint8_t sub = 0;
  std::array<i2c_msg, 2> m{};
  ASSERT_EQ(build_i2c_read(0x1C, ap::kLis3mdlI2c, 0x27, rx, 7, sub, m), Status::kOk);
  EXPECT_EQ(sub, 0xA7);
  ASSERT_EQ(build_i2c_read(0x1C, ap::kLis3mdlI2c, 0x0F, rx, 1, sub, m), Status::kOk);
  EXPECT_EQ(sub, 0x0F);
  EXPECT_EQ(m[1].len, 1);
}

TEST(I2cMessages, WriteIsOneMessageWithSubAddressThenData) {
  const uint8_t data[2] = {0x7C, 0x00};
  uint8_t tx[8] = {};
  i2c_msg m{};
  ASSERT_EQ(build_i2c_write(0x6B, ap::kLsm6dsoxI2c, 0x10, data, 1, tx, sizeof tx, m), Status::kOk);
  EXPECT_EQ(m.addr, 0x6B);
  EXPECT_EQ(m.flags, 0);
  EXPECT_EQ(m.len, 2);
  EXPECT_EQ(m.buf, tx);
  EXPECT_EQ(tx[0], 0x10);
  EXPECT_EQ(tx[1], 0x7C);
  ASSERT_EQ(build_i2c_write(0x1E, ap::kLis3mdlI2c, 0x20, data, 2, tx, sizeof tx, m), Status::kOk);
  EXPECT_EQ(m.len, 3);
  EXPECT_EQ(tx[0], 0xA0);  // multi-byte write: auto-increment bit
  EXPECT_EQ(tx[2], 0x00);
}

TEST(I2cMessages, RejectsWhatCannotBeSent) {
  uint8_t rx[4], sub = 0, tx[4];
  std::array<i2c_msg, 2> m{};
  i2c_msg w{};
  EXPECT_EQ(build_i2c_read(0x80, ap::kLsm6dsoxI2c, 0x0F, rx, 1, sub, m), Status::kInvalidArgument);
  EXPECT_EQ(build_i2c_read(0x1C, ap::kLis3mdlI2c, 0x80, rx, 1, sub, m), Status::kInvalidArgument);
  EXPECT_EQ(build_i2c_read(0x1C, ap::kLis3mdlI2c, 0x28, rx, 0, sub, m), Status::kInvalidArgument);
  EXPECT_EQ(build_i2c_read(0x1C, ap::kLis3mdlI2c, 0x28, rx, kI2cMaxRead + 1, sub, m),
            Status::kInvalidArgument);
  EXPECT_EQ(build_i2c_write(0x6A, ap::kLsm6dsoxI2c, 0x10, rx, 4, tx, sizeof tx, w),
            Status::kInvalidArgument);  // 4 data + sub-address > 4
}

TEST(SpiTransfers, ReadIsCommandByteThenDataWithChipSelectHeld) {
  uint8_t rx[12];
  uint8_t cmd = 0;
  std::array<spi_ioc_transfer, 2> x{};
  ASSERT_EQ(build_spi_read(ap::kLsm6dsoxSpi, 0x0F, rx, 1, 8'000'000, cmd, x), Status::kOk);
  EXPECT_EQ(cmd, 0x8F);
  EXPECT_EQ(x[0].tx_buf, reinterpret_cast<uintptr_t>(&cmd));
  EXPECT_EQ(x[0].rx_buf, 0u);
  EXPECT_EQ(x[0].len, 1u);
  EXPECT_EQ(x[0].speed_hz, 8'000'000u);
  EXPECT_EQ(x[0].bits_per_word, 8);
  EXPECT_EQ(x[0].cs_change, 0);
  EXPECT_EQ(x[1].tx_buf, 0u);
  EXPECT_EQ(x[1].rx_buf, reinterpret_cast<uintptr_t>(rx));
  EXPECT_EQ(x[1].len, 1u);
  EXPECT_EQ(x[1].cs_change, 0);
  EXPECT_EQ(x[1].delay_usecs, 0);
  EXPECT_EQ(x[1].word_delay_usecs, 0);
  ASSERT_EQ(build_spi_read(ap::kLsm6dsoxSpi, 0x22, rx, 12, 1'000'000, cmd, x), Status::kOk);
  EXPECT_EQ(cmd, 0xA2);  // read bit only; IF_INC increments
  ASSERT_EQ(build_spi_read(ap::kLis3mdlSpi, 0x28, rx, 6, 1'000'000, cmd, x), Status::kOk);
  EXPECT_EQ(cmd, 0xE8);  // read | MS | 0x28
  ASSERT_EQ(build_spi_read(ap::kLis3mdlSpi, 0x0F, rx, 1, 1'000'000, cmd, x), Status::kOk);
  EXPECT_EQ(cmd, 0x8F);
  EXPECT_EQ(build_spi_read(ap::kLsm6dsoxSpi, 0x80, rx, 1, 1'000'000, cmd, x),
            Status::kInvalidArgument);
  EXPECT_EQ(build_spi_read(ap::kLis3mdlSpi, 0x40, rx, 1, 1'000'000, cmd, x),
            Status::kInvalidArgument);
}

TEST(SpiTransfers, WriteIsOneTransferCommandThenData) {
  const uint8_t data[2] = {0x4C, 0x48};
  uint8_t tx[8] = {};
  spi_ioc_transfer x{};
  ASSERT_EQ(build_spi_write(ap::kLsm6dsoxSpi, 0x10, data, 1, 8'000'000, tx, sizeof tx, x),
            Status::kOk);
  EXPECT_EQ(tx[0], 0x10);
  EXPECT_EQ(tx[1], 0x4C);
  EXPECT_EQ(x.len, 2u);
  EXPECT_EQ(x.tx_buf, reinterpret_cast<uintptr_t>(tx));
  EXPECT_EQ(x.rx_buf, 0u);
  ASSERT_EQ(build_spi_write(ap::kLis3mdlSpi, 0x20, data, 2, 8'000'000, tx, sizeof tx, x),
            Status::kOk);
  EXPECT_EQ(tx[0], 0x60);  // write (bit7 = 0) | MS | 0x20
  EXPECT_EQ(x.len, 3u);
}

// ---- Fake ioctl layer: forwards the built messages to a simulated chip. ----

struct FakeKernel {
  drivers::imu::sim::SimRegisterChip* chip = nullptr;
  unsigned long last_request = 0;
  uint32_t last_count = 0;  // messages (I2C) or transfers (SPI)
  uint16_t last_addr = 0;
  int fail_errno = 0;  // when set, the next ioctl fails with it
  int calls = 0;
};
FakeKernel g_kernel;

int fake_i2c_ioctl(int, unsigned long request, void* arg) {
  ++g_kernel.calls;
  g_kernel.last_request = request;
  if (request == I2C_FUNCS) {
    *static_cast<unsigned long*>(arg) = I2C_FUNC_I2C;
    return 0;
  }
  if (request != I2C_RDWR) {
    errno = ENOTTY;
    return -1;
  }
  if (g_kernel.fail_errno != 0) {
    errno = std::exchange(g_kernel.fail_errno, 0);
    return -1;
  }
  auto* x = static_cast<i2c_rdwr_ioctl_data*>(arg);
  g_kernel.last_count = x->nmsgs;
  g_kernel.last_addr = x->msgs[0].addr;
  Status s = Status::kIoError;
  if (x->nmsgs == 2 && x->msgs[0].len == 1 && (x->msgs[1].flags & I2C_M_RD) != 0) {
    s = g_kernel.chip->wire_read(BusKind::kI2c, x->msgs[0].buf[0], x->msgs[1].buf, x->msgs[1].len);
  } else if (x->nmsgs == 1 && x->msgs[0].flags == 0 && x->msgs[0].len >= 2) {
    s = g_kernel.chip->wire_write(BusKind::kI2c, x->msgs[0].buf[0], x->msgs[0].buf + 1,
                                  static_cast<std::size_t>(x->msgs[0].len - 1));
  }
  if (s != Status::kOk) {
    errno = EREMOTEIO;  // NACK
    return -1;
  }
  return static_cast<int>(x->nmsgs);
}

int fake_spi_ioctl(int, unsigned long request, void* arg) {
  ++g_kernel.calls;
  g_kernel.last_request = request;
  if (request == SPI_IOC_WR_MODE || request == SPI_IOC_WR_BITS_PER_WORD ||
      request == SPI_IOC_WR_MAX_SPEED_HZ)
    return 0;
  auto* x = static_cast<spi_ioc_transfer*>(arg);
  auto* tx0 = reinterpret_cast<const uint8_t*>(static_cast<uintptr_t>(x[0].tx_buf));
  if (request == SPI_IOC_MESSAGE(2)) {
    g_kernel.last_count = 2;
    auto* rx = reinterpret_cast<uint8_t*>(static_cast<uintptr_t>(x[1].rx_buf));
    const Status s = g_kernel.chip->wire_read(BusKind::kSpi, tx0[0], rx, x[1].len);
    return s == Status::kOk ? static_cast<int>(x[0].len + x[1].len) : -1;
  }
  if (request == SPI_IOC_MESSAGE(1)) {
    g_kernel.last_count = 1;
    const Status s = g_kernel.chip->wire_write(BusKind::kSpi, tx0[0], tx0 + 1, x[0].len - 1);
    return s == Status::kOk ? static_cast<int>(x[0].len) : -1;
  }
  errno = ENOTTY;
  return -1;
}

UniqueFd dev_null() { return UniqueFd(::open("/dev/null", O_RDWR | O_CLOEXEC)); }

TEST(I2cRegisterBus, RealDriverInitialisesThroughI2cRdwr) {
  drivers::imu::sim::SimLsm6dsox chip;
  g_kernel = FakeKernel{};
  g_kernel.chip = &chip;
  I2cRegisterBus bus(0x6A, ap::kLsm6dsoxI2c, &fake_i2c_ioctl);
  bus.adopt(dev_null());
  drivers::imu::sim::ManualTimebase tb;
  drivers::imu::Lsm6dsox drv(bus, tb);
  ASSERT_EQ(drv.init(), Status::kOk);
  EXPECT_EQ(chip.peek(0x12), 0x44);
  EXPECT_EQ(chip.peek(0x10), 0x4C);
  EXPECT_EQ(g_kernel.last_addr, 0x6A);
  EXPECT_EQ(bus.stats().errors, 0u);
  EXPECT_GT(bus.stats().transfers, 20u);
  chip.push_sample(0, hips::Vec3(0.0, 0.0, 9.81), hips::Vec3(0.1, 0.0, 0.0));
  drivers::imu::FifoStatus st;
  ASSERT_EQ(drv.read_fifo_status(st), Status::kOk);
  ASSERT_GE(st.words, 3u);  // timestamp, gyro, accel (+ temperature)
  uint8_t w[4 * drivers::imu::lsm6dsox::kFifoWordLen] = {};
  ASSERT_EQ(drv.read_fifo(w, st.words), Status::kOk);  // one I2C_RDWR: pointer, then 7 x words
  EXPECT_EQ(g_kernel.last_count, 2u);
  const uint8_t* accel = w + 2 * drivers::imu::lsm6dsox::kFifoWordLen;
  EXPECT_EQ(drivers::imu::lsm6dsox::tag::sensor(accel[0]), drivers::imu::lsm6dsox::tag::kAccel);
  EXPECT_NEAR(drivers::imu::Lsm6dsox::accel_si(accel + 1, drv.config()).z(), 9.81,
              0.244e-3 * 9.80665);
}

TEST(I2cRegisterBus, NackIsAnIoErrorWithErrnoKept) {
  drivers::imu::sim::SimLis3mdl chip;
  g_kernel = FakeKernel{};
  g_kernel.chip = &chip;
  I2cRegisterBus bus(0x1C, ap::kLis3mdlI2c, &fake_i2c_ioctl);
  uint8_t v = 0;
  EXPECT_EQ(bus.read(0x0F, &v, 1), Status::kNotReady);  // not open
  EXPECT_EQ(bus.stats().rejected, 1u);
  bus.adopt(dev_null());
  ASSERT_EQ(bus.read(0x0F, &v, 1), Status::kOk);
  EXPECT_EQ(v, 0x3D);
  g_kernel.fail_errno = EREMOTEIO;
  EXPECT_EQ(bus.read(0x0F, &v, 1), Status::kIoError);
  EXPECT_EQ(bus.stats().errors, 1u);
  EXPECT_EQ(bus.stats().last_errno, EREMOTEIO);
  EXPECT_EQ(bus.read(0x80, &v, 1), Status::kInvalidArgument);
}

TEST(I2cRegisterBus, OpenReportsAMissingAdapter) {
  I2cRegisterBus bus(0x6A, ap::kLsm6dsoxI2c);
  EXPECT_EQ(bus.open("/dev/i2c-does-not-exist-42"), Status::kNotFound);
  EXPECT_EQ(bus.stats().last_errno, ENOENT);
  EXPECT_FALSE(bus.is_open());
}

TEST(SpiRegisterBus, RealDriversInitialiseThroughSpiIocMessage) {
  drivers::imu::sim::ManualTimebase tb;
  {
    drivers::imu::sim::SimLis3mdl chip;
    g_kernel = FakeKernel{};
    g_kernel.chip = &chip;
    SpiRegisterBus bus(ap::kLis3mdlSpi, SpiSettings{}, &fake_spi_ioctl);
    bus.adopt(dev_null());
    drivers::imu::Lis3mdl drv(bus, tb);
    ASSERT_EQ(drv.init(), Status::kOk);
    EXPECT_EQ(chip.protocol_errors(), 0u);
    EXPECT_EQ(chip.peek(0x20), 0xFC);
    chip.push_sample(hips::Vec3(30.0, -10.0, -40.0));
    drivers::imu::Lis3mdlSample s;
    bool fresh = false;
    ASSERT_EQ(drv.read(s, fresh), Status::kOk);
    EXPECT_TRUE(fresh);
    EXPECT_NEAR(s.mag_ut.x(), 30.0, 100.0 / 6842.0);
  }
  {
    drivers::imu::sim::SimLsm6dsox chip;
    g_kernel = FakeKernel{};
    g_kernel.chip = &chip;
    SpiRegisterBus bus(ap::kLsm6dsoxSpi, SpiSettings{}, &fake_spi_ioctl);
    bus.adopt(dev_null());
    drivers::imu::Lsm6dsoxConfig cfg;
    cfg.spi_only = true;
    drivers::imu::Lsm6dsox drv(bus, tb, cfg);
    ASSERT_EQ(drv.init(), Status::kOk);
    EXPECT_EQ(chip.peek(0x13), 0x0C);  // DRDY_MASK | I2C_disable
    EXPECT_EQ(chip.protocol_errors(), 0u);
  }
}

TEST(SpiRegisterBus, ShortTransferIsAnIoError) {
  drivers::imu::sim::SimLsm6dsox chip;
  g_kernel = FakeKernel{};
  g_kernel.chip = &chip;
  chip.fail_everything();
  SpiRegisterBus bus(ap::kLsm6dsoxSpi, SpiSettings{}, &fake_spi_ioctl);
  bus.adopt(dev_null());
  uint8_t v = 0;
  EXPECT_EQ(bus.read(0x0F, &v, 1), Status::kIoError);
  EXPECT_EQ(bus.stats().errors, 1u);
  EXPECT_EQ(SpiRegisterBus(ap::kLsm6dsoxSpi).open("/nonexistent/spidev9.9"), Status::kNotFound);
}

#if defined(HIPS_HAVE_GPIOD)
TEST(GpiodDataReady, MissingChipIsNotFoundAndAClosedLineIsNotReady) {
  GpiodDataReady line;
  EXPECT_EQ(line.wait(1).status, Status::kNotReady);
  EXPECT_EQ(line.open("hips-no-such-gpiochip", 17), Status::kNotFound);
  EXPECT_FALSE(line.is_open());
  EXPECT_EQ(line.wait(0).status, Status::kNotReady);
}
#endif

}  // namespace
}  // namespace hips::hal::linux_bus
