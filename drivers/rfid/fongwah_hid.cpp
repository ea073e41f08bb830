#include "drivers/rfid/fongwah_hid.hpp"

#include <cstring>

namespace hips::drivers::rfid::hid {

void cmd_u(uint8_t cmd, Command& out) {
  out.bytes.fill(0);
  out.bytes[0] = 0x03;
  out.bytes[1] = kMarker;
  out.bytes[2] = kFamilyU;
  out.bytes[3] = cmd;
  out.len = kReportSize;
  out.reply_op = static_cast<int16_t>(cmd);
}

void cmd_inventory(Command& out) { cmd_u(kCmdInventory, out); }
void cmd_next_tag(Command& out) { cmd_u(kCmdNextTag, out); }

void cmd_beep(uint8_t action, uint8_t time_10ms, Command& out) {
  cmd_u(action, out);  // the documented bytes keep 0x03 in front although 4 bytes follow
  out.bytes[4] = time_10ms;
  out.reply_op = -1;  // answered by [06 02 'U' status]; not needed by the driver
}

void FongwahHidCodec::reset() {
  r_head_ = r_size_ = 0;
  msg_len_ = 0;
  events_.clear();
  awaiting_ = -1;
  tags_remaining_ = 0;
  want_next_ = false;
  round_open_ = false;
}

std::size_t FongwahHidCodec::feed(const uint8_t* data, std::size_t n) {
  if (n == 0) return 0;
  if (r_size_ == kQueue) return 0;
  std::size_t take = n;
  if (take > kReportSize) {
    ++stats_.length_errors;
    take = kReportSize;
  }
  const std::size_t slot = (r_head_ + r_size_) % kQueue;
  reports_[slot].fill(0);
  std::memcpy(reports_[slot].data(), data, take);
  report_len_[slot] = static_cast<uint8_t>(take);
  ++r_size_;
  return n;  // the whole report is consumed, even if truncated
}

bool FongwahHidCodec::next(ReaderEvent& out) {
  for (;;) {
    if (events_.pop(out)) return true;
    if (r_size_ == 0) return false;
    const auto& rep = reports_[r_head_];
    const std::size_t rlen = report_len_[r_head_];
    r_head_ = (r_head_ + 1) % kQueue;
    --r_size_;
    if (rlen < 2) {
      ++stats_.length_errors;
      continue;
    }
    // Each report is [L, L payload bytes]; L = 0x3F fills the report and says more follows.
    const std::size_t l = rep[0];
    const std::size_t avail = rlen - 1;
    const std::size_t take = l < avail ? l : avail;
    if (msg_len_ + take + 1 > kMaxMessage) {
      ++stats_.length_errors;
      msg_len_ = 0;
      continue;
    }
    std::memcpy(msg_.data() + 1 + msg_len_, rep.data() + 1, take);
    msg_len_ += take;
    if (l == kContinuation && rlen == kReportSize) continue;
    msg_[0] = static_cast<uint8_t>(msg_len_ > 0xFF ? 0xFF : msg_len_);
    const std::size_t n = msg_len_ + 1;
    msg_len_ = 0;
    if (decode_message(msg_.data(), n)) {
      ++stats_.frames_ok;
    }
  }
}

bool FongwahHidCodec::decode_message(const uint8_t* m, std::size_t n) {
  if (n < 4 || m[1] != kMarker) {
    ++stats_.unknown_frames;
    return false;
  }
  if (m[2] != kFamilyU) {
    ++stats_.unknown_frames;
    return false;
  }
  if (m[3] == kCmdNextTag && n >= 8) {
    const int got = decode_tag_reply(m, n, [this](const Epc& epc, int read_count) {
      ReaderEvent ev;
      ev.kind = EventKind::kTag;
      ev.op = kCmdNextTag;
      ev.tag.epc = epc;
      ev.read_count = read_count;
      events_.push(ev);
    });
    if (got < 0) ++stats_.bad_records;
    // A malformed reply still used up one fetch, so a broken reader cannot loop us forever.
    tags_remaining_ -= got > 0 ? got : 1;
    if (awaiting_ == kCmdNextTag) {
      if (tags_remaining_ > 0) {
        want_next_ = true;
      } else if (round_open_) {
        round_open_ = false;
        ReaderEvent end;
        end.kind = EventKind::kReply;
        end.op = kCmdInventory;
        events_.push(end);
      }
    }
    return got >= 0;
  }
  if (awaiting_ == kCmdInventory && n >= 5) {
    // [06 02 'U' status count]: byte 3 non-zero = error, byte 4 = tags found.
    ReaderEvent ev;
    ev.kind = EventKind::kReply;
    ev.op = kCmdInventory;
    ev.status = static_cast<uint16_t>((m[3] << 8) | m[4]);
    ev.ok = m[3] == 0;
    ev.set_data(m + 3, n - 3);
    awaiting_ = -1;
    if (ev.ok && m[4] > 0) {
      tags_remaining_ = m[4];
      want_next_ = true;
      round_open_ = true;
      return true;  // the round ends after the last fetch
    }
    events_.push(ev);
    return true;
  }
  ++stats_.unknown_frames;  // buzzer/LED acknowledgements and anything unasked
  return true;
}

bool FongwahHidCodec::setup_command(std::size_t step, Command& out) {
  if (step != 0) return false;
  start_command(out);
  return true;
}

void FongwahHidCodec::start_command(Command& out) {
  cmd_inventory(out);
  awaiting_ = kCmdInventory;
  tags_remaining_ = 0;
  want_next_ = false;
  round_open_ = false;
}

bool FongwahHidCodec::pending_command(Command& out) {
  if (!want_next_) return false;
  want_next_ = false;
  cmd_next_tag(out);
  out.reply_op = -1;  // answered by tag data, not by a reply the driver waits for
  awaiting_ = kCmdNextTag;
  return true;
}

}  // namespace hips::drivers::rfid::hid
