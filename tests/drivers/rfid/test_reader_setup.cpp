// Reader set-up against simulated readers (sim_readers.hpp) on a virtual clock: ThingMagic
// region per module family, refused regions, firmware boot time, lost replies, baud probing;
// R2000 region read before it is written; TSL tag lines checked against PC and CRC.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "drivers/rfid/r2000.hpp"
#include "drivers/rfid/reader_factory.hpp"
#include "drivers/rfid/serial_tag_reader.hpp"
#include "drivers/rfid/thingmagic.hpp"
#include "drivers/rfid/tsl.hpp"
#include "tests/drivers/rfid/sim_readers.hpp"

namespace hips::drivers::rfid {
namespace {

// ---------------------------------------------------------------------------------------------
// ThingMagic module (vectors_thingmagic.md §1-§6, Mercury API's connect/boot behaviour).

/// Region codes a module family accepts: the M6e Nano user guide's regional table (NA2, NA3,
/// EU3, IN, KR2, PRC) and the open region; no NA 0x01, no EU 0x02.
const std::vector<uint8_t> kNanoTable = {0x0D, 0x0E, 0x08, 0x04, 0x09, 0x06, 0xFF};

class SimMercuryModule final : public sim::SimUart {
 public:
  struct Config {
    uint8_t hardware0 = 0x30;  ///< VERSION hardware[0]: 0x30 Nano
    std::vector<uint8_t> regions = kNanoTable;
    bool starts_in_bootloader = false;
    int64_t boot_us = 0;  ///< BOOT_FIRMWARE: time until the application answers
    int module_baud = 115200;
    uint8_t drop_first_reply_to = 0;  ///< op whose first reply is lost on the line (0: none)
  };
  SimMercuryModule(const int64_t* clock, int host_baud, Config cfg)
      : SimUart(clock, host_baud), cfg_(cfg) {
    line_baud_ = cfg.module_baud;
    in_bootloader_ = cfg.starts_in_bootloader;
  }

  std::array<int, 256> seen{};  ///< commands received (well-formed, at the module's rate), per op
  int region = -1;              ///< region set, -1 none
  int tags_sent = 0;
  int starts = 0;  ///< continuous reading started (0x2F option 01)

 protected:
  void on_host_bytes(const uint8_t* p, std::size_t n) override {
    rx_.insert(rx_.end(), p, p + n);
    for (;;) {
      const auto soh = std::find(rx_.begin(), rx_.end(), uint8_t{0xFF});
      rx_.erase(rx_.begin(), soh);
      if (rx_.size() < 5 || rx_.size() < rx_[1] + 5u) return;
      const std::size_t len = rx_[1] + 5u;
      const uint16_t c = sim::mercury_crc(rx_.data() + 1, len - 3);
      if (c != ((rx_[len - 2] << 8) | rx_[len - 1])) {
        rx_.erase(rx_.begin());
        continue;
      }
      const uint8_t op = rx_[2];
      const std::vector<uint8_t> data(rx_.begin() + 3, rx_.begin() + static_cast<long>(len - 2));
      rx_.erase(rx_.begin(), rx_.begin() + static_cast<long>(len));
      if (now() < booting_until_) continue;  // the application is still starting: deaf
      ++seen[op];
      command(op, data);
    }
  }

  void tick(int64_t t) override {
    if (!reading_ || t < next_tag_) return;
    next_tag_ = t + 20'000;
    reply(0x22, 0x0000, tag_record(static_cast<uint32_t>(tags_sent++)), 0);
  }

 private:
  void reply(uint8_t op, uint16_t status, const std::vector<uint8_t>& d, int64_t delay_us = 2'000) {
    std::vector<uint8_t> f = {0xFF, static_cast<uint8_t>(d.size()), op,
                              static_cast<uint8_t>(status >> 8), static_cast<uint8_t>(status)};
    f.insert(f.end(), d.begin(), d.end());
    const uint16_t c = sim::mercury_crc(f.data() + 1, f.size() - 1);
    f.push_back(static_cast<uint8_t>(c >> 8));
    f.push_back(static_cast<uint8_t>(c));
    if (op == cfg_.drop_first_reply_to && !dropped_) {
      dropped_ = true;
      return;
    }
    send(f, delay_us);
  }

