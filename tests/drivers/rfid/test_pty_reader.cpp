// The termios driver and SerialTagReader against a simulated reader on a pseudo-terminal: the
// simulator answers the start sequence and streams tag reports; then it hangs up mid-inventory
// and comes back as a new pty behind the same symlink, and the driver must reconnect.
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "tests/support/alloc_counter.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <mutex>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "drivers/rfid/chafon.hpp"
#include "drivers/rfid/r2000.hpp"
#include "drivers/rfid/reader_factory.hpp"
#include "drivers/rfid/serial_tag_reader.hpp"
#include "drivers/rfid/thingmagic.hpp"
#include "drivers/rfid/tsl.hpp"
#include "hal/linux/serial/termios_stream.hpp"
#include "tests/drivers/rfid/sim_readers.hpp"
#include "tests/drivers/rfid/test_util.hpp"

// Heap allocations of the calling thread while counting is switched on (to prove the reader's
// steady state allocates nothing per read).
namespace hips::drivers::rfid {
namespace {

using Clock = std::chrono::steady_clock;

int64_t now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch())
      .count();
}

constexpr int kNoRssi = -1000;  ///< Sent::rssi of a protocol that reports none

struct Sent {
  std::string epc;
  int rssi;
  int session;
};

/// What a simulated reader does with host bytes and with time. Runs on the simulator thread.
class Responder {
 public:
  virtual ~Responder() = default;
  /// Host bytes arrived; append replies to `out`.
  virtual void on_bytes(const uint8_t* p, std::size_t n, std::vector<uint8_t>& out) = 0;
  /// Called every few ms; append streamed frames to `out`, recording each tag in `sent`.
  virtual void tick(int64_t t_us, std::vector<uint8_t>& out, std::vector<Sent>& sent) = 0;
  /// A new connection (after a hang-up): forget the running inventory.
  virtual void new_session(int session) = 0;
  int probes = 0;  ///< probe commands answered
  int starts = 0;  ///< inventory starts seen
};

std::vector<uint8_t> epc_of(int session, int k) {
  std::vector<uint8_t> e = test::hex("E280 1160 6000 0000");
  e.push_back(static_cast<uint8_t>(session));
  e.push_back(0x00);
  e.push_back(static_cast<uint8_t>(k >> 8));
  e.push_back(static_cast<uint8_t>(k & 0xFF));
  return e;
}

std::string hex_of(const std::vector<uint8_t>& b) {
  Epc e;
  epc_from_bytes(b.data(), b.size(), e);
  return std::string(e.view());
}

/// ThingMagic M6E Nano: answers the setup, streams 0x22 records at `period` while reading.
class TmResponder final : public Responder {
 public:
  TmResponder(int per_session, int64_t period_us)
      : per_session_(per_session), period_us_(period_us) {}

  void on_bytes(const uint8_t* p, std::size_t n, std::vector<uint8_t>& out) override {
    rx_.insert(rx_.end(), p, p + n);
    for (;;) {
      std::size_t i = 0;
      while (i < rx_.size() && rx_[i] != 0xFF) ++i;
      rx_.erase(rx_.begin(), rx_.begin() + static_cast<long>(i));
      if (rx_.size() < 5 || rx_.size() < rx_[1] + 5u) return;
      const std::size_t len = rx_[1] + 5u;
      const uint16_t c = tm::crc(rx_.data() + 1, len - 3);
      if ((c >> 8) != rx_[len - 2] || (c & 0xFF) != rx_[len - 1]) {
        rx_.erase(rx_.begin());
        continue;
      }
      const uint8_t op = rx_[2];
      std::vector<uint8_t> data(rx_.begin() + 3, rx_.begin() + static_cast<long>(len - 2));
      rx_.erase(rx_.begin(), rx_.begin() + static_cast<long>(len));
      handle(op, data, out);
    }
  }

