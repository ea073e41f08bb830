#include "drivers/rfid/serial_tag_reader.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <thread>
#include <utility>

namespace hips::drivers::rfid {

SerialTagReader::SerialTagReader(std::unique_ptr<ReaderCodec> codec,
                                 std::unique_ptr<hal::ByteStream> stream,
                                 std::function<int64_t()> clock_us, ReaderTiming timing)
    : codec_(std::move(codec)),
      stream_(std::move(stream)),
      clock_us_(std::move(clock_us)),
      timing_(timing) {}

bool SerialTagReader::poll(TagRead& out) {
  if (q_size_ == 0) return false;
  out = queue_[q_head_];
  q_head_ = (q_head_ + 1) % kQueueSize;
  --q_size_;
  return true;
}

void SerialTagReader::push_read(const TagRead& r) {
  // A full queue means nobody polled for a while: keep the newest reads, they are the ones
  // that still say where the wearer is.
  if (q_size_ == kQueueSize) {
    q_head_ = (q_head_ + 1) % kQueueSize;
    --q_size_;
    ++health_.dropped_reads;
  }
  queue_[(q_head_ + q_size_) % kQueueSize] = r;
  ++q_size_;
  ++health_.reads;
}

ReaderHealth SerialTagReader::health() const {
  ReaderHealth h = health_;
  const CodecStats& s = codec_->stats();
  h.frames_ok = s.frames_ok;
  h.crc_errors = s.checksum_errors;
  h.length_errors = s.length_errors;
  h.resyncs = s.resyncs;
  h.bad_records = s.bad_records;
  return h;
}

void SerialTagReader::mark_connected() {
  if (connected_) return;
  connected_ = true;
  ++health_.connects;
  if (ever_connected_) ++health_.reconnects;
  ever_connected_ = true;
  health_.disconnected = false;
  backoff_us_ = 0;
}

void SerialTagReader::lose_link(int64_t now) {
  if (connected_) ++health_.disconnects;
  connected_ = false;
  health_.disconnected = true;
  stream_->close();
  codec_->reset();
  state_ = State::kDisconnected;
  awaiting_op_ = -1;
  next_start_us_ = -1;
  backoff_us_ =
      backoff_us_ == 0 ? timing_.backoff_min_us : std::min(2 * backoff_us_, timing_.backoff_max_us);
  next_attempt_us_ = now + backoff_us_;
}

void SerialTagReader::try_connect(int64_t now) {
  if (!stream_->reopen()) {
    ++health_.open_failures;
    backoff_us_ = backoff_us_ == 0 ? timing_.backoff_min_us
                                   : std::min(2 * backoff_us_, timing_.backoff_max_us);
    next_attempt_us_ = now + backoff_us_;
    return;
  }
  codec_->reset();
  state_ = State::kSetup;
  step_ = 0;
  probe_tries_ = 0;
  setup_tries_ = 0;
  stall_restarts_ = 0;
  configured_baud_ = stream_->baud();
  last_rx_us_ = now;
  send_setup_step(now);
}

// Probe k goes out at this rate: without rate probing, timing_.probe_attempts sends at the
// configured rate; with it (Mercury API's order), the configured rate twice (a module in deep
// sleep misses the first command), then the codec's list without the configured rate. 0: the
// stream has no rate; -1: no attempt left.
int SerialTagReader::probe_rate(int attempt) const {
  const int* rates = nullptr;
  const std::size_t n = configured_baud_ > 0 ? codec_->probe_bauds(rates) : 0;
  if (n == 0) return attempt < timing_.probe_attempts ? configured_baud_ : -1;
  if (attempt < 2) return configured_baud_;
  int k = 2;
  for (std::size_t i = 0; i < n; ++i) {
    if (rates[i] == configured_baud_) continue;
    if (k++ == attempt) return rates[i];
  }
  return -1;
}

// The codec found the configuration refused: stop for good and say why.
bool SerialTagReader::refused_by_codec() {
  const char* why = codec_->setup_refusal();
  if (why == nullptr) return false;
  std::snprintf(health_.error, sizeof health_.error, "%s", why);
  health_.refused = true;
  health_.disconnected = true;
  connected_ = false;
  stream_->close();
  state_ = State::kRefused;
  awaiting_op_ = -1;
  next_start_us_ = -1;
  next_attempt_us_ = std::numeric_limits<int64_t>::max();
  return true;
}

bool SerialTagReader::send(const Command& cmd, int64_t now) {
  if (cmd.len == 0) return true;
  const hal::IoResult r = stream_->write(cmd.data(), cmd.len);
  if (r.status == hal::IoStatus::kClosed) {
    lose_link(now);
    return false;
  }
  if (!r.ok() || r.bytes != cmd.len) ++health_.io_errors;
  return true;
}

void SerialTagReader::send_setup_step(int64_t now) {
  while (step_ < codec_->setup_steps()) {
    Command c;
    if (!codec_->setup_command(step_, c)) {
      if (refused_by_codec()) return;
      ++step_;
      continue;
    }
    if (step_ == 0) {
      const int rate = probe_rate(probe_tries_);
      if (rate > 0 && rate != stream_->baud()) {
        if (!stream_->set_baud(rate)) ++health_.io_errors;
        codec_->reset();  // bytes of the old rate are noise
      }
    }
    if (!send(c, now)) return;
    if (c.reply_op < 0) {
      ++step_;
      continue;
    }
    awaiting_op_ = c.reply_op;
    reply_deadline_us_ =
        now + std::max(timing_.reply_timeout_us, codec_->setup_reply_timeout_us(step_));
    return;
  }
  awaiting_op_ = -1;
  start_inventory(now);
}

void SerialTagReader::start_inventory(int64_t now) {
  Command c;
  codec_->start_command(c);
  if (!send(c, now)) return;
  ++health_.inventory_starts;
  state_ = State::kInventory;
  last_start_us_ = now;
  last_event_us_ = now;
  next_start_us_ = -1;
  mark_connected();
}

void SerialTagReader::handle(ReaderEvent& ev, int64_t now, int64_t stamp_us) {
  last_event_us_ = now;
  stall_restarts_ = 0;
  switch (ev.kind) {
    case EventKind::kTag:
      ev.tag.t_us = stamp_us;
      push_read(ev.tag);
      break;
    case EventKind::kNotice:
      ++health_.notices;
      health_.last_status = ev.status;
      break;
    case EventKind::kReply:
      if (!ev.ok) health_.last_status = ev.status;
      break;
    case EventKind::kKeepAlive:
    case EventKind::kReboot: break;
  }
  const bool answer = ev.kind == EventKind::kReply || ev.kind == EventKind::kReboot;
  if (state_ == State::kSetup && answer && awaiting_op_ >= 0 && ev.op == awaiting_op_) {
    on_setup_answer(ev, now);
    return;
  }
  if (state_ != State::kInventory) return;
  if (ev.kind == EventKind::kReboot) {
    // The module restarted under us: its settings are gone, run the whole setup again.
    state_ = State::kSetup;
    step_ = 0;
    probe_tries_ = 0;
    setup_tries_ = 0;
    send_setup_step(now);
    return;
  }
  if (codec_->ends_round(ev)) {
    int64_t t = std::max(now, last_start_us_ + codec_->min_round_interval_us());
    if (!ev.ok) t = std::max(t, now + timing_.error_retry_us);
    next_start_us_ = t;
    if (t <= now) start_inventory(now);
  }
}

void SerialTagReader::on_setup_answer(const ReaderEvent& ev, int64_t now) {
  codec_->on_setup_reply(step_, ev);
  if (step_ == 0) {
    mark_connected();
    if (configured_baud_ > 0 && stream_->baud() != configured_baud_)
      codec_->on_link_baud(stream_->baud(), configured_baud_);
  } else if (!ev.ok) {
    ++health_.setup_errors;
  }
  if (refused_by_codec()) return;
  const int rate = codec_->take_baud_change();
  if (rate > 0 && !stream_->set_baud(rate)) {
    lose_link(now);  // host and reader now talk at different rates
    return;
  }
  awaiting_op_ = -1;
  ++step_;
  setup_tries_ = 0;
  send_setup_step(now);
}

void SerialTagReader::on_setup_timeout(int64_t now) {
  awaiting_op_ = -1;
  if (step_ == 0) {
    ++health_.probe_timeouts;
    if (probe_rate(++probe_tries_) < 0) {
      lose_link(now);  // the port opened but no reader answers: retry with back-off
      return;
    }
  } else if (++setup_tries_ > timing_.setup_retries) {
    ++health_.setup_errors;
    ++step_;
    setup_tries_ = 0;
  }
  send_setup_step(now);
}

void SerialTagReader::drain(int64_t now, int64_t stamp_us) {
  while (linked() && codec_->next(ev_)) handle(ev_, now, stamp_us);
}

void SerialTagReader::pump(int64_t now) {
  std::array<uint8_t, 256> buf{};
  for (int i = 0; i < 8 && linked(); ++i) {
    const hal::IoResult r =
        stream_->read(buf.data(), buf.size(), i == 0 ? timing_.io_timeout_ms : 0);
    if (r.status == hal::IoStatus::kClosed) {
      lose_link(now);
      return;
    }
    if (r.status == hal::IoStatus::kError) {
      ++health_.io_errors;
      break;
    }
    if (r.status != hal::IoStatus::kOk || r.bytes == 0) break;
    const int64_t stamp = clock_us_ ? clock_us_() : now;
    last_rx_us_ = now;
    idle_signalled_ = false;
    std::size_t off = 0;
    while (off < r.bytes && linked()) {
      std::size_t k = codec_->feed(buf.data() + off, r.bytes - off);
      if (k == 0) {
        drain(now, stamp);
        k = codec_->feed(buf.data() + off, r.bytes - off);
        if (k == 0) break;  // cannot happen with buffers larger than a frame; never spin
      }
      off += k;
      drain(now, stamp);
    }
  }
  if (linked() && !idle_signalled_ && codec_->buffered() > 0 &&
      now - last_rx_us_ > timing_.idle_gap_us) {
    idle_signalled_ = true;
    codec_->on_idle();
    drain(now, clock_us_ ? clock_us_() : now);
  }
}

int64_t SerialTagReader::stall_timeout() const {
  return timing_.stall_timeout_us > 0 ? timing_.stall_timeout_us : codec_->stall_timeout_us();
}

// While there is no device to poll, service() still takes up to io_timeout_ms, so an RFID
// thread calling it in a loop does not spin through the back-off.
void SerialTagReader::wait_for_attempt(int64_t now) {
  if (timing_.io_timeout_ms <= 0) return;
  const int64_t left_us = next_attempt_us_ - now;
  const int64_t wait_us = std::min<int64_t>(left_us, int64_t{timing_.io_timeout_ms} * 1000);
  if (wait_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait_us));
}