  std::vector<uint8_t> version() const {
    return {0x14, 0x11, 0x11, 0x00, cfg_.hardware0, 0x00, 0x00, 0x01, 0x20, 0x24,
            0x09, 0x13, 0x01, 0x0B, 0x02,           0x05, 0x00, 0x00, 0x00, 0x10};
  }

  // Streamed tag record (§4): option 0x10, flags 001B, metadata 01FF, type 01, then the fields.
  static std::vector<uint8_t> tag_record(uint32_t k) {
    std::vector<uint8_t> d = {0x10, 0x00, 0x1B, 0x01, 0xFF, 0x01, 0x01, 0xC4,
                              0x11, 0x0E, 0x16, 0x40, 0x00, 0x00, 0x01, 0x27,
                              0x00, 0x00, 0x05, 0x00, 0x00, 0x0F, 0x00, 0x80};
    std::vector<uint8_t> pc_epc = {0x30, 0x00};
    const auto epc = sim::epc_number(k);
    pc_epc.insert(pc_epc.end(), epc.begin(), epc.end());
    const uint16_t tc = sim::gen2_crc(pc_epc);
    d.insert(d.end(), pc_epc.begin(), pc_epc.end());
    d.push_back(static_cast<uint8_t>(tc >> 8));
    d.push_back(static_cast<uint8_t>(tc));
    return d;
  }

  void command(uint8_t op, const std::vector<uint8_t>& d) {
    if (op == 0x03) return reply(op, 0, version());
    if (op == 0x0C) return reply(op, 0, {static_cast<uint8_t>(in_bootloader_ ? 0x01 : 0x02)});
    if (op == 0x04) {
      if (!in_bootloader_) return reply(op, 0x0101, {});
      in_bootloader_ = false;
      booting_until_ = now() + cfg_.boot_us;
      return reply(op, 0, version(), cfg_.boot_us);
    }
    if (op == 0x06 && d.size() == 4) {  // answered at the old rate, then the module switches
      reply(op, 0, {});
      line_baud_ = static_cast<int>((uint32_t{d[0]} << 24) | (uint32_t{d[1]} << 16) |
                                    (uint32_t{d[2]} << 8) | d[3]);
      return;
    }
    if (in_bootloader_) return reply(op, 0x0101, {});  // tag commands need the application
    switch (op) {
      case 0x97:
        if (d.size() != 1 ||
            std::find(cfg_.regions.begin(), cfg_.regions.end(), d[0]) == cfg_.regions.end())
          return reply(op, 0x010B, {});  // invalid region
        region = d[0];
        return reply(op, 0, {});
      case 0x93:
      case 0x92:
      case 0x91:
      case 0x9A: return reply(op, 0, {});
      case 0x2F:
        if (d.size() >= 3 && d[2] == 0x01) {
          reading_ = true;
          ++starts;
          return reply(op, 0, {0x01, 0x22, 0x00, 0x00});
        }
        reading_ = false;
        return reply(op, 0, {0x00, 0x00, 0x02});
      default: return reply(op, 0x0101, {});
    }
  }

