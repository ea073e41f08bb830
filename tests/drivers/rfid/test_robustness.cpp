// Parser robustness: garbage between frames, frames split at every byte, single-bit flips,
// wrong lengths. Every case must end with the good frames decoded and the bad ones counted.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>

#include "drivers/rfid/chafon.hpp"
#include "drivers/rfid/r2000.hpp"
#include "drivers/rfid/thingmagic.hpp"
#include "drivers/rfid/tsl.hpp"
#include "tests/drivers/rfid/sim_readers.hpp"
#include "tests/drivers/rfid/test_util.hpp"

namespace hips::drivers::rfid {
namespace {

using test::ascii;
using test::decode_all;
using test::hex;
using test::tags_of;

struct Frame {
  std::vector<uint8_t> bytes;
  std::string epc;
};

std::vector<uint8_t> epc_bytes(uint32_t k) {
  std::vector<uint8_t> e(12, 0);
  e[0] = 0xE2;
  e[1] = 0x80;
  for (int i = 0; i < 4; ++i)
    e[8 + static_cast<std::size_t>(i)] = static_cast<uint8_t>(k >> (24 - 8 * i));
  return e;
}

std::string epc_hex(const std::vector<uint8_t>& e) {
  Epc x;
  epc_from_bytes(e.data(), e.size(), x);
  return std::string(x.view());
}

// A streamed ThingMagic tag record (metadata 0x01FF) as the M6E Nano sends it.
Frame tm_tag(uint32_t k, int8_t rssi) {
  const auto epc = epc_bytes(k);
  std::vector<uint8_t> d = hex("10 00 1B 01 FF 01 01");
  d.push_back(static_cast<uint8_t>(rssi));
  const auto rest = hex("11 0E 16 40 00 00 01 27 00 00 05 00 00 0F 00 80 30 00");
  d.insert(d.end(), rest.begin(), rest.end());
  d.insert(d.end(), epc.begin(), epc.end());
  std::vector<uint8_t> pc_epc = hex("30 00");
  pc_epc.insert(pc_epc.end(), epc.begin(), epc.end());
  const uint16_t c = gen2_crc16(pc_epc.data(), pc_epc.size());
  d.push_back(static_cast<uint8_t>(c >> 8));
  d.push_back(static_cast<uint8_t>(c & 0xFF));
  std::vector<uint8_t> f(d.size() + 7);
  f.resize(tm::encode_response(0x22, 0, d.data(), d.size(), f.data(), f.size()));
  return {f, epc_hex(epc)};
}

Frame r2000_tag(uint32_t k, uint8_t rssi_raw) {
  const auto epc = epc_bytes(k);
  std::vector<uint8_t> d = {static_cast<uint8_t>((k % 50) << 2), 0x30, 0x00};
  d.insert(d.end(), epc.begin(), epc.end());
  d.push_back(rssi_raw);
  std::vector<uint8_t> f(d.size() + 5);
  f.resize(r2000::encode(1, 0x89, d.data(), d.size(), f.data(), f.size()));
  return {f, epc_hex(epc)};
}

// A Chafon UHFReader288 inventory frame: status 0x03, antenna bitmap, one tag with RSSI.
Frame chafon_tag(uint32_t k, uint8_t rssi_raw) {
  const auto epc = epc_bytes(k);
  std::vector<uint8_t> d = {0x03, static_cast<uint8_t>(1u << (k % 4)), 0x01,
                            static_cast<uint8_t>(epc.size())};
  d.insert(d.end(), epc.begin(), epc.end());
  d.push_back(rssi_raw);
  std::vector<uint8_t> f(d.size() + 5);
  f.resize(chafon::encode(0x00, 0x01, d.data(), d.size(), f.data(), f.size()));
  return {f, epc_hex(epc)};
}

struct Protocol {
  const char* name;
  std::function<std::unique_ptr<ReaderCodec>()> make;
  std::function<Frame(uint32_t)> frame;
  std::vector<Frame> real;    // captured vectors
  std::size_t len_index = 1;  // position of the length byte
};

std::vector<Protocol> protocols() {
  std::vector<Protocol> ps;
  ps.push_back(
      {"thingmagic",
       [] { return std::make_unique<tm::ThingMagicCodec>(); },
       [](uint32_t k) { return tm_tag(k, static_cast<int8_t>(-30 - static_cast<int>(k % 50))); },
       {{hex("FF 28 22 00 00 10 00 1B 01 FF 01 01 C4 11 0E 16 40 00 00 01 27 00 00 05 00 00 0F "
             "00 80 30 00 00 00 00 00 00 00 00 00 00 00 15 45 E9 4A 56 1D"),
         "000000000000000000001545"},
        {hex("ff0e210000e200322fe20df9311328b7e3d100aad0"), "E200322FE20DF9311328B7E3"}}});
  ps.push_back({"r2000",
                [] { return std::make_unique<r2000::R2000Codec>(); },
                [](uint32_t k) { return r2000_tag(k, static_cast<uint8_t>(0x30 + k % 40)); },
                {{hex("A0 13 01 89 04 30 00 E2 00 30 16 66 13 01 21 15 50 74 EF 45 BF"),
                  "E200301666130121155074EF"},
                 {hex("A0 13 01 89 8C 30 00 30 08 33 B2 DD D9 01 40 00 00 00 01 37 BB"),
                  "300833B2DDD9014000000001"},
                 {hex("A0 13 01 8B 10 30 00 30 09 66 37 81 DB 02 97 48 76 FC 6A 67 2B"),
                  "3009663781DB02974876FC6A"}}});
  ps.push_back({"chafon",
                [] { return std::make_unique<chafon::ChafonCodec>(); },
                [](uint32_t k) { return chafon_tag(k, static_cast<uint8_t>(0x40 + k % 30)); },
                {{hex("15 00 01 03 01 01 0C E2 80 68 94 00 00 50 0A 9D 22 98 C6 48 25 7E"),
                  "E28068940000500A9D2298C6"},
                 {hex("0D 00 01 03 01 01 04 11 10 01 BA 46 5D 27"), "111001BA"}},
                0});
  return ps;
}

std::vector<std::string> epcs(const std::vector<ReaderEvent>& evs) {
  std::vector<std::string> out;
  for (const auto& e : tags_of(evs)) out.emplace_back(e.tag.epc.view());
  return out;
}

TEST(ParserRobustness, EverySplitPointOfEveryFrame) {
  for (const Protocol& p : protocols()) {
    std::vector<Frame> frames = p.real;
    frames.push_back(p.frame(7));
    for (const Frame& f : frames) {
      for (std::size_t k = 1; k < f.bytes.size(); ++k) {
        auto codec = p.make();
        ReaderEvent ev;
        std::vector<ReaderEvent> evs;
        ASSERT_EQ(codec->feed(f.bytes.data(), k), k);
        while (codec->next(ev)) evs.push_back(ev);
        EXPECT_TRUE(evs.empty()) << p.name << " split " << k;  // nothing before the frame is whole
        ASSERT_EQ(codec->feed(f.bytes.data() + k, f.bytes.size() - k), f.bytes.size() - k);
        while (codec->next(ev)) evs.push_back(ev);
        ASSERT_EQ(evs.size(), 1u) << p.name << " split " << k;
        EXPECT_EQ(evs[0].tag.epc.view(), f.epc) << p.name << " split " << k;
      }
      auto codec = p.make();
      EXPECT_EQ(epcs(decode_all(*codec, f.bytes, 1, false)), std::vector<std::string>{f.epc})
          << p.name;
    }
  }
}

TEST(ParserRobustness, RandomGarbageBetweenFramesAndRandomReadSizes) {
  for (const Protocol& p : protocols()) {
    std::mt19937 rng(20261213);
    std::vector<uint8_t> stream;
    std::vector<std::string> want;
    const uint8_t sync = p.frame(0).bytes[0];
    for (uint32_t k = 0; k < 300; ++k) {
      const int garbage = static_cast<int>(rng() % 24);
      for (int g = 0; g < garbage; ++g) {
        // One byte in eight is the sync byte, so false frame starts are common.
        stream.push_back(rng() % 8 == 0 ? sync : static_cast<uint8_t>(rng()));
      }
      const Frame f = k % 10 == 0 ? p.real[k / 10 % p.real.size()] : p.frame(k);
      stream.insert(stream.end(), f.bytes.begin(), f.bytes.end());
      want.push_back(f.epc);
    }
    auto codec = p.make();
    std::vector<ReaderEvent> evs;
    ReaderEvent ev;
    std::size_t off = 0;
    while (off < stream.size()) {
      const std::size_t n = std::min<std::size_t>(1 + rng() % 64, stream.size() - off);
      std::size_t done = 0;
      while (done < n) {
        done += codec->feed(stream.data() + off + done, n - done);
        while (codec->next(ev)) evs.push_back(ev);
      }
      off += n;
    }
    codec->on_idle();
    while (codec->next(ev)) evs.push_back(ev);
    EXPECT_EQ(epcs(evs), want) << p.name;  // every frame, in order, and no phantom tag
    EXPECT_GT(codec->stats().resyncs, 200u) << p.name;
  }
}

TEST(ParserRobustness, SingleBitFlipIsRejectedAndTheNextFrameDecoded) {
  for (const Protocol& p : protocols()) {
    std::vector<Frame> frames = p.real;
    frames.push_back(p.frame(11));
    const Frame good = p.frame(12345);
    int rejected = 0;
    for (const Frame& f : frames) {
      for (std::size_t bit = 0; bit < f.bytes.size() * 8; ++bit) {
        std::vector<uint8_t> s = f.bytes;
        s[bit / 8] = static_cast<uint8_t>(s[bit / 8] ^ (1u << (bit % 8)));
        s.insert(s.end(), good.bytes.begin(), good.bytes.end());
        auto codec = p.make();
        const auto got = epcs(decode_all(*codec, s, 0, true));
        // The damaged frame yields nothing; the good one behind it is decoded.
        EXPECT_EQ(got, std::vector<std::string>{good.epc}) << p.name << " bit " << bit;
        const CodecStats& st = codec->stats();
        if (st.checksum_errors + st.length_errors + st.resyncs + st.bad_records > 0) ++rejected;
      }
      EXPECT_GT(rejected, 0);
    }
  }
}

TEST(ParserRobustness, WrongLengthFieldsDoNotSwallowTheNextFrame) {
  for (const Protocol& p : protocols()) {
    const Frame good = p.frame(99);
    for (int delta : {-3, -1, 1, 2, 40, 200}) {
      std::vector<uint8_t> bad = p.frame(5).bytes;
      bad[p.len_index] = static_cast<uint8_t>(bad[p.len_index] + delta);
      std::vector<uint8_t> s = bad;
      s.insert(s.end(), good.bytes.begin(), good.bytes.end());
      auto codec = p.make();
      EXPECT_EQ(epcs(decode_all(*codec, s, 5, true)), std::vector<std::string>{good.epc})
          << p.name << " delta " << delta;
    }
  }
}

TEST(ParserRobustness, TruncatedFrameAtAGapIsAbandonedOnIdle) {
  for (const Protocol& p : protocols()) {
    const Frame cut = p.frame(1);
    const Frame good = p.frame(2);
    auto codec = p.make();
    std::vector<uint8_t> s(cut.bytes.begin(),
                           cut.bytes.begin() + static_cast<long>(cut.bytes.size() / 2));
    auto evs = decode_all(*codec, s, 0, true);  // the reader went quiet mid-frame
    EXPECT_TRUE(evs.empty());
    EXPECT_EQ(epcs(decode_all(*codec, good.bytes, 0, false)), std::vector<std::string>{good.epc})
        << p.name;
  }
}

TEST(ParserRobustness, TslGarbageLinesSplitsAndFlips) {
  std::mt19937 rng(7);
  std::string text;
  std::vector<std::string> want;
  for (int k = 0; k < 200; ++k) {
    if (rng() % 3 == 0) {
      std::string g;
      for (int i = 0, n = static_cast<int>(rng() % 30); i < n; ++i) {
        char c = static_cast<char>(rng() % 256);
        if (c == '\n') c = 'x';
        g.push_back(c);
      }
      text +=
          g + "\r\n";  // noise is a line of its own: TSL has no checksum to resync inside a line
    }
    char epc[32];
    std::snprintf(epc, sizeof epc, "E28000000000%012X", static_cast<unsigned>(k * 7919));
    text += sim::tsl_record(epc, -(40 + k % 30));
    want.emplace_back(epc);
    if (k % 5 == 4) text += "OK:\r\n";
  }
  const auto data = ascii(text);
  for (std::size_t chunk : {std::size_t{1}, std::size_t{3}, std::size_t{17}, std::size_t{0}}) {
    tsl::TslCodec codec;
    EXPECT_EQ(epcs(decode_all(codec, data, chunk, true)), want) << "chunk " << chunk;
  }
  // Bit flips in one record never crash and never hide the record after it.
  const std::string rec = sim::tsl_record("000000000000000000001242", -61);
  const std::string next = sim::tsl_record("3034257BF7194E4000001A85", -50);
  for (std::size_t bit = 0; bit < rec.size() * 8; ++bit) {
    std::string s = rec;
    s[bit / 8] = static_cast<char>(s[bit / 8] ^ (1 << (bit % 8)));
    tsl::TslCodec codec;
    const auto got = epcs(decode_all(codec, ascii(s + next), 0, true));
    ASSERT_FALSE(got.empty()) << bit;
    EXPECT_EQ(got.back(), "3034257BF7194E4000001A85") << bit;
    // The damaged record is delivered only where the flip spared its EPC, PC and CRC.
    if (got.size() == 2) {
      EXPECT_EQ(got[0], "000000000000000000001242") << bit;
    }
  }
}

// Throughput on the build machine, printed for the report, not asserted (shared machines are
// noisy); the test checks that every frame of a long stream decodes.
TEST(ParserRobustness, ThroughputFigures) {
  for (const Protocol& p : protocols()) {
    std::vector<uint8_t> stream;
    const int kFrames = 20000;
    for (int k = 0; k < kFrames; ++k) {
      const Frame f = p.frame(static_cast<uint32_t>(k));
      stream.insert(stream.end(), f.bytes.begin(), f.bytes.end());
    }
    auto codec = p.make();
    ReaderEvent ev;
    int tags = 0;
    const auto t0 = std::chrono::steady_clock::now();
    std::size_t off = 0;
    while (off < stream.size()) {
      const std::size_t n = std::min<std::size_t>(256, stream.size() - off);
      std::size_t done = 0;
      while (done < n) {
        done += codec->feed(stream.data() + off + done, n - done);
        while (codec->next(ev)) tags += ev.kind == EventKind::kTag ? 1 : 0;
      }
      off += n;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(tags, kFrames);
    std::printf("[%s] %d tag frames (%zu bytes) in %.1f ms: %.0f frames/s, %.1f MB/s\n", p.name,
                kFrames, stream.size(), s * 1e3, kFrames / s,
                static_cast<double>(stream.size()) / s / 1e6);
  }
}

}  // namespace
}  // namespace hips::drivers::rfid