  void tick(int64_t t, std::vector<uint8_t>& out, std::vector<Sent>& sent) override {
    if (!streaming_) return;
    if (t - last_keepalive_ > 1'000'000) {
      last_keepalive_ = t;
      append(out, 0x22, tm::kStatusNoTagsFound, {});
    }
    if (count_ >= per_session_ || t < next_tag_) return;
    if (silent_after_ > 0 && count_ == silent_after_ && !went_silent_) {
      went_silent_ = true;  // the module stops its search without telling anyone
      streaming_ = false;
      return;
    }
    next_tag_ = t + period_us_;
    const auto epc = epc_of(session_, count_);
    const int rssi = -35 - (count_ % 40);
    std::vector<uint8_t> d = test::hex("10 00 1B 01 FF 01 01");
    d.push_back(static_cast<uint8_t>(static_cast<int8_t>(rssi)));
    const auto rest = test::hex("11 0E 16 40 00 00 01 27 00 00 05 00 00 0F 00 80 30 00");
    d.insert(d.end(), rest.begin(), rest.end());
    d.insert(d.end(), epc.begin(), epc.end());
    d.push_back(0x12);  // tag CRC: not checked by the host
    d.push_back(0x34);
    append(out, 0x22, 0, d);
    sent.push_back({hex_of(epc), rssi, session_});
    ++count_;
  }

  void new_session(int session) override {
    session_ = session;
    streaming_ = false;
    count_ = 0;
    rx_.clear();
  }

 private:
  static void append(std::vector<uint8_t>& out, uint8_t op, uint16_t status,
                     const std::vector<uint8_t>& d) {
    uint8_t f[300];
    const std::size_t n = tm::encode_response(op, status, d.data(), d.size(), f, sizeof f);
    out.insert(out.end(), f, f + n);
  }

  void handle(uint8_t op, const std::vector<uint8_t>& data, std::vector<uint8_t>& out) {
    switch (op) {
      case tm::kOpVersion: {
        ++probes;
        const auto v = test::hex(
            "ff 14 03 00 00 23 01 06 00 38 00 02 01 20 24 09 13 02 01 06 08 00 00 00 10 cb 65");
        out.insert(out.end(), v.begin(), v.end());
        break;
      }
      case tm::kOpGetCurrentProgram:
        append(out, op, 0, {0x02});  // application firmware running
        break;
      case tm::kOpMultiProtocolTagOp:
        if (data.size() >= 3 && data[2] == 0x01) {
          ++starts;
          streaming_ = true;
          const auto ack = test::hex("FF 04 2F 00 00 01 22 00 00 6D C3");
          out.insert(out.end(), ack.begin(), ack.end());
        } else {
          streaming_ = false;
          append(out, op, 0, {0x00, 0x00, 0x02});
        }
        break;
      default: append(out, op, 0, {}); break;
    }
  }

 public:
  int silent_after_ = 0;  ///< >0: stop streaming (no keep-alives either) after this many tags

 private:
  int per_session_;
  int64_t period_us_;
  std::vector<uint8_t> rx_;
  bool streaming_ = false;
  bool went_silent_ = false;
  int session_ = 0;
  int count_ = 0;
  int64_t next_tag_ = 0;
  int64_t last_keepalive_ = 0;
};

/// R2000: each 0x89 round reports up to `per_round` tags `period` apart, then the summary.
class R2000Responder final : public Responder {
 public:
  R2000Responder(int per_session, int per_round, int64_t period_us)
      : per_session_(per_session), per_round_(per_round), period_us_(period_us) {}

  void on_bytes(const uint8_t* p, std::size_t n, std::vector<uint8_t>& out) override {
    rx_.insert(rx_.end(), p, p + n);
    for (;;) {
      std::size_t i = 0;
      while (i < rx_.size() && rx_[i] != 0xA0) ++i;
      rx_.erase(rx_.begin(), rx_.begin() + static_cast<long>(i));
      if (rx_.size() < 2 || rx_.size() < rx_[1] + 2u) return;
      const std::size_t len = rx_[1] + 2u;
      unsigned sum = 0;
      for (std::size_t k = 0; k < len; ++k) sum += rx_[k];
      if ((sum & 0xFF) != 0) {
        rx_.erase(rx_.begin());
        continue;
      }
      const uint8_t cmd = rx_[3];
      rx_.erase(rx_.begin(), rx_.begin() + static_cast<long>(len));
      if (cmd == r2000::kCmdGetFirmwareVersion) {
        ++probes;
        append(out, cmd, {0x01, 0x09});
      } else if (cmd == r2000::kCmdRealTimeInventory) {
        ++starts;
        in_round_ = true;
        round_left_ = per_round_;
        round_tags_ = 0;
      } else {
        append(out, cmd, {r2000::kStatusSuccess});
      }
    }
  }