  Config cfg_;
  std::vector<uint8_t> rx_;
  bool in_bootloader_ = false;
  bool reading_ = false;
  bool dropped_ = false;
  int64_t booting_until_ = 0;
  int64_t next_tag_ = 0;
};

struct Outcome {
  std::vector<TagRead> reads;
  ReaderHealth health;
};

/// Services `reader` on the virtual clock for `duration_us` (1 ms steps), collecting reads.
Outcome run_for(SerialTagReader& reader, int64_t& t, int64_t duration_us) {
  Outcome r;
  const int64_t end = t + duration_us;
  for (; t < end; t += 1000) {
    reader.service(t);
    TagRead tr;
    while (reader.poll(tr)) r.reads.push_back(tr);
  }
  r.health = reader.health();
  return r;
}

ReaderTiming virtual_timing() {
  ReaderTiming timing;
  timing.io_timeout_ms = 0;  // virtual clock: never sleep
  return timing;
}

/// A simulated reader of type Sim and a SerialTagReader for `protocol` on the virtual clock t.
template <typename Sim>
struct Rig {
  int64_t t = 0;
  Sim* sim = nullptr;
  std::unique_ptr<SerialTagReader> reader;
  template <typename... SimArgs>
  Rig(const char* protocol, const std::string& region, SimArgs&&... sim_args) {
    ReaderSettings s;
    s.protocol = protocol;
    s.region = region;
    s.timing = virtual_timing();
    std::string err;
    auto codec = make_codec(s, err);
    EXPECT_TRUE(codec) << err;
    auto stream = std::make_unique<Sim>(&t, std::forward<SimArgs>(sim_args)...);
    sim = stream.get();
    reader = std::make_unique<SerialTagReader>(
        std::move(codec), std::move(stream), [this] { return t; }, s.timing);
  }
};
using TmRig = Rig<SimMercuryModule>;

// GIVEN an M6e Nano and region "eu" (0x02, which the Nano lacks) WHEN the driver connects
// THEN it sends no SET_REGION, reads nothing and reports an error naming eu3 (0x08).
TEST(ThingMagicSetup, NanoRefusesEuAndTheErrorNamesEu3) {
  TmRig rig("thingmagic", "eu", 115200, SimMercuryModule::Config{});
  const Outcome r = run_for(*rig.reader, rig.t, 3'000'000);
  EXPECT_TRUE(r.health.refused);
  EXPECT_TRUE(r.health.disconnected);
  const std::string err = r.health.error;
  EXPECT_NE(err.find("'eu' (0x02)"), std::string::npos) << err;
  EXPECT_NE(err.find("M6e Nano"), std::string::npos) << err;
  EXPECT_NE(err.find("'eu3' (0x08)"), std::string::npos) << err;
  EXPECT_EQ(rig.sim->seen[0x97], 0);  // no SET_REGION sent
  EXPECT_EQ(rig.sim->starts, 0);      // no reading started
  EXPECT_TRUE(r.reads.empty());
  std::printf("refusal: %s\n", err.c_str());
}

// GIVEN the same Nano and "eu3" THEN the region is set and tags arrive.
TEST(ThingMagicSetup, NanoWithEu3Reads) {
  TmRig rig("thingmagic", "eu3", 115200, SimMercuryModule::Config{});
  const Outcome r = run_for(*rig.reader, rig.t, 2'000'000);
  EXPECT_FALSE(r.health.refused);
  EXPECT_EQ(rig.sim->region, 0x08);
  EXPECT_GT(r.reads.size(), 40u);
  EXPECT_EQ(r.health.setup_errors, 0u);
}

// GIVEN a module of a family the table does not know (hardware 0x38) that refuses 0x02 with
// status 0x010B WHEN the driver connects THEN reading stops with the module's refusal.
TEST(ThingMagicSetup, RefusedSetRegionStopsReadingWithAClearError) {
  SimMercuryModule::Config cfg;
  cfg.hardware0 = 0x38;
  TmRig rig("thingmagic", "eu", 115200, cfg);
  const Outcome r = run_for(*rig.reader, rig.t, 3'000'000);
  EXPECT_EQ(rig.sim->seen[0x97], 1);
  EXPECT_TRUE(r.health.refused);
  const std::string err = r.health.error;
  EXPECT_NE(err.find("refused SET_REGION 'eu' (0x02)"), std::string::npos) << err;
  EXPECT_NE(err.find("0x010B"), std::string::npos) << err;
  EXPECT_EQ(rig.sim->starts, 0);
  EXPECT_TRUE(r.reads.empty());
  // It stays stopped: no reconnect loop hammering the module.
  const Outcome later = run_for(*rig.reader, rig.t, 5'000'000);
  EXPECT_EQ(rig.sim->seen[0x03], 1);
  EXPECT_TRUE(later.reads.empty());
}

// GIVEN a module in its bootloader whose application takes 900 ms to boot (deaf meanwhile)
// WHEN the driver connects THEN it waits for the boot and every later step succeeds.
TEST(ThingMagicSetup, WaitsForTheApplicationFirmwareToBoot) {
  SimMercuryModule::Config cfg;
  cfg.starts_in_bootloader = true;
  cfg.boot_us = 900'000;
  TmRig rig("thingmagic", "eu3", 115200, cfg);
  const Outcome r = run_for(*rig.reader, rig.t, 4'000'000);
  EXPECT_EQ(rig.sim->seen[0x04], 1);
  EXPECT_EQ(r.health.setup_errors, 0u);
  EXPECT_EQ(rig.sim->region, 0x08);
  EXPECT_GT(r.reads.size(), 50u);
}

// GIVEN a reply lost on the line WHEN the setup command is not answered THEN it is sent
// again and the setup completes without an error.
TEST(ThingMagicSetup, AnUnansweredSetupCommandIsRetried) {
  SimMercuryModule::Config cfg;
  cfg.drop_first_reply_to = 0x93;  // SET_TAG_PROTOCOL
  TmRig rig("thingmagic", "eu3", 115200, cfg);
  const Outcome r = run_for(*rig.reader, rig.t, 4'000'000);
  EXPECT_EQ(rig.sim->seen[0x93], 2);
  EXPECT_EQ(r.health.setup_errors, 0u);
  EXPECT_GT(r.reads.size(), 50u);
}

// GIVEN a module left at 9600 baud and a configuration of 115200 WHEN the driver connects
// THEN it probes 115200 (twice) then 9600, finds the module, brings it to 115200 and reads.
TEST(ThingMagicSetup, ModuleLeftAt9600IsFoundAndBroughtToTheConfiguredRate) {
  SimMercuryModule::Config cfg;
  cfg.module_baud = 9600;
  TmRig rig("thingmagic", "eu3", 115200, cfg);
  const Outcome r = run_for(*rig.reader, rig.t, 4'000'000);
  ASSERT_GE(rig.sim->host_rates.size(), 2u);
  EXPECT_EQ(rig.sim->host_rates[0], 9600);    // first rate after two probes at 115200
  EXPECT_EQ(rig.sim->host_rates[1], 115200);  // after the acknowledged SET_BAUD_RATE
  EXPECT_EQ(rig.sim->garbled_writes, 2);      // the two probes at 115200
  EXPECT_EQ(rig.sim->seen[0x06], 1);
  EXPECT_EQ(rig.reader->stream().baud(), 115200);
  EXPECT_EQ(r.health.connects, 1u);
  EXPECT_EQ(r.health.probe_timeouts, 2u);
  EXPECT_GT(r.reads.size(), 50u);
}

// GIVEN a module at 460800 (last in Mercury API's order) THEN it is still found.
TEST(ThingMagicSetup, EveryMercuryRateIsProbed) {
  SimMercuryModule::Config cfg;
  cfg.module_baud = 460800;
  TmRig rig("thingmagic", "", 115200, cfg);
  const Outcome r = run_for(*rig.reader, rig.t, 6'000'000);
  const std::vector<int> want = {9600, 921600, 19200, 38400, 57600, 230400, 460800, 115200};
  EXPECT_EQ(rig.sim->host_rates, want);
  EXPECT_EQ(r.health.connects, 1u);
  EXPECT_GT(r.reads.size(), 20u);
}

// ---------------------------------------------------------------------------------------------
// R2000 "A0" reader (vectors_second.md §1-§5): the frequency region lives in flash; 0x79 reads
// it (region, start index, end index), 0x78 writes it.

class SimR2000Reader final : public sim::SimUart {
 public:
  SimR2000Reader(const int64_t* clock, std::array<uint8_t, 3> flash_region)
      : SimUart(clock, 115200), flash_(flash_region) {}
  int flash_writes = 0;
  int inventories = 0;
  std::array<uint8_t, 3> flash() const { return flash_; }

