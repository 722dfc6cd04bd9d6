// System: construction, adding spheres, clumps, walls, meshes and kinematic groups, settings, time step.
#include "demcal/dem/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <fmt/format.h>
#include <limits>
#include <numbers>

#include "demcal/core/error.hpp"
#include "demcal/dem/time_step.hpp"
#include "system_internal.hpp"

namespace demcal::dem {

using core::InputError;
using detail::rigid_velocity;

System::System(InteractionTable table, SystemOptions options)
    : table_(std::move(table)), options_(options) {
  core::require_in_range("options.skin_fraction", options_.skin_fraction, 0.0, 10.0);
  core::require_in_range("options.max_overlap_fraction", options_.max_overlap_fraction, 1e-6, 1.0);
  core::require_in_range("options.max_time_step_fraction", options_.max_time_step_fraction, 1e-6, 10.0);
  if (options_.air.enabled) validate(options_.air, "options.air");
  for (std::size_t i = 0; i < table_.size(); ++i)
    for (std::size_t j = 0; j < table_.size(); ++j)
      if (!table_.is_set(i, j))
        throw InputError(fmt::format("interactions[{},{}]", i, j),
                         "every material pair needs interaction parameters");
  for (std::size_t a = 0; a < table_.size(); ++a)
    for (std::size_t b = 0; b < table_.size(); ++b) {
      const PairParams& q = table_.pair(a, b).params;
      if ((q.normal == NormalModel::jkr && q.surface_energy > 0.0) || q.restitution_velocity_exponent > 0.0 ||
          q.rolling != RollingModel::none)
        plain_pairs_ = false;
      if (q.rolling == RollingModel::constant_torque) implicit_rolling_ = true;
    }
}

std::size_t System::add_sphere(const SphereSpec& s) {
  const std::string field = fmt::format("particles[{}]", x_.size());
  if (!std::isfinite(s.radius) || s.radius <= 0.0)
    throw InputError(field + ".radius", fmt::format("value {} must be finite and > 0", s.radius));
  if (s.material >= table_.size())
    throw InputError(field + ".material",
                     fmt::format("index {} must be < {} (number of materials)", s.material, table_.size()));
  if (table_.material(s.material).rigid())
    throw InputError(field + ".material", fmt::format("'{}' is rigid: a rigid material is for walls and meshes, not particles",
                                                      table_.material(s.material).name));
  if (!s.position.allFinite() || !s.velocity.allFinite() || !s.angular_velocity.allFinite())
    throw InputError(field, "position and velocities must be finite");
  const double m = table_.material(s.material).density * 4.0 / 3.0 * std::numbers::pi *
                   s.radius * s.radius * s.radius;
  slot_of_.push_back(static_cast<std::uint32_t>(x_.size()));  // appended: slot and index agree
  id_of_.push_back(static_cast<std::uint32_t>(x_.size()));
  x_.push_back(s.position);
  v_.push_back(s.velocity);
  w_.push_back(s.angular_velocity);
  f_.push_back(Vec3::Zero());
  t_.push_back(Vec3::Zero());
  roll_moment_.push_back(0.0);
  external_f_.push_back(Vec3::Zero());
  group_ref_.push_back(Vec3::Zero());
  x_build_.push_back(s.position);
  radius_.push_back(s.radius);
  mass_.push_back(m);
  inv_mass_.push_back(s.fixed ? 0.0 : 1.0 / m);
  inv_inertia_.push_back(s.rotation_locked || s.fixed ? 0.0 : 1.0 / (0.4 * m * s.radius * s.radius));
  material_.push_back(static_cast<std::uint32_t>(s.material));
  fixed_.push_back(s.fixed ? 1 : 0);
  group_of_.push_back(-1);
  body_of_.push_back(-1);
  body_offset_.push_back(Vec3::Zero());
  mesh_hist_.emplace_back();
  mesh_slot_.resize(x_.size() * meshes_.size(), Vec3::Zero());
  if (s.radius > mesh_reach_) mesh_reach_ = -1.0;  // the mesh search grids must cover the new radius
  wall_hist_.resize(x_.size() * walls_.size());
  wall_slot_.resize(x_.size() * walls_.size(), Vec3::Zero());
  wall_active_.resize(x_.size() * walls_.size(), 0);
  list_valid_ = false;
  mesh_near_valid_ = false;
  forces_valid_ = false;
  return x_.size() - 1;
}

std::size_t System::add_clump(const ClumpTemplate& clump, const ClumpSpec& spec) {
  const std::string field = fmt::format("clumps[{}]", bodies_.size());
  if (clump.spheres.empty() || !(clump.density > 0.0) || !(clump.properties.mass > 0.0))
    throw InputError(field, "the clump template has no spheres or no mass");
  if (spec.material >= table_.size())
    throw InputError(field + ".material",
                     fmt::format("index {} must be < {} (number of materials)", spec.material, table_.size()));
  if (table_.material(spec.material).rigid())
    throw InputError(field + ".material", fmt::format("'{}' is rigid: a rigid material is for walls and meshes, not clumps",
                                                      table_.material(spec.material).name));
  if (!spec.position.allFinite() || !spec.velocity.allFinite() || !spec.angular_velocity.allFinite() ||
      !spec.orientation.coeffs().allFinite() || spec.orientation.norm() < 1e-12)
    throw InputError(field, "position, orientation and velocities must be finite (orientation non-zero)");
  const double density_ratio = table_.material(spec.material).density / clump.density;
  Body b;
  b.x = spec.position;
  b.v = spec.velocity;
  b.q = spec.orientation.normalized();
  b.mass = clump.properties.mass * density_ratio;
  b.inertia = clump.properties.principal_moments * density_ratio;
  b.rotation_locked = spec.rotation_locked;
  b.drag_diameter = std::cbrt(6.0 * clump.properties.volume / std::numbers::pi);
  const Eigen::Matrix3d rot = b.q.toRotationMatrix();
  b.L = spec.rotation_locked ? Vec3::Zero() : Vec3(rot * b.inertia.cwiseProduct(rot.transpose() * spec.angular_velocity));
  b.first = b.first_id = static_cast<std::uint32_t>(x_.size());
  b.count = static_cast<std::uint32_t>(clump.spheres.size());
  const long id = static_cast<long>(bodies_.size());
  const Vec3 omega = spec.rotation_locked ? Vec3::Zero() : spec.angular_velocity;
  for (const ClumpSphere& cs : clump.spheres) {
    SphereSpec sp;
    sp.radius = cs.radius;
    sp.material = spec.material;
    const Vec3 r = rot * cs.center;
    sp.position = b.x + r;
    sp.velocity = b.v + omega.cross(r);
    sp.angular_velocity = omega;
    const std::size_t i = slot_of_[add_sphere(sp)];
    body_of_[i] = id;
    body_offset_[i] = cs.center;
    // The contact law sees the body's mass (damping uses m*) and a representative inverse inertia
    // (the type A cap and type C rolling inertia); forces are applied to the body, not the member.
    inv_mass_[i] = 1.0 / b.mass;
    inv_inertia_[i] = spec.rotation_locked ? 0.0 : 3.0 / b.inertia.sum();
  }
  bodies_.push_back(b);
  return bodies_.size() - 1;
}

void System::set_external_force(std::size_t i, const Vec3& f) {
  if (i >= x_.size()) throw InputError("external_force", fmt::format("particle {} must be < {}", i, x_.size()));
  const std::uint32_t k = slot_of_[i];
  if (body_of_[k] >= 0)
    throw InputError("external_force", fmt::format("particle {} is a member of clump {}: set the body's force", i, body_of_[k]));
  if (!f.allFinite()) throw InputError("external_force", fmt::format("force on particle {} must be finite", i));
  external_f_[k] = f;
  any_external_force_ = true;
}

void System::set_body_external_force(std::size_t b, const Vec3& f) {
  if (b >= bodies_.size()) throw InputError("external_force", fmt::format("clump {} must be < {}", b, bodies_.size()));
  if (!f.allFinite()) throw InputError("external_force", fmt::format("force on clump {} must be finite", b));
  bodies_[b].external_force = f;
}

void System::clear_external_forces() {
  std::fill(external_f_.begin(), external_f_.end(), Vec3::Zero());
  any_external_force_ = false;
  for (Body& b : bodies_) b.external_force = Vec3::Zero();
}

void System::set_body_velocity(std::size_t b, const Vec3& v, const Vec3& angular_velocity) {
  Body& body = bodies_.at(b);
  if (!v.allFinite() || !angular_velocity.allFinite())
    throw InputError(fmt::format("clumps[{}]", b), "velocities must be finite");
  body.v = v;
  const Eigen::Matrix3d rot = body.q.toRotationMatrix();
  body.L = body.rotation_locked ? Vec3::Zero()
                                : Vec3(rot * body.inertia.cwiseProduct(rot.transpose() * angular_velocity));
  place_members(body, body_omega(body, body.q));
  forces_valid_ = false;
}

// Plane walls and meshes move the same way: translation plus rotation about an axis through a pivot.
template <class Wall>
void System::set_motion(Wall& w, const std::string& field, const Vec3& velocity, const Vec3& angular_velocity,
                        const Vec3& pivot) {
  if (!velocity.allFinite() || !angular_velocity.allFinite() || !pivot.allFinite())
    throw InputError(field, "velocity, angular velocity and pivot must be finite");
  w.velocity = velocity;
  w.angular_velocity = angular_velocity;
  w.pivot = pivot;
  forces_valid_ = false;
}

void System::set_wall_motion(std::size_t k, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot) {
  if (k >= walls_.size()) throw InputError("walls", fmt::format("index {} must be < {}", k, walls_.size()));
  set_motion(walls_[k], fmt::format("walls[{}]", k), velocity, angular_velocity, pivot);
}

std::size_t System::add_kinematic_group(const std::vector<std::size_t>& fixed_spheres) {
  const std::string field = fmt::format("kinematic_groups[{}]", groups_.size());
  KinematicGroup g;
  for (std::size_t id : fixed_spheres) {
    if (id >= x_.size()) throw InputError(field, fmt::format("particle {} must be < {}", id, x_.size()));
    const std::uint32_t i = slot_of_[id];
    if (!fixed_[i]) throw InputError(field, fmt::format("particle {} must be a fixed sphere", id));
    if (group_of_[i] >= 0) throw InputError(field, fmt::format("particle {} is already in group {}", id, group_of_[i]));
    group_of_[i] = static_cast<std::int32_t>(groups_.size());
    g.members.push_back(i);
  }
  sync_groups();
  Vec3 centroid = Vec3::Zero();
  for (std::uint32_t i : g.members) centroid += x_[i];
  if (!g.members.empty()) centroid /= static_cast<double>(g.members.size());
  g.origin = g.origin_built = centroid;
  for (std::uint32_t i : g.members) {
    group_ref_[i] = x_[i] - centroid;
    g.extent = std::max(g.extent, group_ref_[i].norm());
  }
  groups_.push_back(std::move(g));
  list_valid_ = false;
  return groups_.size() - 1;
}

void System::set_group_motion(std::size_t k, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot) {
  if (k >= groups_.size()) throw InputError("kinematic_groups", fmt::format("index {} must be < {}", k, groups_.size()));
  sync_groups();
  KinematicGroup& g = groups_[k];
  set_motion(g, fmt::format("kinematic_groups[{}]", k), velocity, angular_velocity, pivot);
  for (std::uint32_t i : g.members) {
    v_[i] = rigid_velocity(g, x_[i]);
    w_[i] = g.angular_velocity;
  }
}

std::size_t System::add_mesh(MeshWall m) {
  const std::string field = fmt::format("meshes[{}]", meshes_.size());
  if (m.material >= table_.size())
    throw InputError(field + ".material", fmt::format("index {} must be < {}", m.material, table_.size()));
  if (m.mesh.triangle_count() == 0) throw InputError(field, "the mesh has no triangles");
  if (!m.velocity.allFinite() || !m.angular_velocity.allFinite() || !m.pivot.allFinite())
    throw InputError(field, "velocity, angular velocity and pivot must be finite");
  meshes_.push_back(std::move(m));
  mesh_box_.emplace_back();
  // Re-lay the per-(particle, mesh) force slots for the new mesh count.
  mesh_slot_.assign(x_.size() * meshes_.size(), Vec3::Zero());
  mesh_reach_ = -1.0;
  mesh_near_valid_ = false;
  forces_valid_ = false;
  return meshes_.size() - 1;
}

void System::set_mesh_motion(std::size_t k, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot) {
  if (k >= meshes_.size()) throw InputError("meshes", fmt::format("index {} must be < {}", k, meshes_.size()));
  set_motion(meshes_[k], fmt::format("meshes[{}]", k), velocity, angular_velocity, pivot);
}

void System::prepare_meshes() {
  double rmax = 0.0;
  for (double r : radius_) rmax = std::max(rmax, r);
  const double reach = rmax + table_.max_jkr_gap_coefficient() * std::cbrt(std::max(rmax, 0.0)) + 1e-12;
  mesh_reach_ = reach;
  // Cells wide enough for the build's query (reach + skin, mark_particles_near_meshes) to use the grid.
  mesh_grid_skin_ = skin_;
  for (std::size_t k = 0; k < meshes_.size(); ++k) {
    meshes_[k].mesh.prepare(reach + skin_);
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const Vec3& v : meshes_[k].mesh.vertices()) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    mesh_box_[k] = {lo - Vec3::Constant(reach), hi + Vec3::Constant(reach)};
  }
}

