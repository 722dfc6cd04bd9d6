// Motion schedules of a scene at run time: each wall's, mesh's or fixed sphere's piecewise-constant
// velocity, and gravity changes, applied at the first step that starts at or after their times.
#include "demcal/io/scene_motion.hpp"

#include <fmt/format.h>

#include "scene_internal.hpp"

namespace demcal::io {

MotionSchedule::MotionSchedule(const SceneConfig& scene) : changes_(scene.gravity_changes) {
  for (std::size_t k = 0; k < scene.motions.size(); ++k)
    driven_.push_back({detail::scene_body(scene, scene.motions[k].body, fmt::format("motions[{}].body", k)), scene.motions[k].segments, 0, false});
}

void MotionSchedule::apply(dem::System& sys) {
  using Kind = dem::System::BodyRef::Kind;
  const double t = sys.time() + 1e-9 * sys.time_step();  // a step starting at a change's time (to round-off) takes it
  for (Driven& d : driven_) {
    std::size_t k = 0;  // the segment in force; segments.size(): past the last one's end, at rest
    while (k < d.segments.size() && t >= d.segments[k].until) ++k;
    if (d.applied && k == d.segment) continue;
    d.segment = k;
    d.applied = true;
    const bool moving = k < d.segments.size();
    const dem::Vec3 v = moving ? d.segments[k].velocity : dem::Vec3::Zero(), w = moving ? d.segments[k].angular_velocity : dem::Vec3::Zero();
    const std::size_t i = d.body.index;
    if (d.body.kind == Kind::wall) sys.set_wall_motion(i, v, w, sys.wall(i).pivot);
    else if (d.body.kind == Kind::mesh) sys.set_mesh_motion(i, v, w, sys.mesh(i).pivot);
    else sys.set_velocity(i, v), sys.set_angular_velocity(i, w);
  }
  while (next_change_ < changes_.size() && t >= changes_[next_change_].at) sys.set_gravity(changes_[next_change_++].gravity);
}

}  // namespace demcal::io