  void tick(int64_t t, std::vector<uint8_t>& out, std::vector<Sent>& sent) override {
    if (!in_round_ || t < next_) return;
    next_ = t + period_us_;
    if (round_left_ > 0 && count_ < per_session_) {
      --round_left_;
      ++round_tags_;
      const auto epc = epc_of(session_, count_);
      const uint8_t raw = static_cast<uint8_t>(0x30 + count_ % 40);
      std::vector<uint8_t> d = {static_cast<uint8_t>((count_ % 50) << 2), 0x30, 0x00};
      d.insert(d.end(), epc.begin(), epc.end());
      d.push_back(raw);
      append(out, r2000::kCmdRealTimeInventory, d);
      sent.push_back({hex_of(epc), r2000::rssi_dbm(raw), session_});
      ++count_;
      return;
    }
    in_round_ = false;
    append(out, r2000::kCmdRealTimeInventory,
           {0x00, 0x00, 0x10, 0x00, 0x00, 0x00, static_cast<uint8_t>(round_tags_)});
  }

  void new_session(int session) override {
    session_ = session;
    in_round_ = false;
    count_ = 0;
    rx_.clear();
  }

 private:
  static void append(std::vector<uint8_t>& out, uint8_t cmd, const std::vector<uint8_t>& d) {
    uint8_t f[300];
    const std::size_t n = r2000::encode(1, cmd, d.data(), d.size(), f, sizeof f);
    out.insert(out.end(), f, f + n);
  }
  int per_session_, per_round_;
  int64_t period_us_;
  std::vector<uint8_t> rx_;
  bool in_round_ = false;
  int round_left_ = 0, round_tags_ = 0, session_ = 0, count_ = 0;
  int64_t next_ = 0;
};

/// TSL: `.iv` answers with one EP:/RI: record per tick, then OK:.
class TslResponder final : public Responder {
 public:
  explicit TslResponder(int per_session) : per_session_(per_session) {}
  void on_bytes(const uint8_t* p, std::size_t n, std::vector<uint8_t>& out) override {
    line_.append(reinterpret_cast<const char*>(p), n);
    std::size_t lf;
    while ((lf = line_.find("\r\n")) != std::string::npos) {
      const std::string cmd = line_.substr(0, lf);
      line_.erase(0, lf + 2);
      const std::string echo = "CS: " + cmd + "\r\n";
      out.insert(out.end(), echo.begin(), echo.end());
      // -pc on / -c on add the PC and CRC lines to each tag (persisting when set with -n).
      if (cmd.rfind(".iv", 0) == 0 && cmd.find("-pc on") != std::string::npos &&
          cmd.find("-c on") != std::string::npos)
        checks_ = true;
      if (cmd.rfind(".iv -n", 0) == 0) {
        ++probes;
        const std::string ok = "OK:\r\n";
        out.insert(out.end(), ok.begin(), ok.end());
      } else if (cmd.rfind(".iv", 0) == 0) {
        ++starts;
        in_round_ = true;
      }
    }
  }
  void tick(int64_t t, std::vector<uint8_t>& out, std::vector<Sent>& sent) override {
    if (!in_round_ || t < next_) return;
    next_ = t + 20'000;
    std::string s;
    if (count_ < per_session_) {
      const std::string epc = hex_of(epc_of(session_, count_));
      const int rssi = -40 - count_ % 30;
      s = checks_ ? sim::tsl_record(epc, rssi)
                  : "EP: " + epc + "\r\nRI: " + std::to_string(rssi) + "\r\n";
      sent.push_back({epc, rssi, session_});
      ++count_;
    }
    s += "OK:\r\n";
    in_round_ = false;
    out.insert(out.end(), s.begin(), s.end());
  }
  void new_session(int session) override {
    session_ = session;
    in_round_ = false;
    count_ = 0;
    line_.clear();
  }

