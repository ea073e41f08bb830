// tags.csv parsing (docs/formats.md section 2): column order, lobes, geodetic form, errors.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

#include "firmware/rfid/tag_map.hpp"
#include "tests/rfid/rfid_test_util.hpp"
#include "tests/support/scratch.hpp"

namespace hips::rfid {
namespace {

Epc epc(const char* s) {
  Epc e;
  e.assign(s);
  return e;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string joined(const std::vector<std::string>& v) {
  std::string o;
  for (const auto& s : v) o += s + "\n";
  return o;
}

TEST(TagMap, ParsesTheFormatsExampleAndItsLobe) {
  TagMap m;
  std::string err;
  ASSERT_TRUE(
      parse_tag_map("epc,x,y,z,facing_deg,range_m,accuracy_m\n"
                    "E200000000C0000000000001,-1.25,-1.25,1.0,45,2.5,\n",
                    "tags.csv", m, &err))
      << err;
  ASSERT_EQ(m.size(), 1u);
  const Tag* t = m.find(epc("E200000000C0000000000001"));
  ASSERT_NE(t, nullptr);
  EXPECT_FALSE(t->omni);
  EXPECT_DOUBLE_EQ(t->pos.z(), 1.0);
  EXPECT_DOUBLE_EQ(t->range_m, 2.5);
  EXPECT_DOUBLE_EQ(t->accuracy_m, 1.25);     // default r/2
  EXPECT_DOUBLE_EQ(t->lobe_radius_m, 1.25);  // r/2
  // Centre r/2 = 1.25 m in front along 45 deg (CCW from +x): towards the origin.
  const double c = -1.25 + 1.25 * std::sqrt(0.5);
  EXPECT_NEAR(t->lobe_centre.x(), c, 1e-12);
  EXPECT_NEAR(t->lobe_centre.y(), c, 1e-12);
}

TEST(TagMap, AnyColumnOrderOmnidirectionalAndExtraColumns) {
  TagMap m;
  std::string err;
  std::vector<std::string> warn;
  ASSERT_TRUE(
      parse_tag_map("# a comment\n"
                    "Range_M , note, y, EPC, x, accuracy_m, facing_deg\r\n"
                    "3.0,lobby,2.0,e2000000000000000000000a,1.0,0.4,\r\n"
                    "\n"
                    "2.0,stairs,0,E20000000000000000000002,5,,90\n",
                    "map.csv", m, &err, &warn))
      << err;
  EXPECT_TRUE(warn.empty()) << joined(warn);
  ASSERT_EQ(m.size(), 2u);
  const Tag* a = m.find(epc("E2000000000000000000000A"));  // stored upper-case
  ASSERT_NE(a, nullptr);
  EXPECT_TRUE(a->omni);
  EXPECT_EQ(a->line, 3);
  EXPECT_DOUBLE_EQ(a->lobe_radius_m, 3.0);  // omni: radius r at the tag
  EXPECT_DOUBLE_EQ(a->lobe_centre.x(), 1.0);
  EXPECT_DOUBLE_EQ(a->lobe_centre.y(), 2.0);
  EXPECT_DOUBLE_EQ(a->accuracy_m, 0.4);
  const Tag* b = m.find(epc("E20000000000000000000002"));
  ASSERT_NE(b, nullptr);
  EXPECT_FALSE(b->omni);
  EXPECT_NEAR(b->lobe_centre.x(), 5.0, 1e-12);
  EXPECT_NEAR(b->lobe_centre.y(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(b->accuracy_m, 1.0);
  EXPECT_EQ(m.index_of(epc("E2000000000000000000FFFF")), -1);
  EXPECT_EQ(m.find(epc("E2000000000000000000FFFF")), nullptr);
}

TEST(TagMap, GeodeticFormUsesTheOriginExactly) {
  TagMap m;
  std::string err;
  ASSERT_TRUE(
      parse_tag_map("# origin: 45.0,10.0,100\n"
                    "epc,lat_deg,lon_deg,alt_m,facing_deg,range_m\n"
                    "AA01,45.0,10.0,100,,2.5\n"
                    "AA02,45.0001,10.0,,,2.5\n"
                    "AA03,45.0,10.0001,101,0,2.5\n",
                    "geo.csv", m, &err))
      << err;
  ASSERT_EQ(m.size(), 3u);
  EXPECT_TRUE(m.has_origin());
  const Vec3 p1 = m.find(epc("AA01"))->pos;
  EXPECT_NEAR(p1.norm(), 0.0, 1e-6);
  const Vec3 p2 = m.find(epc("AA02"))->pos;
  const Vec3 g2 = base::geodetic_to_enu({45.0001, 10.0, 100.0}, {45.0, 10.0, 100.0});
  EXPECT_NEAR((p2 - g2).norm(), 0.0, 1e-9);
  EXPECT_NEAR(p2.y(), 11.1132, 0.002);  // 0.0001 deg of latitude at 45 deg
  const Vec3 p3 = m.find(epc("AA03"))->pos;
  EXPECT_NEAR(p3.x(), 7.8847, 0.002);
  EXPECT_NEAR(p3.z(), 1.0, 1e-3);
  EXPECT_NEAR(m.find(epc("AA03"))->lobe_centre.x(), p3.x() + 1.25, 1e-9);
}

TEST(TagMap, BadFieldNamesFileLineAndFieldAndSkipsTheRow) {
  TagMap m;
  std::string err;
  std::vector<std::string> warn;
  ASSERT_TRUE(
      parse_tag_map("epc,x,y,facing_deg,range_m,accuracy_m\n"
                    "AA01,0,0,,2.5,\n"
                    "AA02,1,2,,abc,\n"
                    "AA03,1,nan,,2.5,\n"
                    "AA04,1,2,,-1,\n"
                    "AA05,1,2,,2,0\n"
                    "XYZ!,1,2,,2,\n"
                    "AA07,1,2,,2,,extra\n"
                    "AA08,1,,,2,\n"
                    "AA09,1,2,north,2,\n",
                    "tags.csv", m, &err, &warn))
      << err;
  EXPECT_EQ(m.size(), 1u);
  const std::string w = joined(warn);
  ASSERT_EQ(warn.size(), 8u) << w;
  EXPECT_TRUE(contains(warn[0], "tags.csv:3:range_m: 'abc' is not a finite number")) << w;
  EXPECT_TRUE(contains(warn[1], "tags.csv:4:y:")) << w;
  EXPECT_TRUE(contains(warn[2], "tags.csv:5:range_m: must be > 0")) << w;
  EXPECT_TRUE(contains(warn[3], "tags.csv:6:accuracy_m:")) << w;
  EXPECT_TRUE(contains(warn[4], "tags.csv:7:epc:")) << w;
  EXPECT_TRUE(contains(warn[5], "tags.csv:8: expected 6 fields, found 7")) << w;
  EXPECT_TRUE(contains(warn[6], "tags.csv:9:y: empty")) << w;
  EXPECT_TRUE(contains(warn[7], "tags.csv:10:facing_deg: 'north'")) << w;
}

TEST(TagMap, HeaderErrorsAreFatalAndNameTheLine) {
  TagMap m;
  std::string err;
  EXPECT_FALSE(parse_tag_map("# c\nepc,x,y,facing_deg\nAA01,0,0,\n", "t.csv", m, &err));
  EXPECT_TRUE(contains(err, "t.csv:2:range_m: required column missing")) << err;
  EXPECT_FALSE(parse_tag_map("x,y,range_m\n0,0,2\n", "t.csv", m, &err));
  EXPECT_TRUE(contains(err, "t.csv:1:epc:")) << err;
  EXPECT_FALSE(parse_tag_map("epc,x,range_m\nAA,0,2\n", "t.csv", m, &err));
  EXPECT_TRUE(contains(err, "t.csv:1:y:")) << err;
  EXPECT_FALSE(parse_tag_map("epc,x,y,lat_deg,lon_deg,range_m\n", "t.csv", m, &err));
  EXPECT_TRUE(contains(err, "both x,y and lat_deg,lon_deg")) << err;
  EXPECT_FALSE(parse_tag_map("epc,x,x,y,range_m\n", "t.csv", m, &err));
  EXPECT_TRUE(contains(err, "t.csv:1:x: column named twice")) << err;
  EXPECT_FALSE(parse_tag_map("epc,lat_deg,lon_deg,range_m\nAA,45,10,2\n", "t.csv", m, &err));
  EXPECT_TRUE(contains(err, "# origin:")) << err;
  EXPECT_FALSE(parse_tag_map("# origin: 45;10\nepc,lat_deg,lon_deg,range_m\n", "t.csv", m, &err));
  EXPECT_TRUE(contains(err, "t.csv:1:origin:")) << err;
  EXPECT_FALSE(parse_tag_map("", "t.csv", m, &err));
  EXPECT_TRUE(contains(err, "no header")) << err;
}

TEST(TagMap, DuplicateEpcIsAnErrorNamingBothLines) {
  TagMap m;
  std::string err;
  EXPECT_FALSE(
      parse_tag_map("epc,x,y,range_m\nAA01,0,0,2\nBB02,1,1,2\naa01,5,5,2\n", "d.csv", m, &err));
  EXPECT_TRUE(contains(err, "d.csv:4:epc: duplicate EPC AA01 (first at line 2)")) << err;
  EXPECT_TRUE(m.empty());  // the output is untouched on failure
}

TEST(TagMap, NoValidTagIsAnError) {
  TagMap m;
  std::string err;
  EXPECT_FALSE(parse_tag_map("epc,x,y,range_m\n", "e.csv", m, &err));
  EXPECT_TRUE(contains(err, "e.csv: no valid tag")) << err;
  EXPECT_FALSE(parse_tag_map("epc,x,y,range_m\nAA01,0,0,zero\n", "e.csv", m, &err));
  EXPECT_TRUE(contains(err, "no valid tag (1 rows rejected; first: e.csv:2:range_m:")) << err;
}

TEST(TagMap, LoadsFromFileAndReportsMissingFile) {
  const std::string path = std::string(HIPS_BINARY_DIR) + "/test_rfid_tags.csv";
  {
    std::ofstream f(path);
    f << "epc,x,y,z,facing_deg,range_m,accuracy_m\n"
      << "E200000000C0000000000001,-1.25,-1.25,1.0,45,2.5,\n"
      << "E200000000C0000000000002,10,0,1.0,180,2.5,0.8\n";
  }
  TagMap m;
  std::string err;
  ASSERT_TRUE(load_tag_map(path, m, &err)) << err;
  EXPECT_EQ(m.size(), 2u);
  EXPECT_DOUBLE_EQ(m.find(epc("E200000000C0000000000002"))->accuracy_m, 0.8);
  EXPECT_FALSE(load_tag_map(path + ".missing", m, &err));
  EXPECT_TRUE(contains(err, "test_rfid_tags.csv.missing: cannot open")) << err;
}

TEST(TagMap, LookupOverManyTagsIsExact) {
  std::vector<Tag> tags;
  for (int i = 0; i < 300; ++i) {
    char hex[9];
    std::snprintf(hex, sizeof hex, "%08X", static_cast<unsigned>(i * 7919));
    tags.push_back(make_tag(hex, i, -i, test::kOmni, 2.0));
  }
  TagMap m;
  std::string err;
  ASSERT_TRUE(m.assign(tags, &err)) << err;
  for (const Tag& t : tags) {
    const Tag* f = m.find(t.epc.unpacked());
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->pos, t.pos);
  }
}

TEST(TagMap, OriginMayFollowTheHeaderAndOneOriginOnly) {
  TagMap m;
  std::string err;
  ASSERT_TRUE(parse_tag_map("epc,lat_deg,lon_deg,range_m\nAA01,0,0.001,2\n# origin: 0,0\n", "o.csv",
                            m, &err))
      << err;
  EXPECT_NEAR(m.find(epc("AA01"))->pos.x(), 111.3195, 1e-3);  // a * sin(0.001 deg)
  EXPECT_FALSE(parse_tag_map("# origin: 0,0\n# origin: 1,1\nepc,x,y,range_m\n", "o.csv", m, &err));
  EXPECT_TRUE(contains(err, "o.csv:2:origin: second origin (first at line 1)")) << err;
}

std::string scratch_file(const std::string& name) {
  return hips::test::scratch_path("tags_" + name);
}

TEST(TagMap, AByteOrderMarkIsAccepted) {
  TagMap m;
  std::string err;
  ASSERT_TRUE(
      parse_tag_map("\xEF\xBB\xBF"
                    "epc,x,y,range_m\nAA01,1,2,2.5\n",
                    "bom.csv", m, &err))
      << err;
  ASSERT_EQ(m.size(), 1u);
  const std::string path = scratch_file("bom.csv");
  std::ofstream(path, std::ios::binary)
      << "\xEF\xBB\xBF# origin: 45,10,0\nepc,lat_deg,lon_deg,range_m\n"
         "AA01,45,10,2\n";
  ASSERT_TRUE(load_tag_map(path, m, &err)) << err;
  EXPECT_TRUE(m.has_origin());
}

TEST(TagMap, OnlyRegularFilesOfBoundedSizeAreRead) {
  TagMap m;
  std::string err;
  // A device and a pipe: refused at once, never read (a FIFO without a writer would block).
  EXPECT_FALSE(load_tag_map("/dev/zero", m, &err));
  EXPECT_TRUE(contains(err, "/dev/zero: not a regular file")) << err;
  const std::string fifo = scratch_file("fifo");
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_FALSE(load_tag_map(fifo, m, &err));
  EXPECT_TRUE(contains(err, "not a regular file")) << err;
  ::unlink(fifo.c_str());
  // A sparse 300 MiB file: refused by its size, before reading.
  const std::string big = scratch_file("big.csv");
  { std::ofstream(big, std::ios::binary) << "epc,x,y,range_m\n"; }
  ASSERT_EQ(::truncate(big.c_str(), off_t{300} << 20), 0);
  EXPECT_FALSE(load_tag_map(big, m, &err));
  EXPECT_TRUE(contains(err, "larger than the 256 MiB")) << err;
  ::unlink(big.c_str());
}

TEST(TagMap, OverlongLinesAndFieldsAreCutInMessages) {
  const std::string junk(100000, '7');
  for (const bool from_file : {false, true}) {
    const std::string text = "epc,x,y,range_m\nAA01,1,2,2\n" + std::string("AA02,1,") + junk +
                             ",2\nAA03," + std::string(3000, '9') + "x,2,2\nAA04,3,4,2\n";
    TagMap m;
    std::string err;
    std::vector<std::string> warn;
    bool ok = false;
    if (from_file) {
      const std::string path = scratch_file("long.csv");
      std::ofstream(path, std::ios::binary) << text;
      ok = load_tag_map(path, m, &err, &warn);
    } else {
      ok = parse_tag_map(text, "long.csv", m, &err, &warn);
    }
    ASSERT_TRUE(ok) << err;
    EXPECT_EQ(m.size(), 2u);
    ASSERT_EQ(warn.size(), 2u) << joined(warn);
    EXPECT_TRUE(contains(warn[0], "long.csv:3: line longer than 4096 characters")) << warn[0];
    EXPECT_TRUE(contains(warn[1], "long.csv:4:x: '9999")) << warn[1];
    for (const auto& w : warn) EXPECT_LT(w.size(), 200u) << w;
    // Before the header an overlong line is fatal: this is no tag map.
    EXPECT_FALSE(parse_tag_map(junk + "\n", "j.csv", m, &err));
    EXPECT_TRUE(contains(err, "j.csv:1: line longer than 4096 characters, not a tag map")) << err;
  }
  TagMap m;
  std::string err;
  EXPECT_FALSE(parse_tag_map("# origin: " + junk + "\n", "o.csv", m, &err));
  EXPECT_LT(err.size(), 200u) << err;
}

TEST(TagMap, PositionsAndSigmasOutsideABuildingFrameAreRefused) {
  TagMap m;
  std::string err;
  std::vector<std::string> warn;
  ASSERT_TRUE(
      parse_tag_map("epc,x,y,z,range_m,accuracy_m\n"
                    "AA01,99999,-99999,999,2,9999\n"  // line 2: inside, kept
                    "AA02,100001,0,0,2,\n"            // x
                    "AA03,0,-1e300,0,2,\n"            // y
                    "AA04,0,0,1001,2,\n"              // z
                    "AA05,0,0,0,10001,\n"             // range
                    "AA06,0,0,0,2,1e308\n",           // accuracy
                    "f.csv", m, &err, &warn))
      << err;
  EXPECT_EQ(m.size(), 1u);
  ASSERT_EQ(warn.size(), 5u) << joined(warn);
  EXPECT_TRUE(contains(warn[0], "f.csv:3:x: more than 100 km")) << warn[0];
  EXPECT_TRUE(contains(warn[1], "f.csv:4:y: more than 100 km")) << warn[1];
  EXPECT_TRUE(contains(warn[2], "f.csv:5:z: more than 1 km")) << warn[2];
  EXPECT_TRUE(contains(warn[3], "f.csv:6:range_m: beyond 10 km")) << warn[3];
  EXPECT_TRUE(contains(warn[4], "f.csv:7:accuracy_m: beyond 10 km")) << warn[4];
  warn.clear();
  ASSERT_TRUE(
      parse_tag_map("# origin: 45,10,0\nepc,lat_deg,lon_deg,alt_m,range_m\n"
                    "AA01,45.001,10,0,2\nAA02,46,10,0,2\nAA03,45,10,5000,2\n",
                    "g.csv", m, &err, &warn))
      << err;
  EXPECT_EQ(m.size(), 1u);
  ASSERT_EQ(warn.size(), 2u) << joined(warn);
  EXPECT_TRUE(contains(warn[0], "g.csv:4:lat_deg: more than 100 km")) << warn[0];
  EXPECT_TRUE(contains(warn[1], "g.csv:5:alt_m: more than 1 km")) << warn[1];
}

TEST(TagMap, SortsManyTagsInPlaceKeepingEachTagWhole) {
  std::vector<Tag> tags;
  for (int i = 0; i < 5000; ++i) {
    char hex[9];
    std::snprintf(hex, sizeof hex, "%08X", (static_cast<unsigned>(i) * 2654435761u) >> 3);
    tags.push_back(make_tag(hex, i, 2 * i, test::kOmni, 1.0 + i % 7));
    tags.back().line = i + 2;
  }
  TagMap m;
  std::string err;
  ASSERT_TRUE(m.assign(tags, &err)) << err;
  for (std::size_t i = 1; i < m.size(); ++i)
    EXPECT_LT(m.tag(i - 1).epc.unpacked().view(), m.tag(i).epc.unpacked().view());
  for (const Tag& t : tags) {
    const Tag* f = m.find(t.epc.unpacked());
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->line, t.line);
    EXPECT_EQ(f->pos, t.pos);
    EXPECT_EQ(f->range_m, t.range_m);
  }
}

TEST(TagMap, SortsTagsSharingALongPrefixAsTheHexText) {
  // A site's tags share the maker's header and a series (the sort key then starts after it);
  // some EPCs end right at that prefix or just after it (padded with '0': ties with longer
  // ones that continue in zeros), most are longer, odd lengths too.
  std::mt19937 rng(16);
  std::vector<std::string> texts;
  const std::string prefix = "E2000000000000000000";
  for (const char* tail : {"", "0", "00", "000", "1", "F", "0F"}) texts.push_back(prefix + tail);
  for (int i = 0; i < 3000; ++i) {
    std::string t = prefix;
    const std::size_t extra = 1 + rng() % 30;
    for (std::size_t k = 0; k < extra; ++k) t += "0123456789ABCDEF"[rng() % 16];
    if (std::find(texts.begin(), texts.end(), t) == texts.end()) texts.push_back(t);
  }
  std::vector<Tag> tags;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    tags.push_back(make_tag(texts[i], static_cast<double>(i), 0.0, test::kOmni, 1.0));
    tags.back().line = static_cast<int>(i) + 2;
  }
  TagMap m;
  std::string err;
  ASSERT_TRUE(m.assign(tags, &err)) << err;
  std::vector<std::string> want = texts;
  std::sort(want.begin(), want.end());
  ASSERT_EQ(m.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i)
    ASSERT_EQ(m.tag(i).epc.unpacked().view(), want[i]) << "at " << i;
  for (const Tag& t : tags) {
    const Tag* f = m.find(t.epc.unpacked());
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->line, t.line);
  }
}

TEST(PackedEpc, RoundTripsAndOrdersAsTheHexText) {
  // EPCs of every length 1..124 (odd ones end in half a byte), digits drawn so that long
  // common prefixes occur: the packed order must be the text order, equality exact.
  std::mt19937 rng(14);
  std::vector<std::string> texts;
  for (std::size_t len = 1; len <= Epc::kMaxHex; ++len) {
    for (int k = 0; k < 6; ++k) {
      std::string t;
      for (std::size_t i = 0; i < len; ++i) t += "0F8A"[rng() % 4];
      texts.push_back(t);
    }
  }
  texts.push_back(std::string(Epc::kMaxHex, 'F'));
  for (const std::string& a : texts) {
    PackedEpc pa;
    ASSERT_TRUE(pa.assign(a)) << a;
    ASSERT_EQ(pa.unpacked().view(), a);
    EXPECT_TRUE(pa == epc(a.c_str())) << a;
    for (int j = 0; j < 40; ++j) {
      const std::string& b = texts[rng() % texts.size()];
      PackedEpc pb;
      ASSERT_TRUE(pb.assign(b));
      const int want = a < b ? -1 : (a == b ? 0 : 1);
      const int got = pa.compare(pb), got_text = pa.compare(epc(b.c_str()));
      EXPECT_EQ((got > 0) - (got < 0), want) << a << " vs " << b;
      EXPECT_EQ((got_text > 0) - (got_text < 0), want) << a << " vs " << b;
      EXPECT_EQ(pa == pb, a == b) << a << " vs " << b;
    }
  }
  PackedEpc bad;
  EXPECT_FALSE(bad.assign("E20G"));
  EXPECT_EQ(bad.len, 0);
  EXPECT_FALSE(bad.assign(std::string(Epc::kMaxHex + 1, 'A')));
  EXPECT_TRUE(bad.assign("e2ab"));  // stored upper-case, as Epc
  EXPECT_EQ(bad.unpacked().view(), "E2AB");
}

TEST(TagMap, ATagIsAboutHalfTheSizeOfItsTextEpc) {
  // 1 M tags must fit in 200 MB (issue 14): the packed EPC keeps a tag at 144 bytes.
  std::printf("sizeof(Tag) = %zu, sizeof(PackedEpc) = %zu, sizeof(Epc) = %zu\n", sizeof(Tag),
              sizeof(PackedEpc), sizeof(Epc));
  EXPECT_LE(sizeof(Tag), 144u);
}

}  // namespace
}  // namespace hips::rfid