std::size_t System::add_wall(const PlaneWall& w) {
  const std::string field = fmt::format("walls[{}]", walls_.size());
  if (w.material >= table_.size())
    throw InputError(field + ".material", fmt::format("index {} must be < {}", w.material, table_.size()));
  const double nn = w.normal.norm();
  if (!std::isfinite(nn) || nn < 1e-12) throw InputError(field + ".normal", "must be a non-zero vector");
  if (!w.point.allFinite() || !w.velocity.allFinite() || !w.angular_velocity.allFinite() || !w.pivot.allFinite())
    throw InputError(field, "point, velocity, angular velocity and pivot must be finite");
  if (!std::isfinite(w.radius) || w.radius < 0.0)
    throw InputError(field + ".radius", fmt::format("value {} must be >= 0 (0 = unbounded plane)", w.radius));
  PlaneWall c = w;
  c.normal /= nn;
  const std::size_t nw_old = walls_.size(), nw = nw_old + 1;
  std::vector<ContactHistory> hist(x_.size() * nw);
  std::vector<Vec3> slot(x_.size() * nw, Vec3::Zero());
  std::vector<char> act(x_.size() * nw, 0);
  for (std::size_t i = 0; i < x_.size(); ++i)
    for (std::size_t k = 0; k < nw_old; ++k) {
      hist[i * nw + k] = wall_hist_[i * nw_old + k];
      act[i * nw + k] = wall_active_[i * nw_old + k];
    }
  wall_hist_ = std::move(hist);
  wall_slot_ = std::move(slot);
  wall_active_ = std::move(act);
  walls_.push_back(c);
  forces_valid_ = false;
  return nw_old;
}