 private:
  int per_session_;
  std::string line_;
  bool checks_ = false;
  bool in_round_ = false;
  int session_ = 0, count_ = 0;
  int64_t next_ = 0;
};

/// Chafon UHFReader288 layout: each inventory poll answers with one 0x03 frame per tag (up to
/// `per_round`) and a final 0x01 frame without tags.
class ChafonResponder final : public Responder {
 public:
  ChafonResponder(int per_session, int per_round)
      : per_session_(per_session), per_round_(per_round) {}
  void on_bytes(const uint8_t* p, std::size_t n, std::vector<uint8_t>& out) override {
    rx_.insert(rx_.end(), p, p + n);
    while (!rx_.empty()) {
      const std::size_t len = rx_[0] + 1u;
      if (len < 5) {
        rx_.erase(rx_.begin());
        continue;
      }
      if (rx_.size() < len) return;
      const uint16_t c = chafon::crc(rx_.data(), len - 2);
      if ((c & 0xFF) != rx_[len - 2] || (c >> 8) != rx_[len - 1]) {
        rx_.erase(rx_.begin());
        continue;
      }
      const uint8_t cmd = rx_[2];
      rx_.erase(rx_.begin(), rx_.begin() + static_cast<long>(len));
      if (cmd == chafon::kCmdGetReaderInfo) {
        ++probes;
        append(out, cmd, 0x00, {0x03, 0x01, 0x09, 0x00, 0x0A, 0x00, 0x1E, 0x00});
      } else if (cmd == chafon::kCmdInventory) {
        ++starts;
        in_round_ = true;
        round_left_ = per_round_;
      }
    }
  }
  void tick(int64_t t, std::vector<uint8_t>& out, std::vector<Sent>& sent) override {
    if (!in_round_ || t < next_) return;
    next_ = t + 15'000;
    if (round_left_ > 0 && count_ < per_session_) {
      --round_left_;
      const auto epc = epc_of(session_, count_);
      std::vector<uint8_t> d = {0x01, 0x01, static_cast<uint8_t>(epc.size())};
      d.insert(d.end(), epc.begin(), epc.end());
      d.push_back(static_cast<uint8_t>(0x40 + count_ % 20));
      append(out, chafon::kCmdInventory, chafon::kStatusMoreFrames, d);
      sent.push_back({hex_of(epc), kNoRssi, session_});
      ++count_;
      return;
    }
    in_round_ = false;
    append(out, chafon::kCmdInventory, chafon::kStatusComplete, {0x01, 0x00});
  }
  void new_session(int session) override {
    session_ = session;
    in_round_ = false;
    count_ = 0;
    rx_.clear();
  }

 private:
  static void append(std::vector<uint8_t>& out, uint8_t cmd, uint8_t status,
                     const std::vector<uint8_t>& d) {
    std::vector<uint8_t> body = {status};
    body.insert(body.end(), d.begin(), d.end());
    uint8_t f[300];
    const std::size_t n = chafon::encode(0x00, cmd, body.data(), body.size(), f, sizeof f);
    out.insert(out.end(), f, f + n);
  }
  int per_session_, per_round_;
  std::vector<uint8_t> rx_;
  bool in_round_ = false;
  int round_left_ = 0, session_ = 0, count_ = 0;
  int64_t next_ = 0;
};

/// A pseudo-terminal whose slave is reachable through a symlink we re-point on reconnect.
class PtyReader {
 public:
  PtyReader(std::string link, Responder& r) : link_(std::move(link)), r_(r) {}
  ~PtyReader() { stop(); }

