// The hidapi transport without hardware: opening fails cleanly, I/O reports kClosed, and a
// reader over it stays disconnected without crashing.
#include <gtest/gtest.h>

#include "drivers/rfid/reader_factory.hpp"
#include "hal/linux/serial/hidapi_stream.hpp"

namespace hips::drivers::rfid {
namespace {

TEST(HidapiStream, AbsentDeviceFailsCleanly) {
  hal::HidSettings hs;
  hs.vid = 0xFFFE;  // no such device here
  hs.pid = 0xFFFE;
  hal::HidapiStream s(hs);
  EXPECT_FALSE(s.reopen());
  EXPECT_NE(std::string(s.last_error()), "");
  EXPECT_FALSE(s.is_open());
  uint8_t b[64] = {};
  EXPECT_EQ(s.read(b, sizeof b, 10).status, hal::IoStatus::kClosed);
  EXPECT_EQ(s.write(b, sizeof b).status, hal::IoStatus::kClosed);
  hs.vid = 0;
  hs.path = "/dev/hidraw-does-not-exist";
  hal::HidapiStream p(hs);
  EXPECT_FALSE(p.reopen());
  EXPECT_NE(std::string(p.last_error()).find("hidraw-does-not-exist"), std::string::npos);
  hal::HidapiStream none(hal::HidSettings{});
  EXPECT_FALSE(none.reopen());
}

TEST(HidapiStream, ReaderOverAnAbsentDeviceBacksOff) {
  hal::HidSettings hs;
  hs.vid = 0xFFFE;
  hs.pid = 0xFFFE;
  ReaderSettings rs;
  rs.protocol = "hid";
  rs.timing.backoff_min_us = 1000;
  rs.timing.backoff_max_us = 8000;
  rs.timing.io_timeout_ms = 0;  // fake clock: do not sleep
  std::string error;
  int64_t t = 0;
  auto reader = make_tag_reader(
      rs, std::make_unique<hal::HidapiStream>(hs), [&t] { return t; }, error);
  ASSERT_TRUE(reader) << error;
  for (t = 0; t < 100'000; t += 500) reader->service(t);
  const ReaderHealth h = reader->health();
  EXPECT_TRUE(h.disconnected);
  EXPECT_EQ(h.connects, 0u);
  // Attempts at 0, 1, 3, 7, 15, then every 8 ms: about 15, not 200.
  EXPECT_GE(h.open_failures, 8u);
  EXPECT_LE(h.open_failures, 20u);
  TagRead r;
  EXPECT_FALSE(reader->poll(r));
}

}  // namespace
}  // namespace hips::drivers::rfid
