// core::TeamSizer against synthetic step times with a known faster team.
#include <doctest/doctest.h>

#include <cstdint>
#include <functional>
#include <random>

#include "demcal/core/team_sizer.hpp"

using demcal::core::TeamSizer;

namespace {

// Runs n steps, each lasting step_time(team, k) seconds; returns the share made by the full team.
double full_team_share(TeamSizer& sizer, long n, const std::function<double(int, long)>& step_time, long first = 0) {
  const std::uint64_t steps0 = sizer.steps(), full0 = sizer.full_team_steps();
  for (long k = first; k < first + n; ++k) sizer.record(step_time(sizer.team(), k));
  return static_cast<double>(sizer.full_team_steps() - full0) / static_cast<double>(sizer.steps() - steps0);
}

}  // namespace

TEST_CASE("the team sizer keeps the faster team and probes the other one rarely") {
  SUBCASE("idle: two threads 1.3x faster, kept for almost every step") {
    TeamSizer sizer(2);
    const double share = full_team_share(sizer, 200000, [](int team, long) { return team == 2 ? 100e-6 : 130e-6; });
    MESSAGE("idle: full team for " << 100 * share << " % of steps");
    CHECK(share > 0.97);
    CHECK(share < 1.0);  // it did probe
  }
  SUBCASE("a core taken: two threads at half of one thread's speed, one thread kept") {
    TeamSizer sizer(2);
    const double share = full_team_share(sizer, 200000, [](int team, long) { return team == 2 ? 260e-6 : 130e-6; });
    MESSAGE("contended: full team for " << 100 * share << " % of steps");
    CHECK(share < 0.03);
  }
  SUBCASE("a core taken, the team's speed jittering by up to 35 % from one 50 ms stretch to the next") {
    // Two threads are 1.4x slower on average, but in some stretches faster than one thread: the
    // sizer must not follow single windows.
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> jitter(0.65, 1.35);
    double factor = 1.0;
    long stretch = -1;
    auto time = [&](int team, long k) {
      if (k / 400 != stretch) stretch = k / 400, factor = jitter(rng);  // 400 steps of ~130 µs: 50 ms
      return team == 2 ? 182e-6 * factor : 130e-6;
    };
    TeamSizer sizer(2);
    const double share = full_team_share(sizer, 400000, time);
    MESSAGE("jittering contention: full team for " << 100 * share << " % of steps");
    CHECK(share < 0.1);
  }
  SUBCASE("the load goes away: back to the full team within a longest period") {
    TeamSizer sizer(2);
    const long change = 100000;
    auto time = [&](int team, long k) { return team == 2 ? (k < change ? 260e-6 : 100e-6) : 130e-6; };
    CHECK(full_team_share(sizer, change, time) < 0.03);
    long k = change;
    while (sizer.team() != 2) sizer.record(time(sizer.team(), k++));
    // A window lasts min_window_seconds (154 steps of 130 µs); a period at most max_period_windows.
    const long longest = (TeamSizer::max_period_windows + 2) * static_cast<long>(TeamSizer::min_window_seconds / 130e-6 + 1);
    MESSAGE("back to the full team " << k - change << " steps after the load went");
    CHECK(k - change <= longest);
    CHECK(full_team_share(sizer, 100000, time, k) > 0.95);
  }
  SUBCASE("one thread asked for: nothing to choose") {
    TeamSizer sizer(1);
    CHECK(full_team_share(sizer, 10000, [](int, long) { return 1e-4; }) == 1.0);
    CHECK(sizer.team() == 1);
  }
}
