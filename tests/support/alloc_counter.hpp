// Counts heap allocations: linking hips_alloc_counter replaces the global operator new/delete
// with counting versions over malloc/free, for tests (and the benchmark) that prove a loop
// allocates nothing after start-up.
#pragma once

namespace hips::test {

/// operator new calls in this process so far (all threads).
long heap_allocations();
/// operator new calls made by the calling thread so far.
long heap_allocations_this_thread();

}  // namespace hips::test
