// Factory: protocol names and configuration errors that name the field.
#include <gtest/gtest.h>

#include "drivers/rfid/reader_factory.hpp"
#include "hal/linux/serial/reader_stream.hpp"

namespace hips::drivers::rfid {
namespace {

TEST(ReaderFactory, KnowsEveryProtocolName) {
  for (const char* name : kProtocolNames) {
    ReaderSettings s;
    s.protocol = name;
    std::string error;
    auto codec = make_codec(s, error);
    ASSERT_TRUE(codec) << name << ": " << error;
    EXPECT_STREQ(codec->name(), name);
  }
}

TEST(ReaderFactory, BadSettingsGiveAnErrorNamingTheField) {
  std::string error;
  ReaderSettings s;
  s.protocol = "impinj-llrp";
  EXPECT_FALSE(make_codec(s, error));
  EXPECT_NE(error.find("rfid.protocol"), std::string::npos);
  s.protocol = "thingmagic";
  s.region = "mars";
  EXPECT_FALSE(make_codec(s, error));
  EXPECT_NE(error.find("rfid.region"), std::string::npos);
  s.region = "eu3";
  s.power_dbm = 40;
  EXPECT_FALSE(make_codec(s, error));
  EXPECT_NE(error.find("rfid.power_dbm"), std::string::npos);
  s.power_dbm = 27;
  EXPECT_TRUE(make_codec(s, error));
  s.protocol = "r2000";
  s.region = "eu3";
  EXPECT_FALSE(make_codec(s, error));
  s.region = "etsi";
  s.power_dbm = 26;
  s.antenna = 9;
  EXPECT_FALSE(make_codec(s, error));
  EXPECT_NE(error.find("rfid.antenna"), std::string::npos);
  s.protocol = "tsl";
  s.antenna = -1;
  EXPECT_FALSE(make_codec(s, error));  // region not settable
  EXPECT_FALSE(make_tag_reader(ReaderSettings{}, nullptr, nullptr, error));
  EXPECT_NE(error.find("stream"), std::string::npos);
}

TEST(ReaderStream, PicksTheTransportAndNamesBadFields) {
  std::string error;
  auto tty = hal::make_reader_stream("thingmagic", "/dev/ttyUSB7", 115200, error);
  ASSERT_TRUE(tty) << error;
  EXPECT_FALSE(tty->is_open());  // constructed, not opened
  EXPECT_FALSE(hal::make_reader_stream("r2000", "/dev/ttyUSB7", 12345, error));
  EXPECT_NE(error.find("rfid.baud"), std::string::npos);
  EXPECT_FALSE(hal::make_reader_stream("tsl", "", 115200, error));
  EXPECT_NE(error.find("rfid.device"), std::string::npos);
  auto hid = hal::make_reader_stream("hid", "0e6a:0317", 0, error);
#if defined(HIPS_TEST_HAVE_HIDAPI)
  ASSERT_TRUE(hid) << error;
  EXPECT_FALSE(hid->is_open());
  EXPECT_FALSE(hal::make_reader_stream("hid", "0e6a-0317", 0, error));
  EXPECT_NE(error.find("rfid.device"), std::string::npos);
#else
  (void)hid;
#endif
  // The whole chain: config values -> stream + reader; nothing is opened before service().
  ReaderSettings s;
  s.protocol = "thingmagic";
  auto reader = make_tag_reader(
      s, hal::make_reader_stream(s.protocol, "/nonexistent/tty", 115200, error),
      [] { return int64_t{0}; }, error);
  ASSERT_TRUE(reader) << error;
  EXPECT_TRUE(reader->health().disconnected);
}

}  // namespace
}  // namespace hips::drivers::rfid
