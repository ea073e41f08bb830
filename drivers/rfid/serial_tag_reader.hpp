// TagReader that runs any ReaderCodec over a hal::ByteStream: opens the stream, probes and sets
// up the reader, keeps inventory running (re-issuing it after each round or when the reader
// goes quiet), reconnects with exponential back-off after the device vanishes, and stamps
// every read with the provided clock.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>

#include "drivers/rfid/reader_codec.hpp"
#include "drivers/rfid/tag_reader.hpp"
#include "hal/byte_stream.hpp"

namespace hips::drivers::rfid {

/// Timing of SerialTagReader (defaults suit a 115200 baud UART reader at 5..50 reads/s).
struct ReaderTiming {
  int io_timeout_ms = 5;  ///< longest service() waits for bytes (0: non-blocking)
  int64_t reply_timeout_us =
      300'000;             ///< wait for the answer to one setup command (the codec may ask more)
  int setup_retries = 1;   ///< re-sends of an unanswered setup command before it counts as failed
  int probe_attempts = 3;  ///< probe sends before the reader counts as absent (codecs that
                           ///< probe line rates: one per rate, the configured one twice)
  int64_t backoff_min_us = 500'000;    ///< first reconnect delay
  int64_t backoff_max_us = 5'000'000;  ///< reconnect delay cap (doubles per failed attempt)
  int64_t idle_gap_us = 100'000;       ///< silence after which a partial frame is abandoned
  int64_t error_retry_us = 100'000;    ///< delay before re-issuing a round that ended in error
  int max_stall_restarts = 3;          ///< quiet restarts in a row before the link counts as lost
  int64_t stall_timeout_us = -1;       ///< override of the codec's stall timeout (-1: codec's)
};

class SerialTagReader final : public TagReader {
 public:
  static constexpr std::size_t kQueueSize = 128;

  /// clock_us: monotonic microseconds used to stamp reads (the same clock as the IMU's).
  SerialTagReader(std::unique_ptr<ReaderCodec> codec, std::unique_ptr<hal::ByteStream> stream,
                  std::function<int64_t()> clock_us, ReaderTiming timing = {});

  bool poll(TagRead& out) override;
  void service(int64_t now_us) override;
  ReaderHealth health() const override;

  /// The transport and the codec (for diagnostics and tests).
  hal::ByteStream& stream() { return *stream_; }
  const ReaderCodec& codec() const { return *codec_; }

 private:
  /// kRefused: the reader refused its configuration; nothing more is sent (health().error).
  enum class State : uint8_t { kDisconnected, kSetup, kInventory, kRefused };

  bool linked() const { return state_ == State::kSetup || state_ == State::kInventory; }
  int probe_rate(int attempt) const;
  bool refused_by_codec();
  void on_setup_answer(const ReaderEvent& ev, int64_t now);
  void on_setup_timeout(int64_t now);
  void try_connect(int64_t now);
  void lose_link(int64_t now);
  void send_setup_step(int64_t now);
  void start_inventory(int64_t now);
  bool send(const Command& cmd, int64_t now);
  void pump(int64_t now);
  void drain(int64_t now, int64_t stamp_us);
  void handle(ReaderEvent& ev, int64_t now, int64_t stamp_us);
  void mark_connected();
  void push_read(const TagRead& r);
  void wait_for_attempt(int64_t now);
  int64_t stall_timeout() const;

  std::unique_ptr<ReaderCodec> codec_;
  std::unique_ptr<hal::ByteStream> stream_;
  std::function<int64_t()> clock_us_;
  ReaderTiming timing_;
  ReaderHealth health_;

  State state_ = State::kDisconnected;
  bool ever_connected_ = false;
  bool connected_ = false;  ///< probe answered on the current connection
  int64_t next_attempt_us_ = 0;
  int64_t backoff_us_ = 0;
  std::size_t step_ = 0;
  int probe_tries_ = 0;
  int setup_tries_ = 0;      ///< sends of the current (non-probe) setup step so far
  int configured_baud_ = 0;  ///< the stream's rate after reopen(), 0 if it has none
  int16_t awaiting_op_ = -1;
  int64_t reply_deadline_us_ = 0;
  int64_t last_event_us_ = 0;  ///< last decoded event (inventory liveness)
  int64_t last_rx_us_ = 0;     ///< last byte received (idle-gap detection)
  int64_t last_start_us_ = 0;
  int64_t next_start_us_ = -1;  ///< scheduled re-issue of the inventory, -1 none
  int stall_restarts_ = 0;
  bool idle_signalled_ = false;

  std::array<TagRead, kQueueSize> queue_{};
  std::size_t q_head_ = 0;
  std::size_t q_size_ = 0;
  ReaderEvent ev_;  ///< scratch (large; kept out of the stack of service())
};

}  // namespace hips::drivers::rfid
