// Factory: protocol names and configuration errors that name the field.
#include <gtest/gtest.h>

#include "drivers/rfid/reader_factory.hpp"

namespace hips::readers {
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

}  // namespace
}  // namespace hips::readers
