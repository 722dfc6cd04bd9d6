// TeamSizer: the full team against one thread, by the rate of alternate windows of steps.
#include "demcal/core/team_sizer.hpp"

#include <algorithm>

namespace demcal::core {

void TeamSizer::reset(int full_team) {
  full_ = chosen_ = std::max(1, full_team);
  probing_ = skip_next_ = false;
  period_ = first_period_windows;
  windows_left_ = 1;
  period_steps_ = period_seconds_ = window_seconds_ = 0.0;
  window_steps_ = 0;
  steps_ = full_steps_ = 0;
}

void TeamSizer::record(double seconds) {
  ++steps_;
  if (team() == full_) ++full_steps_;
  if (full_ == 1) return;
  if (skip_next_) {
    skip_next_ = false;
    return;
  }
  ++window_steps_;
  window_seconds_ += seconds;
  if (window_steps_ < min_window_steps || window_seconds_ < min_window_seconds) return;
  close_window();
}

// A window of the kept team counts down its period; at its end, one window of the other team.
void TeamSizer::close_window() {
  const double steps = window_steps_, seconds = window_seconds_;
  window_steps_ = 0;
  window_seconds_ = 0.0;
  if (!probing_) {
    period_steps_ += steps, period_seconds_ += seconds;
    if (--windows_left_ > 0) return;
    probing_ = true;
    skip_next_ = true;
    return;
  }
  probing_ = false;
  skip_next_ = true;
  if (steps / seconds > switch_margin * period_steps_ / period_seconds_) {
    chosen_ = other(chosen_);
    period_ = first_period_windows;
  } else {
    period_ = std::min(2 * period_, max_period_windows);
  }
  windows_left_ = period_;
  period_steps_ = period_seconds_ = 0.0;
}

}  // namespace demcal::core
