// System's diagnostics: the forces on walls and meshes, energies and momenta.
#include "demcal/dem/system.hpp"

#include <cmath>
#include <cstddef>

#include "system_internal.hpp"

namespace demcal::dem {

Vec3 System::mesh_force(std::size_t k) const {
  Vec3 s = Vec3::Zero();
  for (std::size_t i = 0; i < x_.size(); ++i) s -= mesh_slot_[i * meshes_.size() + k];
  return s;
}

Vec3 System::wall_force(std::size_t k) const {
  Vec3 s = Vec3::Zero();
  for (std::size_t i = 0; i < x_.size(); ++i) s -= wall_slot_[i * walls_.size() + k];
  return s;
}

double System::kinetic_energy() const {
  sync_if_stale();
  double e = 0.0;
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (body_of_[i] < 0) e += 0.5 * mass_[i] * v_[i].squaredNorm();
  for (const Body& b : bodies_) e += 0.5 * b.mass * b.v.squaredNorm();
  return e;
}

double System::rotational_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (body_of_[i] < 0 && inv_inertia_[i] > 0.0) e += 0.5 / inv_inertia_[i] * w_[i].squaredNorm();
  for (const Body& b : bodies_) e += 0.5 * body_omega(b, b.q).dot(b.L);
  return e;
}

double System::gravitational_energy() const {
  sync_if_stale();
  double e = 0.0;
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (body_of_[i] < 0) e -= mass_[i] * options_.gravity.dot(x_[i]);
  for (const Body& b : bodies_) e -= b.mass * options_.gravity.dot(b.x);
  return e;
}

double System::elastic_energy() const {
  sync_if_stale();
  auto hertz = [](const PairConstants& k, double r_eff, double overlap) {
    return overlap > 0.0 && k.params.normal == NormalModel::hertz
               ? 8.0 / 15.0 * k.e_star * std::sqrt(r_eff) * std::pow(overlap, 2.5)
               : 0.0;
  };
  double e = 0.0;
  for (std::size_t p = 0; p < pair_i_.size(); ++p) {
    const std::uint32_t i = pair_i_[p], j = pair_j_[p];
    e += hertz(table_.pair(material_[i], material_[j]), effective_radius(radius_[i], radius_[j]),
               radius_[i] + radius_[j] - pair_vector(p).norm());
  }
  for (std::size_t i = 0; i < x_.size(); ++i)
    for (const PlaneWall& w : walls_)
      e += hertz(table_.pair(material_[i], w.material), radius_[i], wall_overlap(i, w));
  return e;
}

Vec3 System::momentum() const {
  sync_if_stale();
  Vec3 p = Vec3::Zero();
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (body_of_[i] < 0) p += mass_[i] * v_[i];
  for (const Body& b : bodies_) p += b.mass * b.v;
  return p;
}

Vec3 System::angular_momentum() const {
  sync_if_stale();
  Vec3 l = Vec3::Zero();
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (body_of_[i] >= 0) continue;
    l += mass_[i] * x_[i].cross(v_[i]);
    if (inv_inertia_[i] > 0.0) l += w_[i] / inv_inertia_[i];
  }
  for (const Body& b : bodies_) l += b.mass * b.x.cross(b.v) + b.L;
  return l;
}

}  // namespace demcal::dem
