#include "drivers/rfid/threaded_tag_reader.hpp"

#include <utility>

namespace hips::readers {

ThreadedTagReader::ThreadedTagReader(std::unique_ptr<TagReader> inner,
                                     std::function<int64_t()> clock_us)
    : inner_(std::move(inner)), clock_us_(std::move(clock_us)) {}

ThreadedTagReader::~ThreadedTagReader() { stop(); }

void ThreadedTagReader::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void ThreadedTagReader::stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

void ThreadedTagReader::run() {
  std::array<TagRead, 32> batch{};
  while (running_) {
    inner_->service(clock_us_());
    std::size_t n = 0;
    bool more = true;
    while (more) {
      n = 0;
      while (n < batch.size() && inner_->poll(batch[n])) ++n;
      more = n == batch.size();
      const ReaderHealth h = inner_->health();
      std::lock_guard<std::mutex> lock(mu_);
      for (std::size_t i = 0; i < n; ++i) {
        if (q_size_ == kQueueSize) {  // keep the newest reads
          q_head_ = (q_head_ + 1) % kQueueSize;
          --q_size_;
          ++dropped_;
        }
        queue_[(q_head_ + q_size_) % kQueueSize] = batch[i];
        ++q_size_;
      }
      health_ = h;
      health_.dropped_reads += dropped_;
    }
  }
}

bool ThreadedTagReader::poll(TagRead& out) {
  std::lock_guard<std::mutex> lock(mu_);
  if (q_size_ == 0) return false;
  out = queue_[q_head_];
  q_head_ = (q_head_ + 1) % kQueueSize;
  --q_size_;
  return true;
}

ReaderHealth ThreadedTagReader::health() const {
  std::lock_guard<std::mutex> lock(mu_);
  return health_;
}

}  // namespace hips::readers
