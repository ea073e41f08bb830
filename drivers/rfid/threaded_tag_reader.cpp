#include "drivers/rfid/threaded_tag_reader.hpp"

#include <utility>

namespace hips::drivers::rfid {

ThreadedTagReader::ThreadedTagReader(std::unique_ptr<TagReader> inner,
                                     std::function<int64_t()> clock_us)
    : inner_(std::move(inner)), clock_us_(std::move(clock_us)) {
  publish_health();  // the link state before the thread runs: disconnected
}

ThreadedTagReader::~ThreadedTagReader() { stop(); }

void ThreadedTagReader::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void ThreadedTagReader::stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

void ThreadedTagReader::publish_health() {
  ReaderHealth h = inner_->health();
  h.dropped_reads += reads_.overflows();
  health_.publish(h);
}

void ThreadedTagReader::run() {
  while (running_) {
    inner_->service(clock_us_());
    TagRead r;
    while (inner_->poll(r)) (void)reads_.push(r);  // a refused read is counted by the ring
    publish_health();
  }
}

bool ThreadedTagReader::poll(TagRead& out) { return reads_.pop(out); }

ReaderHealth ThreadedTagReader::health() const { return health_.latest(); }

}  // namespace hips::drivers::rfid
