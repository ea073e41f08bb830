// The corrector's per-read path must not allocate: count global operator new calls while a
// simulated walk runs (after construction).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "tests/rfid/rfid_test_util.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_news{0};
}  // namespace

// Every replaceable form that allocates at default alignment goes through malloc, so that
// new/delete pairs stay matched (AddressSanitizer checks that).
namespace {
void* counted_alloc(std::size_t n) {
  if (g_counting.load()) ++g_news;
  return std::malloc(n == 0 ? 1 : n);
}
}  // namespace

void* operator new(std::size_t n) {
  void* p = counted_alloc(n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) {
  void* p = counted_alloc(n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted_alloc(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return counted_alloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace hips::rfid {
namespace {

TEST(NoAlloc, ReadsPositionsAndCorrectionsDoNotAllocate) {
  const TagMap map = test::make_map({make_tag("50", 5, 0, test::kOmni, 2.0), make_tag("51", 25, 0.5, 90, 3.0),
                                     make_tag("52", 26, 0, test::kOmni, 2.0)});
  RfidCorrector rc(map);
  PositionState s{Vec2(0, 0), Mat2::Identity()};
  RfidOutput out;
  Epc unknown;
  unknown.assign("FFFF");
  g_counting = true;
  int fixes = 0;
  for (int64_t t = 0; t < 40'000'000; t += 100'000) {
    const double x = 1.2 * static_cast<double>(t) * 1e-6;
    if (t % 500'000 == 0) {
      s.p = Vec2(x * 1.1, 0.3);
      s.P += 0.01 * Mat2::Identity();
      rc.on_position(t, s);
    }
    if (t % 200'000 == 0) {
      for (std::size_t i = 0; i < map.size(); ++i) {
        if (std::abs(map.tag(i).lobe_centre.x() - x) < 1.5) {
          TagRead r;
          r.t_us = t;
          r.epc = map.tag(i).epc;
          fixes += rc.on_read(r, s, &out);
        }
      }
      TagRead u;
      u.t_us = t;
      u.epc = unknown;
      fixes += rc.on_read(u, s, &out);
    }
    fixes += rc.on_time(t, s, &out);
  }
  const long during_loop = g_news.load();
  // Positive control: the counter does see an allocation.
  int* volatile probe = new int(1);
  delete probe;
  g_counting = false;
  EXPECT_EQ(during_loop, 0);
  EXPECT_EQ(g_news.load(), 1);
  EXPECT_GE(fixes, 2);
  EXPECT_EQ(rc.stats().unknown_epc, 200u);
}

}  // namespace
}  // namespace hips::rfid
