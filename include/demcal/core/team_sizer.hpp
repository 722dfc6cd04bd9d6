// Chooses, step after step, between a full team of threads and one thread, by the measured rate.
//
// Why: a team's barriers wait for every member, so when another process takes one of the two
// cores, two threads run at half of one thread's speed (experiments/kernel-split/README.md). The
// sizer times windows of steps (at least min_window_steps and min_window_seconds) and compares the
// rate of the team it uses, over its whole period, with one window of the other team; the other
// team takes over only if it is faster by switch_margin, since one window of a contended team is a
// noisy figure. The kept team's period doubles each time it is confirmed (up to max_period_windows
// windows), so an idle machine pays one short probe in many windows and a change of load is seen
// within a few seconds. Rate: steps / wall time [1/s]. The team's size never changes the results of
// a step (the kernel's sums have a fixed order), only its speed.
#pragma once
#include <cstdint>

namespace demcal::core {

class TeamSizer {
 public:
  static constexpr int min_window_steps = 8;
  static constexpr double min_window_seconds = 0.05;
  static constexpr double switch_margin = 1.05;
  static constexpr int first_period_windows = 4;
  static constexpr int max_period_windows = 64;

  // full_team ≥ 1: the largest team (the thread count asked for). With 1 there is nothing to choose.
  explicit TeamSizer(int full_team = 1) { reset(full_team); }
  void reset(int full_team);
  int full_team() const { return full_; }
  // The team for the next step.
  int team() const { return probing_ ? other(chosen_) : chosen_; }
  // The wall time [s] of the step just made with team().
  void record(double seconds);
  // Steps recorded in all, and of those made by the full team (for reports).
  std::uint64_t steps() const { return steps_; }
  std::uint64_t full_team_steps() const { return full_steps_; }

 private:
  int other(int team) const { return team == full_ ? 1 : full_; }
  void close_window();

  int full_ = 1, chosen_ = 1;
  bool probing_ = false;
  int period_ = first_period_windows, windows_left_ = 1;
  double period_steps_ = 0.0, period_seconds_ = 0.0;  // of the kept team, this period
  // The first step after a change of team re-splits the work and warms caches: not timed.
  bool skip_next_ = false;
  int window_steps_ = 0;
  double window_seconds_ = 0.0;
  std::uint64_t steps_ = 0, full_steps_ = 0;
};

}  // namespace demcal::core