void System::set_periodic(int axis, double lo, double hi) {
  core::require_in_range("periodic.axis", static_cast<long long>(axis), 0LL, 2LL);
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi <= lo)
    throw InputError("periodic", fmt::format("axis {}: need finite lo < hi, got [{}, {})", axis, lo, hi));
  periodic_[axis] = true;
  box_lo_[axis] = lo;
  box_hi_[axis] = hi;
  list_valid_ = false;
  forces_valid_ = false;
}

void System::set_scaling(const ParticleScaling& s) {
  validate(s, "scaling");
  scaling_ = s;
}

double System::rayleigh_time() const {
  double t = std::numeric_limits<double>::infinity(), t_all = t;
  for (std::size_t i = 0; i < x_.size(); ++i) {
    const double ti = dem::rayleigh_time(radius_[i], table_.material(material_[i]));
    t_all = std::min(t_all, ti);
    if (group_of_[i] < 0) t = std::min(t, ti);
  }
  return std::isfinite(t) ? t : t_all;
}

void System::set_time_step(double dt) {
  if (!std::isfinite(dt) || dt <= 0.0)
    throw InputError("time_step", fmt::format("value {} must be finite and > 0", dt));
  dt_ = dt;
  validate_time_step();
  forces_valid_ = false;  // velocity-dependent kernels use Δt
}

void System::validate_time_step() const {
  if (x_.empty()) return;
  const double bound = options_.max_time_step_fraction * rayleigh_time();
  if (dt_ > bound)
    throw InputError("time_step",
                     fmt::format("value {} s exceeds the stability bound {} s ({} x the Rayleigh time {} s)",
                                 dt_, bound, options_.max_time_step_fraction, rayleigh_time()));
}

}  // namespace demcal::dem
