// Fixed-capacity ring buffer (no heap). When full, push overwrites the oldest element.
#pragma once

#include <array>
#include <cstddef>

namespace hips::estimation {

template <typename T, std::size_t N>
class RingBuffer {
 public:
  static_assert(N > 0, "capacity must be positive");
  void push(const T& v) {
    data_[(head_ + size_) % N] = v;
    if (size_ < N) {
      ++size_;
    } else {
      head_ = (head_ + 1) % N;
    }
  }
  void pop_front() {
    if (size_ == 0) return;
    head_ = (head_ + 1) % N;
    --size_;
  }
  void clear() { head_ = size_ = 0; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == N; }
  static constexpr std::size_t capacity() { return N; }
  /// i = 0 is the oldest element.
  const T& operator[](std::size_t i) const { return data_[(head_ + i) % N]; }
  T& operator[](std::size_t i) { return data_[(head_ + i) % N]; }
  const T& front() const { return (*this)[0]; }
  const T& back() const { return (*this)[size_ - 1]; }

 private:
  std::array<T, N> data_{};
  std::size_t head_ = 0, size_ = 0;
};

}  // namespace hips::estimation