  bool start() {
    if (!open_pty()) return false;
    thread_ = std::thread([this] { run(); });
    return true;
  }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    close_pty();
  }
  /// Hang up now (inventory running), come back as a new pty after `gap_ms`.
  void hang_up(int gap_ms) {
    gap_ms_ = gap_ms;
    hangup_ = true;
  }
  bool hung_up_and_back() const { return !hangup_; }
  std::vector<Sent> sent() {
    std::lock_guard<std::mutex> l(mu_);
    return sent_;
  }

 private:
  bool open_pty() {
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) return false;
    char name[128];
    if (ptsname_r(master_, name, sizeof name) != 0) return false;
    // Keep a slave open so the master does not see EIO before the driver opens its end.
    slave_ = ::open(name, O_RDWR | O_NOCTTY);
    if (slave_ < 0) return false;
    termios t{};
    tcgetattr(slave_, &t);
    cfmakeraw(&t);
    tcsetattr(slave_, TCSANOW, &t);
    fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
    const std::string tmp = link_ + ".new";
    ::unlink(tmp.c_str());
    if (::symlink(name, tmp.c_str()) != 0) return false;
    return ::rename(tmp.c_str(), link_.c_str()) == 0;  // atomic re-point
  }
  void close_pty() {
    if (master_ >= 0) ::close(master_);
    if (slave_ >= 0) ::close(slave_);
    master_ = slave_ = -1;
  }
  void write_all(const std::vector<uint8_t>& b) {
    std::size_t off = 0;
    while (off < b.size() && !stop_) {
      const ssize_t n = ::write(master_, b.data() + off, b.size() - off);
      if (n > 0) {
        off += static_cast<std::size_t>(n);
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
  }
  void run() {
    std::vector<uint8_t> out;
    uint8_t buf[512];
    int session = 0;
    while (!stop_) {
      if (hangup_) {
        close_pty();  // the driver's fd now reads EIO / POLLHUP
        std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms_));
        ++session;
        r_.new_session(session);
        if (!open_pty()) return;
        hangup_ = false;
      }
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, 2) > 0 && (p.revents & POLLIN) != 0) {
        const ssize_t n = ::read(master_, buf, sizeof buf);
        if (n > 0) r_.on_bytes(buf, static_cast<std::size_t>(n), out);
      }
      std::vector<Sent> s;
      r_.tick(now_us(), out, s);
      if (!out.empty()) {
        write_all(out);
        out.clear();
      }
      if (!s.empty()) {
        std::lock_guard<std::mutex> l(mu_);
        sent_.insert(sent_.end(), s.begin(), s.end());
      }
    }
  }

  std::string link_;
  Responder& r_;
  int master_ = -1;
  int slave_ = -1;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> hangup_{false};
  std::atomic<int> gap_ms_{100};
  std::mutex mu_;
  std::vector<Sent> sent_;
};

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/hips_readers_XXXXXX";
    const char* d = mkdtemp(tmpl);
    path_ = d != nullptr ? d : "";
  }
  ~TempDir() {
    if (!path_.empty()) {
      ::unlink((path_ + "/reader").c_str());
      ::unlink((path_ + "/reader.new").c_str());
      ::rmdir(path_.c_str());
    }
  }
  std::string path_;
};

ReaderTiming fast_timing() {
  ReaderTiming t;
  t.io_timeout_ms = 5;
  // An answered command returns as soon as its reply is in; the timeout only bounds a reply that
  // is late because the simulated reader's thread was not scheduled (ASan, a loaded CI machine):
  // at 200 ms that cost a spurious disconnect and a failed test.
  t.reply_timeout_us = 1'000'000;
  t.backoff_min_us = 50'000;
  t.backoff_max_us = 400'000;
  return t;
}

struct Got {
  TagRead r;
};

