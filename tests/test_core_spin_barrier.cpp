#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "demcal/core/spin_barrier.hpp"

using demcal::core::SpinBarrier;

TEST_CASE("spin barrier: no thread leaves a round before every thread has arrived, round after round") {
  for (const std::uint32_t n : {2u, 3u, 5u}) {  // 5 threads on a 2-core machine: waiters must yield
    SpinBarrier barrier;
    constexpr int rounds = 2000;
    std::vector<std::atomic<std::uint32_t>> arrived(rounds);
    std::atomic<int> early{0};
    std::vector<std::thread> team;
    for (std::uint32_t me = 0; me < n; ++me)
      team.emplace_back([&] {
        for (int r = 0; r < rounds; ++r) {
          arrived[r].fetch_add(1);
          barrier.arrive_and_wait(n);
          if (arrived[r].load() != n) early.fetch_add(1);
        }
      });
    for (auto& t : team) t.join();
    CHECK_MESSAGE(early.load() == 0, n, " threads");
  }
}

TEST_CASE("spin barrier: a team of one passes straight through, and a copy starts idle") {
  SpinBarrier one;
  for (int r = 0; r < 3; ++r) one.arrive_and_wait(1);
  const SpinBarrier copy = one;
  SpinBarrier moved = copy;
  // The other thread arrives late: a copy that kept a round's count, or let one thread through
  // alone, would return here before it wrote.
  std::atomic<bool> wrote{false};
  std::thread other([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    wrote.store(true);
    moved.arrive_and_wait(2);
  });
  moved.arrive_and_wait(2);
  CHECK(wrote.load());
  other.join();
}
