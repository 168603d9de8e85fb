// PersonTracker::update does not allocate once warmed up (control-loop rule).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "core/people/person_tracker.hpp"
#include "tests/core/people/scenarios.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// Counting replacements of the global allocation functions (this test binary only).
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace cocarry::people {
namespace {

TEST(PersonTrackerAllocation, SteadyStateUpdateDoesNotAllocate) {
  synth::Scenario s;
  for (const synth::Scenario& c : synth::standard_scenarios())
    if (c.name == "carry_straight") s = c;
  ASSERT_EQ(s.name, "carry_straight");
  const int n = synth::frame_count(s);
  // Render first: the synthesiser allocates, the tracker must not.
  std::vector<synth::Frame> frames(n);
  std::mt19937 rng(2);
  for (int k = 0; k < n; ++k) synth::render_frame(s, k, rng, frames[k]);

  PersonTracker tracker;
  PeopleOutput out;
  tracker.reserve_output(out);
  auto step = [&](const synth::Frame& f) {
    PeopleInput in;
    in.base_scan = &f.base_scan;
    in.chest_scan = &f.chest_scan;
    in.odometry = f.odometry;
    in.T_base_base_laser = synth::kT_base_base_laser;
    in.T_base_chest_laser = synth::kT_base_chest_laser;
    tracker.update(in, out);
  };
  step(frames[0]);  // sizes the per-beam buffers
  const long before = g_allocations.load();
  ASSERT_GT(before, 0);  // the counter does see allocations (the rendering above)
  int confirmed = 0;
  for (int k = 1; k < n; ++k) {
    step(frames[k]);
    for (const PersonTrack& t : out.tracks) confirmed += t.confirmed;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(confirmed, n);  // it did track people meanwhile
}

}  // namespace
}  // namespace cocarry::people
