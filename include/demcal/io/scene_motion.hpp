// Motion schedules of a scene at run time: x_body(t) = x_0 + ∫ v(t') dt' with v piecewise constant
// [m/s] (and ω [rad/s] about the pivot), gravity g(t) piecewise constant [m/s²].
#pragma once
#include <cstddef>
#include <vector>

#include "demcal/dem/system.hpp"
#include "demcal/io/scene.hpp"

namespace demcal::io {

class MotionSchedule {
public:
  explicit MotionSchedule(const SceneConfig& scene);
  // Before each step: the segment and gravity in force at the step's start, set where they change.
  void apply(dem::System& sys);
  bool empty() const { return driven_.empty() && changes_.empty(); }

private:
  struct Driven {
    dem::System::BodyRef body;
    std::vector<MotionSegment> segments;
    std::size_t segment = 0;
    bool applied = false;
  };
  std::vector<Driven> driven_;
  std::vector<GravityChange> changes_;
  std::size_t next_change_ = 0;
};

}  // namespace demcal::io