// GIVEN a simulated reader on a pty WHEN it streams, hangs up mid-inventory and comes back
// THEN every read of both sessions arrives with its EPC and RSSI, and the driver reconnected.
void run_disconnect_scenario(const char* protocol, Responder& responder, int per_session) {
  TempDir dir;
  ASSERT_FALSE(dir.path_.empty());
  const std::string link = dir.path_ + "/reader";
  PtyReader sim(link, responder);
  ASSERT_TRUE(sim.start());

  const int64_t t0 = now_us();
  ReaderSettings settings;
  settings.protocol = protocol;
  settings.timing = fast_timing();
  hal::SerialSettings ss;
  ss.path = link;
  ss.baud = 115200;
  auto stream = std::make_unique<hal::TermiosStream>(ss);
  std::string error;
  auto reader = make_tag_reader(settings, std::move(stream), now_us, error);
  ASSERT_TRUE(reader) << error;

  std::vector<TagRead> got;
  auto pump_until = [&](const std::function<bool()>& done, int64_t budget_us) {
    const int64_t end = now_us() + budget_us;
    while (!done() && now_us() < end) {
      reader->service(now_us());
      TagRead r;
      while (reader->poll(r)) got.push_back(r);
    }
  };

  // Session 0: all its tags arrive.
  // Budgets are generous (the loops end as soon as the condition holds): on a loaded machine
  // the simulated reader's thread may be scheduled late.
  pump_until([&] { return static_cast<int>(got.size()) >= per_session; }, 10'000'000);
  ASSERT_EQ(static_cast<int>(got.size()), per_session) << protocol;
  EXPECT_FALSE(reader->health().disconnected);

  // Hang up while inventory runs (the reader keeps its inventory going, keep-alives/rounds).
  sim.hang_up(120);
  bool saw_disconnect = false;
  pump_until(
      [&] {
        saw_disconnect = saw_disconnect || reader->health().disconnected;
        return saw_disconnect;
      },
      5'000'000);
  EXPECT_TRUE(saw_disconnect) << protocol;

  // Session 1: the driver reconnects to the new pty and gets everything that follows.
  pump_until([&] { return static_cast<int>(got.size()) >= 2 * per_session; }, 12'000'000);
  const int64_t elapsed = now_us() - t0;
  const ReaderHealth h = reader->health();
  sim.stop();

  const std::vector<Sent> sent = sim.sent();
  ASSERT_EQ(sent.size(), got.size()) << protocol;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(got[i].epc.view(), sent[i].epc) << protocol << " read " << i;
    if (sent[i].rssi == kNoRssi) {
      EXPECT_TRUE(std::isnan(got[i].rssi_dbm)) << protocol << " read " << i;
    } else {
      EXPECT_DOUBLE_EQ(got[i].rssi_dbm, sent[i].rssi) << protocol << " read " << i;
    }
    EXPECT_GE(got[i].t_us, t0);
    if (i > 0) {
      EXPECT_GE(got[i].t_us, got[i - 1].t_us);
    }
  }
  EXPECT_EQ(sent.back().session, 1);
  EXPECT_EQ(h.disconnects, 1u) << protocol;
  EXPECT_EQ(h.reconnects, 1u) << protocol;
  EXPECT_EQ(h.connects, 2u) << protocol;
  EXPECT_FALSE(h.disconnected);
  EXPECT_EQ(h.crc_errors, 0u);
  EXPECT_EQ(responder.probes, 2) << protocol;  // the setup ran again after the reconnect
  EXPECT_GE(responder.starts, 2) << protocol;
  std::printf("[%s] %zu reads, %d inventory starts, %.2f s, open failures %llu\n", protocol,
              got.size(), responder.starts, static_cast<double>(elapsed) * 1e-6,
              static_cast<unsigned long long>(h.open_failures));
}