 protected:
  void on_host_bytes(const uint8_t* p, std::size_t n) override {
    rx_.insert(rx_.end(), p, p + n);
    for (;;) {
      const auto head = std::find(rx_.begin(), rx_.end(), uint8_t{0xA0});
      rx_.erase(rx_.begin(), head);
      if (rx_.size() < 2 || rx_.size() < rx_[1] + 2u) return;
      const std::size_t len = rx_[1] + 2u;
      unsigned sum = 0;
      for (std::size_t i = 0; i < len; ++i) sum += rx_[i];  // CHECK makes the sum 0 mod 256
      if ((sum & 0xFF) != 0) {
        rx_.erase(rx_.begin());
        continue;
      }
      const uint8_t cmd = rx_[3];
      const std::vector<uint8_t> d(rx_.begin() + 4, rx_.begin() + static_cast<long>(len - 1));
      rx_.erase(rx_.begin(), rx_.begin() + static_cast<long>(len));
      command(cmd, d);
    }
  }

 private:
  void reply(uint8_t cmd, const std::vector<uint8_t>& d) {
    std::vector<uint8_t> f = {0xA0, static_cast<uint8_t>(d.size() + 3), 0x01, cmd};
    f.insert(f.end(), d.begin(), d.end());
    unsigned sum = 0;
    for (uint8_t b : f) sum += b;
    f.push_back(static_cast<uint8_t>((0x100 - (sum & 0xFF)) & 0xFF));
    send(f);
  }
  void command(uint8_t cmd, const std::vector<uint8_t>& d) {
    switch (cmd) {
      case 0x72: return reply(cmd, {0x01, 0x09});
      case 0x79: return reply(cmd, {flash_[0], flash_[1], flash_[2]});
      case 0x78:
        if (d.size() != 3) return reply(cmd, {0x41});
        ++flash_writes;
        flash_ = {d[0], d[1], d[2]};
        return reply(cmd, {0x10});
      case 0x89: {
        ++inventories;
        const auto epc = sim::epc_number(static_cast<uint32_t>(inventories));
        std::vector<uint8_t> tag = {0x04, 0x30, 0x00};
        tag.insert(tag.end(), epc.begin(), epc.end());
        tag.push_back(0x45);
        reply(cmd, tag);
        return reply(cmd, {0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01});
      }
      default: return reply(cmd, {0x10});
    }
  }
  std::array<uint8_t, 3> flash_;
  std::vector<uint8_t> rx_;
};

// GIVEN a reader whose flash already holds ETSI 865-868 MHz WHEN the driver connects with
// region "etsi" THEN no flash-writing 0x78 is sent and inventory runs.
TEST(R2000Setup, ReaderAlreadyInTheRegionGetsNoFlashWrite) {
  Rig<SimR2000Reader> rig("r2000", "etsi", std::array<uint8_t, 3>{0x02, 0x00, 0x06});
  const Outcome r = run_for(*rig.reader, rig.t, 500'000);
  EXPECT_EQ(rig.sim->flash_writes, 0);
  EXPECT_GT(r.reads.size(), 10u);
  EXPECT_EQ(r.health.setup_errors, 0u);
}

// GIVEN a reader in FCC WHEN the driver connects with "etsi" THEN the region is written once.
TEST(R2000Setup, ReaderInAnotherRegionIsWrittenOnce) {
  Rig<SimR2000Reader> rig("r2000", "etsi", std::array<uint8_t, 3>{0x01, 0x07, 0x3B});
  const Outcome r = run_for(*rig.reader, rig.t, 500'000);
  EXPECT_EQ(rig.sim->flash_writes, 1);
  EXPECT_EQ(rig.sim->flash(), (std::array<uint8_t, 3>{0x02, 0x00, 0x06}));
  EXPECT_GT(r.reads.size(), 10u);
}

// ---------------------------------------------------------------------------------------------
// TSL ASCII 2 reader (bluetooth_ascii.md): `.iv -n` sets parameters that persist, `.iv` runs one
// inventory and ends with OK:; -pc on / -c on add the PC word and the tag's CRC to each tag.

class SimTslReader final : public sim::SimUart {
 public:
  SimTslReader(const int64_t* clock, int tags, double flip_probability, uint32_t seed)
      : SimUart(clock, 115200), tags_(tags), flip_p_(flip_probability), rng_(seed) {}
  std::vector<std::string> sent;  ///< EPC of every tag reported, in order
  int damaged = 0;                ///< tag records sent with a flipped bit

 protected:
  void on_host_bytes(const uint8_t* p, std::size_t n) override {
    line_.append(reinterpret_cast<const char*>(p), n);
    std::size_t lf;
    while ((lf = line_.find("\r\n")) != std::string::npos) {
      const std::string cmd = line_.substr(0, lf);
      line_.erase(0, lf + 2);
      if (cmd.rfind(".iv", 0) != 0) {
        say("CS: " + cmd + "\r\nER: 001\r\n");
        continue;
      }
      if (cmd.find("-pc on") != std::string::npos) pc_ = true;
      if (cmd.find("-c on") != std::string::npos) crc_ = true;
      if (cmd.find("-n") != std::string::npos) {
        say("CS: " + cmd + "\r\nOK:\r\n");
        continue;
      }
      say("CS: " + cmd + "\r\n" + (next_ < tags_ ? tag_lines() : std::string()) + "OK:\r\n");
    }
  }

 private:
  void say(const std::string& text) { send(std::vector<uint8_t>(text.begin(), text.end()), 5'000); }

  std::string tag_lines() {
    const std::string epc = sim::hex_upper(sim::epc_number(static_cast<uint32_t>(7919 * next_++)));
    sent.push_back(epc);
    std::string rec = pc_ && crc_ ? sim::tsl_record(epc, -55) : "EP: " + epc + "\r\nRI: -55\r\n";
    if (std::uniform_real_distribution<double>(0, 1)(rng_) < flip_p_) {
      // One bit error on the radio link, anywhere in the tag's lines but its last CR LF.
      const std::size_t bit = rng_() % ((rec.size() - 2) * 8);
      rec[bit / 8] = static_cast<char>(rec[bit / 8] ^ (1 << (bit % 8)));
      ++damaged;
    }
    return rec;
  }

  int tags_;
  double flip_p_;
  std::mt19937 rng_;
  std::string line_;
  bool pc_ = false, crc_ = false;
  int next_ = 0;
};

struct TslTally {
  std::size_t delivered = 0;
  std::size_t wrong = 0;
  int damaged = 0;
};

TslTally run_tsl(bool check_epc, double flip_p) {
  int64_t t = 0;
  tsl::TslSettings ts;
  ts.check_epc = check_epc;
  auto stream = std::make_unique<SimTslReader>(&t, 50, flip_p, 20261217);
  SimTslReader* sim = stream.get();
  SerialTagReader reader(
      std::make_unique<tsl::TslCodec>(ts), std::move(stream), [&t] { return t; }, virtual_timing());
  const Outcome r = run_for(reader, t, 3'000'000);
  const std::set<std::string> sent(sim->sent.begin(), sim->sent.end());
  TslTally tally;
  tally.damaged = sim->damaged;
  for (const TagRead& tr : r.reads) {
    ++tally.delivered;
    if (sent.count(std::string(tr.epc.view())) == 0) ++tally.wrong;
  }
  EXPECT_EQ(sim->sent.size(), 50u);
  return tally;
}

// GIVEN 50 tag reports, about half of them with a bit error WHEN read with the PC/CRC check
// THEN no wrong EPC is delivered (and every clean report is).
TEST(TslSetup, BitErrorsInTagLinesDeliverNoWrongEpc) {
  const TslTally checked = run_tsl(true, 0.5);
  const TslTally unchecked = run_tsl(false, 0.5);
  std::printf(
      "TSL, 50 reports, %d with one flipped bit: checked %zu delivered, %zu wrong; "
      "unchecked %zu delivered, %zu wrong\n",
      checked.damaged, checked.delivered, checked.wrong, unchecked.delivered, unchecked.wrong);
  EXPECT_EQ(checked.wrong, 0u);
  EXPECT_GE(checked.delivered, static_cast<std::size_t>(50 - checked.damaged));
  EXPECT_GT(unchecked.wrong, 0u);  // the same stream without the check: what it prevents
}

}  // namespace
}  // namespace hips::drivers::rfid
