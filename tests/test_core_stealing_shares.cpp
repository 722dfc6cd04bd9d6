#include <doctest/doctest.h>

#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

#include "demcal/core/stealing_shares.hpp"

using demcal::core::StealingShares;

namespace {
// The chunks [i0, i1) thread `me` ran, in the order it ran them.
using Chunks = std::vector<std::pair<std::size_t, std::size_t>>;
}  // namespace

TEST_CASE("work stealing: one thread alone runs its own share front to back, then the others' back to front") {
  StealingShares shares({0, 10, 10, 25}, 4);  // share 1 is empty
  REQUIRE(shares.shares() == 3);
  Chunks ran;
  shares.run(0, [&](std::size_t i0, std::size_t i1) { ran.emplace_back(i0, i1); });
  const Chunks expected{{0, 4}, {4, 8}, {8, 10}, {22, 25}, {18, 22}, {14, 18}, {10, 14}};
  CHECK(ran == expected);
  Chunks again;  // every chunk was taken: a second call finds none
  shares.run(1, [&](std::size_t i0, std::size_t i1) { again.emplace_back(i0, i1); });
  CHECK(again.empty());
}

TEST_CASE("work stealing: one share runs whole, in one call") {
  StealingShares one({3, 1003}, 16);
  Chunks ran;
  one.run(0, [&](std::size_t i0, std::size_t i1) { ran.emplace_back(i0, i1); });
  CHECK(ran == Chunks{{3, 1003}});
}

TEST_CASE("work stealing: three threads run every item exactly once") {
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<std::size_t> bounds{0, 1000, 1003, 5000};
    StealingShares shares(bounds, 7);
    std::vector<std::atomic<int>> visits(5000);
    std::vector<std::thread> team;
    for (std::size_t me = 0; me < 3; ++me)
      team.emplace_back([&, me] {
        shares.run(me, [&](std::size_t i0, std::size_t i1) {
          for (std::size_t i = i0; i < i1; ++i) visits[i].fetch_add(1);
        });
      });
    for (auto& t : team) t.join();
    int wrong = 0;
    for (const auto& v : visits) wrong += v.load() != 1;
    CHECK(wrong == 0);
  }
}

TEST_CASE("work stealing: the share of a thread that starts late is run by the others") {
  StealingShares shares({0, 640, 1280}, 64);
  std::atomic<bool> done{false};
  Chunks ran0, ran1;
  std::thread late([&] {
    while (!done.load()) std::this_thread::yield();  // thread 0 stalls until thread 1 has finished
    shares.run(0, [&](std::size_t i0, std::size_t i1) { ran0.emplace_back(i0, i1); });
  });
  shares.run(1, [&](std::size_t i0, std::size_t i1) { ran1.emplace_back(i0, i1); });
  done = true;
  late.join();
  CHECK(ran0.empty());
  REQUIRE(ran1.size() == 20);
  CHECK(ran1.front() == std::make_pair<std::size_t, std::size_t>(640, 704));  // its own share first
  CHECK(ran1[10] == std::make_pair<std::size_t, std::size_t>(576, 640));      // then thread 0's, from the back
  CHECK(ran1.back() == std::make_pair<std::size_t, std::size_t>(0, 64));
}

TEST_CASE("work stealing: bad bounds or chunk are errors") {
  CHECK_THROWS_AS(StealingShares({0, 10}, 0), std::invalid_argument);
  CHECK_THROWS_AS(StealingShares({10, 0}, 4), std::invalid_argument);
  CHECK_THROWS_AS(StealingShares({0}, 4), std::invalid_argument);
}
