// The corrector's per-read path must not allocate: count global operator new calls while a
// simulated walk runs (after construction).
#include <gtest/gtest.h>

#include "tests/support/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

#include "tests/rfid/rfid_test_util.hpp"

namespace hips::rfid {
namespace {

TEST(NoAlloc, ReadsPositionsAndCorrectionsDoNotAllocate) {
  const TagMap map =
      test::make_map({make_tag("50", 5, 0, test::kOmni, 2.0), make_tag("51", 25, 0.5, 90, 3.0),
                      make_tag("52", 26, 0, test::kOmni, 2.0)});
  RfidCorrector rc(map);
  PositionState s{Vec2(0, 0), Mat2::Identity()};
  RfidOutput out;
  Epc unknown;
  unknown.assign("FFFF");
  const long base = hips::test::heap_allocations();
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
          r.epc = map.tag(i).epc.unpacked();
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
  const long during_loop = hips::test::heap_allocations() - base;
  // Positive control: the counter does see an allocation.
  int* volatile probe = new int(1);
  delete probe;
  EXPECT_EQ(during_loop, 0);
  EXPECT_EQ(hips::test::heap_allocations() - base, 1);
  EXPECT_GE(fixes, 2);
  EXPECT_EQ(rc.stats().unknown_epc, 200u);
}

}  // namespace
}  // namespace hips::rfid
