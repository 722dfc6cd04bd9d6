// System::for_each_contact: the contacts of the last force evaluation with their geometry and forces.
//
// Nothing is evaluated again: a contact law re-run after the step would see the tangential spring
// already advanced and the end-of-step velocities (the forces used the half-step ones), so its force
// would not be the one applied. The kernels keep every contact's applied force (the plain kernel's
// pair lines, the general law's pair slots, the wall slots and the mesh contact states); the
// geometry (normal, overlap) is that of the current positions, which are those the forces were
// computed at.
#include <cmath>

#include "demcal/dem/system.hpp"
#include "system_internal.hpp"

namespace demcal::dem {

namespace {

// a [m] of a contact at overlap δ: Hertz √(R*·δ), or JKR's from the scaled root (no warm start, so
// no history is read or written).
double contact_radius_of(const PairConstants& pc, double overlap, double r_eff, double jkr_length) {
  if (pc.params.normal == NormalModel::jkr && pc.params.surface_energy > 0.0) {
    double guess = 0.0;
    return jkr::normal_scaled(overlap, r_eff, pc.params.surface_energy, jkr_length, guess).contact_radius;
  }
  return std::sqrt(r_eff * std::max(overlap, 0.0));
}

// Splits the force on i along the unit normal n into its normal and tangential parts.
void split_force(ContactRecord& c, const Vec3& force) {
  c.normal_force = c.normal.dot(force) * c.normal;
  c.tangential_force = force - c.normal_force;
}

}  // namespace

void System::for_each_contact(const std::function<void(const ContactRecord&)>& visit) const {
  if (!forces_valid_) return;  // no step yet, or particles added since: no contact was evaluated
  const std::size_t n = x_.size(), nw = walls_.size(), nm = meshes_.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
      const std::uint32_t j = pair_j_[p];
      Vec3 force;
      if (plain_pairs_) {
        if (!(pair_out_[p].overlap > 0.0)) continue;
        force = Vec3(pair_out_[p].force[0], pair_out_[p].force[1], pair_out_[p].force[2]);
      } else {
        if (!pair_active_[p]) continue;
        force = -pair_slot_[p].force_j;
      }
      const Vec3 d = pair_vector(p);
      const double dist = d.norm();
      ContactRecord c;
      c.i = id_of_[i];
      c.with = ContactRecord::With::particle;
      c.other = id_of_[j];
      c.normal = d / dist;
      c.overlap = radius_[i] + radius_[j] - dist;
      const double r_eff = radius_[i] * radius_[j] / (radius_[i] + radius_[j]);
      const double len = plain_pairs_ ? 0.0 : pair_jkr_len_[p];
      c.contact_radius = contact_radius_of(table_.pair(material_[i], material_[j]), c.overlap, r_eff, len);
      split_force(c, force);
      visit(c);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < nw; ++k) {
      const std::size_t s = i * nw + k;
      if (!wall_active_[s]) continue;
      ContactRecord c;
      c.i = id_of_[i];
      c.with = ContactRecord::With::wall;
      c.other = k;
      c.normal = walls_[k].normal;
      c.overlap = wall_overlap(i, walls_[k]);
      c.contact_radius = contact_radius_of(table_.pair(material_[i], walls_[k].material), c.overlap, radius_[i],
                                           wall_jkr_len_[s]);
      split_force(c, wall_slot_[s]);
      visit(c);
    }
    if (nm == 0) continue;
    for (const MeshContactState& m : mesh_hist_[i]) {
      ContactRecord c;
      c.i = id_of_[i];
      c.with = ContactRecord::With::mesh;
      c.other = m.mesh;
      c.triangle = static_cast<int>(m.triangle);
      c.normal = m.normal;
      c.overlap = m.overlap;
      c.contact_radius = contact_radius_of(table_.pair(material_[i], meshes_[m.mesh].material), m.overlap, radius_[i],
                                           mesh_jkr_len_[i * nm + m.mesh]);
      split_force(c, m.force);
      visit(c);
    }
  }
}

}  // namespace demcal::dem
