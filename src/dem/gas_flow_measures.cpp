// The gas solver's read-outs: cell and interpolated velocities, momentum, mass flow through a face,
// continuity residual and plane-mean pressure (gas_flow.hpp).
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "demcal/core/error.hpp"
#include "demcal/dem/gas_flow.hpp"

namespace demcal::dem {

using core::InputError;

namespace {
constexpr const char* axis_name[3] = {"x", "y", "z"};
}  // namespace

Vec3 GasFlow::cell_velocity(std::size_t c) const {
  Vec3 v;
  for (int a = 0; a < 3; ++a) v[a] = 0.5 * (u_[a][cell_face(c, a, -1)] + u_[a][cell_face(c, a, 1)]);
  return v;
}

Vec3 GasFlow::mean_cell_velocity_of_last_advance(std::size_t c) const {
  if (mean_span_ <= 0.0) return cell_velocity(c);
  Vec3 v;
  for (int a = 0; a < 3; ++a) v[a] = 0.5 * (u_mean_[a][cell_face(c, a, -1)] + u_mean_[a][cell_face(c, a, 1)]) / mean_span_;
  return v;
}

Vec3 GasFlow::velocity_at(const Vec3& x) const {
  const CellStencil st = stencil(x);
  Vec3 v = Vec3::Zero();
  for (int e = 0; e < st.count; ++e) v += st.entries[e].weight * cell_velocity(st.entries[e].cell);
  return v;
}

Vec3 GasFlow::momentum() const {
  Vec3 total = Vec3::Zero();
  const double scale = options_.density * cell_volume();
  for (int a = 0; a < 3; ++a)
    for (std::size_t f = 0; f < u_[a].size(); ++f) {
      const FaceType t = face_type_[a][f];
      if (t == FaceType::free) total[a] += scale * face_voidage(a, f) * u_[a][f];
      else if (t == FaceType::inlet || t == FaceType::outlet) total[a] += 0.5 * scale * face_voidage(a, f) * u_[a][f];
    }
  return total;
}

double GasFlow::mass_outflow(BoxFace face) const {
  const int id = static_cast<int>(face), a = id / 2;
  const bool high = id % 2 == 1;
  std::array<int, 3> dims{grid_.cells[0], grid_.cells[1], grid_.cells[2]};
  dims[a] = 1;
  double total = 0.0;
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i) {
        std::array<int, 3> idx{i, j, k};
        idx[a] = high && !periodic_[a] ? grid_.cells[a] : 0;
        const std::size_t f = face_index(a, idx);
        total += (high ? 1.0 : -1.0) * face_voidage(a, f) * u_[a][f];
      }
  return total * options_.density * grid_.cell_size * grid_.cell_size;
}

double GasFlow::max_divergence() const { return max_divergence_; }

double GasFlow::mean_pressure(int axis, double coordinate) const {
  core::require_in_range("gas.mean_pressure.axis", static_cast<long long>(axis), 0LL, 2LL);
  const int n = grid_.cells[axis];
  const double s = (coordinate - grid_.origin[axis]) / grid_.cell_size - 0.5;
  if (!std::isfinite(s)) throw InputError("gas.mean_pressure.coordinate", "must be finite");
  const int i0 = std::clamp(static_cast<int>(std::floor(s)), 0, n - 1), i1 = std::min(i0 + 1, n - 1);
  const double t = std::clamp(s - i0, 0.0, 1.0);
  auto layer = [&](int layer_index) {
    double sum = 0.0;
    int count = 0;
    for (std::size_t c = 0; c < voidage_.size(); ++c)
      if (!solid_[c] && cell_coordinates(c)[axis] == layer_index) {
        sum += pressure_[c];
        ++count;
      }
    if (count == 0) throw InputError("gas.mean_pressure.coordinate", fmt::format("layer {} along {} has no fluid cell", layer_index, axis_name[axis]));
    return sum / count;
  };
  return (1.0 - t) * layer(i0) + t * layer(i1);
}

}  // namespace demcal::dem