TEST(PtyReader, ThingMagicStreamsHangsUpAndReconnects) {
  TmResponder r(25, 20'000);  // 50 Hz
  run_disconnect_scenario("thingmagic", r, 25);
}

TEST(PtyReader, R2000RoundsAreReissuedAndSurviveAHangUp) {
  R2000Responder r(25, 4, 15'000);
  run_disconnect_scenario("r2000", r, 25);
}

TEST(PtyReader, ChafonPolledInventorySurvivesAHangUp) {
  ChafonResponder r(24, 3);
  run_disconnect_scenario("chafon", r, 24);
}

TEST(PtyReader, TslInventoryIsReissuedAndSurvivesAHangUp) {
  TslResponder r(20);
  run_disconnect_scenario("tsl", r, 20);
}

// GIVEN a ThingMagic module that silently stops its continuous search WHEN no frame arrives for
// the stall timeout THEN the driver sends stop + start again and the reads continue.
TEST(PtyReader, ThingMagicSilentStopIsDetectedAndInventoryReissued) {
  TmResponder r(30, 10'000);
  r.silent_after_ = 10;
  TempDir dir;
  const std::string link = dir.path_ + "/reader";
  PtyReader sim(link, r);
  ASSERT_TRUE(sim.start());
  ReaderTiming t = fast_timing();
  t.stall_timeout_us = 250'000;
  hal::SerialSettings ss;
  ss.path = link;
  SerialTagReader reader(std::make_unique<tm::ThingMagicCodec>(),
                         std::make_unique<hal::TermiosStream>(ss), now_us, t);
  std::vector<TagRead> got;
  const int64_t end = now_us() + 3'000'000;
  while (got.size() < 30 && now_us() < end) {
    reader.service(now_us());
    TagRead tr;
    while (reader.poll(tr)) got.push_back(tr);
  }
  const ReaderHealth h = reader.health();
  sim.stop();
  ASSERT_EQ(got.size(), 30u);
  const auto sent = sim.sent();
  ASSERT_EQ(sent.size(), 30u);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].epc.view(), sent[i].epc);
  EXPECT_EQ(h.inventory_restarts, 1u);
  EXPECT_EQ(r.starts, 2);
  EXPECT_EQ(h.disconnects, 0u);
  // The gap in the reads is about the stall timeout, not more.
  const int64_t gap = got[10].t_us - got[9].t_us;
  EXPECT_GT(gap, 200'000);
  EXPECT_LT(gap, 1'500'000);  // generous: the build machine is shared
}

// GIVEN a connected reader streaming at 100 Hz WHEN the loop services and polls it THEN no heap
// allocation happens on the loop's thread (fixed buffers only).
TEST(PtyReader, SteadyStateServiceAndPollDoNotAllocate) {
  TmResponder r(80, 10'000);
  TempDir dir;
  const std::string link = dir.path_ + "/reader";
  PtyReader sim(link, r);
  ASSERT_TRUE(sim.start());
  hal::SerialSettings ss;
  ss.path = link;
  SerialTagReader reader(std::make_unique<tm::ThingMagicCodec>(),
                         std::make_unique<hal::TermiosStream>(ss), now_us, fast_timing());
  std::size_t n = 0;
  const int64_t end = now_us() + 3'000'000;
  while (n < 5 && now_us() < end) {  // connect + setup (allocates error strings etc.)
    reader.service(now_us());
    TagRead tr;
    while (reader.poll(tr)) ++n;
  }
  ASSERT_EQ(n, 5u);
  const ReaderHealth h0 = reader.health();
  const long allocs_before = hips::test::heap_allocations_this_thread();
  while (n < 80 && now_us() < end) {
    reader.service(now_us());
    TagRead tr;
    while (reader.poll(tr)) ++n;
  }
  const long allocs = hips::test::heap_allocations_this_thread() - allocs_before;
  const ReaderHealth h1 = reader.health();
  sim.stop();
  const std::string why = "reads " + std::to_string(n) + ", restarts " +
                          std::to_string(h1.inventory_restarts - h0.inventory_restarts) +
                          ", disconnects " + std::to_string(h1.disconnects - h0.disconnects) +
                          ", resyncs " + std::to_string(h1.resyncs - h0.resyncs);
  EXPECT_EQ(n, 80u) << why;
  // Steady state: a reconnect (the machine too loaded to keep the pty's pace) allocates its
  // error text by design and is not what this test is about.
  if (h1.disconnects != h0.disconnects || h1.inventory_restarts != h0.inventory_restarts)
    GTEST_SKIP() << "the link was re-established in the window (" << why << ")";
  EXPECT_EQ(allocs, 0) << why;
}

TEST(PtyReader, ReaderThatNeverAnswersIsRetriedWithBackoff) {
  TempDir dir;
  const std::string link = dir.path_ + "/reader";
  // A pty nobody answers on (the reader is powered off behind a USB-serial adapter).
  const int master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  char name[128];
  ASSERT_EQ(ptsname_r(master, name, sizeof name), 0);
  const int keep = ::open(name, O_RDWR | O_NOCTTY);
  ASSERT_GE(keep, 0);
  ASSERT_EQ(::symlink(name, link.c_str()), 0);

  ReaderTiming t = fast_timing();
  t.reply_timeout_us = 50'000;
  hal::SerialSettings ss;
  ss.path = link;
  SerialTagReader reader(std::make_unique<tm::ThingMagicCodec>(),
                         std::make_unique<hal::TermiosStream>(ss), now_us, t);
  const int64_t end = now_us() + 1'200'000;
  while (now_us() < end) {
    reader.service(now_us());
    uint8_t drain[256];
    while (::read(master, drain, sizeof drain) > 0) {
    }
  }
  const ReaderHealth h = reader.health();
  EXPECT_TRUE(h.disconnected);
  EXPECT_EQ(h.connects, 0u);
  // 9 probes per attempt (the configured rate twice, then Mercury API's 7 other rates, 50 ms
  // each), back-off 50, 100 ms between attempts -> two or three attempts, not hundreds.
  EXPECT_GE(h.probe_timeouts, 18u);
  EXPECT_LE(h.probe_timeouts, 27u);
  ::close(keep);
  ::close(master);
}

TEST(TermiosStream, OpenFailsCleanlyOnAMissingDeviceAndOnANonTty) {
  hal::SerialSettings ss;
  ss.path = "/nonexistent/ttyUSB9";
  hal::TermiosStream s(ss);
  EXPECT_FALSE(s.reopen());
  EXPECT_NE(std::string(s.last_error()).find("/nonexistent/ttyUSB9"), std::string::npos);
  uint8_t b[4];
  EXPECT_EQ(s.read(b, sizeof b, 0).status, hal::IoStatus::kClosed);
  EXPECT_EQ(s.write(b, sizeof b).status, hal::IoStatus::kClosed);
  ss.path = "/dev/null";  // opens, but is not a terminal
  hal::TermiosStream n(ss);
  EXPECT_FALSE(n.reopen());
  ss.baud = 12345;
  hal::TermiosStream bad(ss);
  EXPECT_FALSE(bad.reopen());
  EXPECT_NE(std::string(bad.last_error()).find("baud"), std::string::npos);
}

TEST(TermiosStream, RawBytesTimeoutAndHangUpOnAPty) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  char name[128];
  ASSERT_EQ(ptsname_r(master, name, sizeof name), 0);
  hal::SerialSettings ss;
  ss.path = name;
  ss.baud = 921600;
  hal::TermiosStream s(ss);
  ASSERT_TRUE(s.reopen()) << s.last_error();
  // Bytes a cooked tty would mangle (CR/LF translation, XON/XOFF, ^C, ^D) pass unchanged.
  const uint8_t out[] = {0xFF, 0x00, 0x0D, 0x0A, 0x03, 0x04, 0x11, 0x13, 0x7F};
  ASSERT_EQ(::write(master, out, sizeof out), static_cast<ssize_t>(sizeof out));
  uint8_t in[32];
  std::size_t got = 0;
  const int64_t end = now_us() + 500'000;
  while (got < sizeof out && now_us() < end) {
    const hal::IoResult r = s.read(in + got, sizeof in - got, 50);
    if (r.ok()) got += r.bytes;
  }
  ASSERT_EQ(got, sizeof out);
  EXPECT_EQ(std::vector<uint8_t>(in, in + got), std::vector<uint8_t>(out, out + sizeof out));
  const int64_t t = now_us();
  EXPECT_EQ(s.read(in, sizeof in, 30).status, hal::IoStatus::kTimeout);
  EXPECT_GE(now_us() - t, 25'000);
  // Host -> device direction.
  const uint8_t cmd[] = {0xFF, 0x00, 0x03, 0x1D, 0x0C};
  EXPECT_EQ(s.write(cmd, sizeof cmd).status, hal::IoStatus::kOk);
  uint8_t echo[8];
  pollfd p{master, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 200), 1);
  EXPECT_EQ(::read(master, echo, sizeof echo), static_cast<ssize_t>(sizeof cmd));
  // The far end vanishes: the stream reports kClosed and closes itself.
  ::close(master);
  const hal::IoResult r = s.read(in, sizeof in, 100);
  EXPECT_EQ(r.status, hal::IoStatus::kClosed);
  EXPECT_FALSE(s.is_open());
  EXPECT_EQ(s.counters().hangups, 1u);
  EXPECT_FALSE(s.reopen());  // the pty is gone
}

}  // namespace
}  // namespace hips::drivers::rfid
