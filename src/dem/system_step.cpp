// System's time step: velocity Verlet, moving walls, meshes and kinematic groups, overlap checks.
#include "demcal/dem/system.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <fmt/format.h>
#include <numeric>
#include <string>
#include <omp.h>

#include "demcal/core/error.hpp"
#include "system_internal.hpp"

namespace demcal::dem {

using core::InputError;
using detail::flat_half_kick;
using detail::parallel_threshold;
using detail::rigid_velocity;
using detail::thread_count;

Vec3 System::body_omega(const Body& b, const Eigen::Quaterniond& q) const {
  if (b.rotation_locked) return Vec3::Zero();
  const Eigen::Matrix3d rot = q.toRotationMatrix();
  return rot * (rot.transpose() * b.L).cwiseQuotient(b.inertia);
}

Vec3 System::body_angular_velocity(std::size_t b) const { return body_omega(bodies_[b], bodies_[b].q); }

Vec3 System::body_torque(const Body& b) const {
  Vec3 t = Vec3::Zero();
  for (std::uint32_t k = b.first; k < b.first + b.count; ++k) t += t_[k] + (x_[k] - b.x).cross(f_[k]);
  return t;
}

Vec3 System::body_force(std::size_t b) const {
  Vec3 f = Vec3::Zero();
  for (std::uint32_t k = bodies_[b].first; k < bodies_[b].first + bodies_[b].count; ++k) f += f_[k];
  return f;
}

void System::place_members(const Body& b, const Vec3& omega) {
  const Eigen::Matrix3d rot = b.q.toRotationMatrix();
  for (std::uint32_t k = b.first; k < b.first + b.count; ++k) {
    const Vec3 r = rot * body_offset_[k];
    x_[k] = b.x + r;
    v_[k] = b.v + omega.cross(r);
    w_[k] = omega;
  }
}

void System::kick_bodies(double half) {
  for (Body& b : bodies_) {
    Vec3 f = body_force(static_cast<std::size_t>(&b - bodies_.data()));
    if (options_.air.enabled) f += options_.air.force(b.v, b.drag_diameter);
    f += b.external_force;
    b.v += half * (f / b.mass + options_.gravity);
    if (b.rotation_locked) continue;
    b.L += half * body_torque(b);
    double moment = 0.0;
    for (std::uint32_t k = b.first; k < b.first + b.count; ++k) moment += roll_moment_[k];
    if (moment > 0.0) slow_body_spin(b, moment, half);
  }
}

// Type A on a clump (contact_law.hpp): the moments' sum M [N·m] takes h·M·ω̂ off the angular
// momentum, and a spin it would reverse stops.
void System::slow_body_spin(Body& b, double moment, double h) const {
  const Vec3 w = body_omega(b, b.q);
  const double wn = w.norm();
  if (wn == 0.0) return;
  const Vec3 slowed = b.L - (h * moment / wn) * w;
  Body trial = b;
  trial.L = slowed;
  b.L = body_omega(trial, b.q).dot(w) > 0.0 ? slowed : Vec3::Zero();
}

// Inline (both kicks of step() call it per particle) and without the drag call when air is off.
[[gnu::always_inline]] inline void System::half_kick(std::size_t i, double half, const Vec3& g) {
  Vec3 f = f_[i];
  if (inv_mass_[i] > 0.0) {
    if (options_.air.enabled) f += options_.air.force(v_[i], 2.0 * radius_[i]);
    if (any_external_force_) f += external_f_[i];
  }
  flat_half_kick(v_[i].data(), w_[i].data(), f.data(), t_[i].data(), inv_mass_[i], inv_inertia_[i], roll_moment_[i], half, g);
}

void System::place_group_member(const KinematicGroup& g, std::uint32_t i) const {
  x_[i] = g.origin + g.turned * group_ref_[i];
  v_[i] = rigid_velocity(g, x_[i]);
}

void System::sync_groups() const {
  for (KinematicGroup& g : groups_) {
    if (!g.stale) continue;
    for (std::uint32_t i : g.members) place_group_member(g, i);
    g.stale = false;
  }
  groups_stale_ = false;
}

double System::move_groups(double dt) {
  double max_disp2 = 0.0;
  for (KinematicGroup& g : groups_) {
    const double wn = g.angular_velocity.norm();
    if (wn == 0.0 && g.velocity.squaredNorm() == 0.0) continue;
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(wn * dt, wn > 0.0 ? Vec3(g.angular_velocity / wn) : Vec3::UnitZ())
                                     .toRotationMatrix();
    const Vec3 pivot = g.pivot + dt * g.velocity;
    g.origin = pivot + turn * (g.origin - g.pivot);
    g.turned = turn * g.turned;
    g.pivot = pivot;
    for (std::uint32_t i : g.near) place_group_member(g, i);
    if (g.near.size() < g.members.size()) g.stale = groups_stale_ = true;
    const double bound = (g.origin - g.origin_built).norm() + (g.turned - g.turned_built).norm() * g.extent;
    max_disp2 = std::max(max_disp2, bound * bound);
  }
  return max_disp2;
}

int System::team_size() const {
  const int full = thread_count(options_);
  return options_.adapt_threads && team_sizer_.full_team() == full ? team_sizer_.team() : full;
}

// A step of a system too small for the parallel path, or with one thread asked for, is not timed
// (a clock read is a few % of a single seed's step).
void System::step() {
  const int full = thread_count(options_);
  if (!options_.adapt_threads || full == 1 || x_.size() < parallel_threshold) {
    advance();
    return;
  }
  if (team_sizer_.full_team() != full) team_sizer_.reset(full);
  const auto start = std::chrono::steady_clock::now();
  advance();
  team_sizer_.record(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

void System::advance() {
  if (!(dt_ > 0.0)) throw InputError("time_step", "must be set (set_time_step) before stepping");
  if (!list_valid_) {
    validate_time_step();
    rebuild_neighbours();
  }
  if (!forces_valid_) {
    compute_forces();
    forces_valid_ = true;
  }
  const double dt = dt_, half = 0.5 * dt_;
  const Vec3 g = options_.gravity;
  double max_disp2 = 0.0;
  const int nt = team_size();
  kick_bodies(half);
  drift_bodies(dt, half);
  // As in compute_forces: no OpenMP region at all for small systems (a one-thread team costs futex calls).
  const std::size_t n_moving = moving_.size();
  const bool parallel = n_moving >= parallel_threshold && nt > 1;
  // Every particle moves as a free sphere with F/m + g alone (no clumps, air or external forces):
  // the kicks run over flat arrays, vectorised, instead of per particle through half_kick (with the
  // same arithmetic).
  const bool flat_kicks = bodies_.empty() && n_moving == x_.size() && !options_.air.enabled && !any_external_force_;
  // The walls move first: the kicks do not read them, and the flat kicks' step kicks inside the
  // force region (compute_forces with both kicks), after which the walls must be in place.
  move_walls(dt);
  time_ += dt;
  if (flat_kicks) {
    // One parallel region for the whole step (the opening kick, the forces, the closing kick),
    // not one for the kicks and one for the forces: each region costs its fork and join, a sizeable
    // part of a bed's step on two threads. A step that needs a new list leaves it
    // after the kick, and the forces follow the rebuild.
    if (!compute_forces(true, true)) {
      rebuild_neighbours();
      compute_forces(true);
    }
    if (non_finite_ || !(worst_overlap_ratio_ <= options_.max_overlap_fraction)) report_instability();
    return;
  }
  if (parallel) {
#pragma omp parallel num_threads(nt) reduction(max : max_disp2)
    kick_and_drift_particles(n_moving, dt, half, g, max_disp2);
  } else {
    kick_and_drift_particles(n_moving, dt, half, g, max_disp2);
  }
  max_disp2 = std::max(max_disp2, move_groups(dt));
  if (!list_holds_after(max_disp2)) rebuild_neighbours();
  compute_forces();
  kick_bodies(half);
  for (const Body& b : bodies_) place_members(b, body_omega(b, b.q));
  bool bad = false;
  if (parallel) {
#pragma omp parallel num_threads(nt) reduction(|| : bad)
    close_kick_particles(n_moving, half, g, bad);
  } else {
    close_kick_particles(n_moving, half, g, bad);
  }
  non_finite_ = bad;
  if (bad || !(worst_overlap_ratio_ <= options_.max_overlap_fraction)) report_instability();
}

// Turns every clump (a midpoint rotation of its orientation) and moves it by one step dt, with its
// members; half = dt/2.
void System::drift_bodies(double dt, double half) {
  for (Body& b : bodies_) {
    if (!b.rotation_locked) {
      auto turn = [&](const Eigen::Quaterniond& q0, const Vec3& omega, double h) {
        const double angle = omega.norm() * h;
        return angle > 0.0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, omega.normalized())) * q0 : q0;
      };
      const Eigen::Quaterniond q_mid = turn(b.q, body_omega(b, b.q), half);
      b.q = turn(b.q, body_omega(b, q_mid), dt).normalized();
    }
    b.x += dt * b.v;
    place_members(b, body_omega(b, b.q));
  }
}

// The opening half-kick and the drift of moving_[0 .. n_moving) outside clumps, and the largest
// squared displacement of a moving particle since the list was built into max_disp2. An orphaned
// work-sharing loop: step calls it from every thread of its parallel region, or alone.
void System::kick_and_drift_particles(std::size_t n_moving, double dt, double half, const Vec3& g,
                                      double& max_disp2) {
#pragma omp for schedule(static) nowait
  for (std::size_t q = 0; q < n_moving; ++q) {
    const std::size_t i = moving_[q];
    if (body_of_[i] < 0) {
      half_kick(i, half, g);
      x_[i] += dt * v_[i];
    }
    max_disp2 = std::max(max_disp2, (x_[i] - x_build_[i]).squaredNorm());
  }
}

// The closing half-kick of moving_[0 .. n_moving) outside clumps; bad becomes true if any of their
// x, v or ω is not finite. An orphaned work-sharing loop, as kick_and_drift_particles.
void System::close_kick_particles(std::size_t n_moving, double half, const Vec3& g, bool& bad) {
  // u − u is 0 for a finite u and NaN for ±inf or NaN, so one sum per particle replaces nine
  // tests and branches; the sum never overflows (it only ever adds zeros) and stays NaN once NaN.
  double probe = 0.0;
#pragma omp for schedule(static) nowait
  for (std::size_t q = 0; q < n_moving; ++q) {
    const std::size_t i = moving_[q];
    if (body_of_[i] < 0) half_kick(i, half, g);
    probe += ((x_[i] - x_[i]) + (v_[i] - v_[i]) + (w_[i] - w_[i])).sum();
  }
  bad = bad || !(probe == 0.0);
}

void System::move_walls(double dt) {
  for (PlaneWall& w : walls_) {
    const double wn = w.angular_velocity.norm();
    if (wn > 0.0) {
      const Eigen::AngleAxisd turn(wn * dt, w.angular_velocity / wn);
      w.point = w.pivot + turn * (w.point - w.pivot);
      w.normal = (turn * w.normal).normalized();
    }
    w.point += dt * w.velocity;
    w.pivot += dt * w.velocity;
  }
  for (MeshWall& m : meshes_) {
    const double wn = m.angular_velocity.norm();
    const bool moves = wn > 0.0 || m.velocity.squaredNorm() > 0.0;
    if (!moves) continue;  // a translation, even by zero, invalidates the mesh's search grid
    if (wn > 0.0) m.mesh.rotate(m.pivot, m.angular_velocity / wn, wn * dt);
    m.mesh.translate(dt * m.velocity);
    m.pivot += dt * m.velocity;
    mesh_reach_ = -1.0;  // grids and boxes follow the mesh
    mesh_near_valid_ = false;
  }
}

void System::report_instability() const {
  sync_if_stale();
  const std::string when = fmt::format("at t = {:.6g} s (time step {:.3g} s, Rayleigh time {:.3g} s)",
                                       time_, dt_, rayleigh_time());
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (!x_[i].allFinite() || !v_[i].allFinite() || !w_[i].allFinite() || !f_[i].allFinite())
      throw InstabilityError(fmt::format(
          "instability: particle {} has a non-finite position, velocity or force {} (position ({:.6g}, {:.6g}, {:.6g}))",
          id_of_[i], when, x_build_[i][0], x_build_[i][1], x_build_[i][2]));
  const double lim = options_.max_overlap_fraction;
  for (std::size_t p = 0; p < pair_i_.size(); ++p) {
    const std::uint32_t i = pair_i_[p], j = pair_j_[p];
    const double overlap = radius_[i] + radius_[j] - pair_vector(p).norm();
    const double ratio = overlap / std::min(radius_[i], radius_[j]);
    if (ratio > lim)
      throw InstabilityError(fmt::format(
          "instability: particles {} and {} overlap by {:.3g} m = {:.3g} of the smaller radius "
          "(limit {}) near ({:.6g}, {:.6g}, {:.6g}) {}; reduce the time step or the impact speed, or "
          "raise max_overlap_fraction",
          id_of_[i], id_of_[j], overlap, ratio, lim, x_[i][0], x_[i][1], x_[i][2], when));
  }
  for (std::size_t i = 0; i < x_.size(); ++i)
    for (std::size_t k = 0; k < walls_.size(); ++k) {
      const double overlap = wall_overlap(i, walls_[k]);
      if (overlap / radius_[i] > lim)
        throw InstabilityError(fmt::format(
            "instability: particle {} overlaps wall {} by {:.3g} m = {:.3g} of its radius (limit {}) at "
            "({:.6g}, {:.6g}, {:.6g}) {}; reduce the time step or the impact speed",
            id_of_[i], k, overlap, overlap / radius_[i], lim, x_[i][0], x_[i][1], x_[i][2], when));
    }
  for (std::size_t i = 0; i < x_.size(); ++i)
    for (std::size_t k = 0; k < meshes_.size(); ++k)
      for (const MeshContact& mc : meshes_[k].mesh.sphere_contacts(x_[i], radius_[i]))
        if ((radius_[i] - mc.distance) / radius_[i] > lim)
          throw InstabilityError(fmt::format(
              "instability: particle {} overlaps mesh {} (triangle {}) by {:.3g} of its radius (limit {}) at "
              "({:.6g}, {:.6g}, {:.6g}) {}; reduce the time step or the impact speed",
              id_of_[i], k, mc.triangle, (radius_[i] - mc.distance) / radius_[i], lim, x_[i][0], x_[i][1], x_[i][2], when));
  throw InstabilityError("instability detected " + when);
}

void System::check_no_overlaps(const OverlapAllowance& allowed) const {
  sync_if_stale();
  const auto body = [&](std::size_t i) {
    return body_of_[i] >= 0 ? BodyRef{BodyRef::Kind::clump, static_cast<std::size_t>(body_of_[i])} : BodyRef{BodyRef::Kind::particle, id_of_[i]};
  };
  const auto meant = [&](const BodyRef& a, const BodyRef& b, double overlap) { return allowed && allowed(a, b, overlap); };
  const std::size_t n = x_.size();
  auto min_image = [&](Vec3 d) {
    for (int a = 0; a < 3; ++a)
      if (periodic_[a]) {
        const double len = box_hi_[a] - box_lo_[a];
        d[a] -= len * std::nearbyint(d[a] / len);
      }
    return d;
  };
  // Sweep along the non-periodic axis of largest extent (a flat bed swept along its thin axis would
  // compare every pair); all-periodic falls back to all pairs.
  int axis = -1;
  double extent = -1.0;
  for (int a : {2, 1, 0}) {
    if (periodic_[a] || n == 0) continue;
    const auto [lo, hi] = std::minmax_element(x_.begin(), x_.end(), [&](const Vec3& p, const Vec3& q) { return p[a] < q[a]; });
    if ((*hi)[a] - (*lo)[a] > extent) {
      extent = (*hi)[a] - (*lo)[a];
      axis = a;
    }
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  double rmax = 0.0;
  for (double r : radius_) rmax = std::max(rmax, r);
  if (axis >= 0) std::sort(order.begin(), order.end(), [&](auto a, auto b) { return x_[a][axis] < x_[b][axis]; });
  for (std::size_t qa = 0; qa < n; ++qa) {
    const std::size_t i = order[qa];
    for (std::size_t qb = qa + 1; qb < n; ++qb) {
      const std::size_t j = order[qb];
      if (axis >= 0 && x_[j][axis] - x_[i][axis] > 2.0 * rmax) break;
      if (body_of_[i] >= 0 && body_of_[i] == body_of_[j]) continue;
      const double d = min_image(x_[i] - x_[j]).norm();
      if (d < radius_[i] + radius_[j] && !meant(body(i), body(j), radius_[i] + radius_[j] - d))
        throw InputError(fmt::format("particles[{}]", std::max(id_of_[i], id_of_[j])),
                         fmt::format("overlaps particle {} by {:.3g} m in the initial state", std::min(id_of_[i], id_of_[j]),
                                     radius_[i] + radius_[j] - d));
    }
    for (std::size_t k = 0; k < meshes_.size(); ++k)
      for (const MeshContact& mc : meshes_[k].mesh.sphere_contacts(x_[i], radius_[i]))
        if (!meant(body(i), BodyRef{BodyRef::Kind::mesh, k}, radius_[i] - mc.distance))
          throw InputError(fmt::format("particles[{}]", id_of_[i]),
                           fmt::format("overlaps mesh {} (triangle {}) by {:.3g} m in the initial state", k, mc.triangle,
                                       radius_[i] - mc.distance));
    for (std::size_t k = 0; k < walls_.size(); ++k) {
      const double overlap = wall_overlap(i, walls_[k]);
      if (overlap > 0.0 && !meant(body(i), BodyRef{BodyRef::Kind::wall, k}, overlap))
        throw InputError(fmt::format("particles[{}]", id_of_[i]),
                         fmt::format("overlaps wall {} by {:.3g} m in the initial state", k, overlap));
    }
  }
}

}  // namespace demcal::dem