void SerialTagReader::service(int64_t now_us) {
  if (state_ == State::kRefused) {
    wait_for_attempt(now_us);
    return;
  }
  if (state_ == State::kDisconnected) {
    if (now_us < next_attempt_us_) {
      wait_for_attempt(now_us);
      return;
    }
    try_connect(now_us);
    if (state_ == State::kDisconnected) {
      wait_for_attempt(now_us);
      return;
    }
  }
  pump(now_us);
  if (!linked()) return;

  Command c;
  while (linked() && codec_->pending_command(c)) {
    if (!send(c, now_us)) return;
  }
  if (state_ == State::kSetup) {
    if (awaiting_op_ >= 0 && now_us >= reply_deadline_us_) on_setup_timeout(now_us);
    return;
  }
  if (state_ == State::kInventory) {
    if (next_start_us_ >= 0) {
      if (now_us >= next_start_us_) start_inventory(now_us);
      return;
    }
    if (now_us - last_event_us_ > stall_timeout()) {
      ++health_.inventory_restarts;
      if (++stall_restarts_ > timing_.max_stall_restarts) {
        lose_link(now_us);
        return;
      }
      Command stop;
      if (codec_->stop_command(stop) && !send(stop, now_us)) return;
      start_inventory(now_us);
    }
  }
}

}  // namespace hips::drivers::rfid
