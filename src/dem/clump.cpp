#include "demcal/dem/clump.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "demcal/core/error.hpp"

namespace demcal::dem {

using core::InputError;

MassProperties integrate_mass_properties(const std::vector<ClumpSphere>& spheres, double density,
                                         int resolution) {
  if (spheres.empty()) throw InputError("clump.spheres", "at least one sphere is required");
  if (!std::isfinite(density) || density <= 0.0)
    throw InputError("clump.density", fmt::format("value {} must be finite and > 0", density));
  core::require_in_range("clump.resolution", static_cast<long long>(resolution), 8LL, 4000LL);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (std::size_t k = 0; k < spheres.size(); ++k) {
    const auto& s = spheres[k];
    if (!std::isfinite(s.radius) || s.radius <= 0.0 || !s.center.allFinite())
      throw InputError(fmt::format("clump.spheres[{}]", k), "radius must be > 0 and centre finite");
    lo = lo.cwiseMin((s.center.array() - s.radius).matrix());
    hi = hi.cwiseMax((s.center.array() + s.radius).matrix());
  }
  const double h = std::max(hi.x() - lo.x(), hi.y() - lo.y()) / resolution;
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / h));
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / h));
  const double area = h * h;
  // Raw moments: ∫1, ∫r, ∫r·rᵀ over the union.
  double m0 = 0.0;
  Eigen::Vector3d m1 = Eigen::Vector3d::Zero();
  Eigen::Matrix3d m2 = Eigen::Matrix3d::Zero();
  std::vector<std::pair<double, double>> chords;
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      const double x = lo.x() + (ix + 0.5) * h, y = lo.y() + (iy + 0.5) * h;
      chords.clear();
      for (const auto& s : spheres) {
        const double r2 = s.radius * s.radius - (x - s.center.x()) * (x - s.center.x()) -
                          (y - s.center.y()) * (y - s.center.y());
        if (r2 > 0.0) {
          const double dz = std::sqrt(r2);
          chords.emplace_back(s.center.z() - dz, s.center.z() + dz);
        }
      }
      if (chords.empty()) continue;
      std::sort(chords.begin(), chords.end());
      // Merge overlapping chords so that shared volume is counted once.
      double a = chords[0].first, b = chords[0].second;
      auto add = [&](double z1, double z2) {
        const double l = z2 - z1, sz = 0.5 * (z2 * z2 - z1 * z1), szz = (z2 * z2 * z2 - z1 * z1 * z1) / 3.0;
        m0 += area * l;
        m1 += area * Eigen::Vector3d(x * l, y * l, sz);
        // h²/12: second moment of the column's square cross-section about its centre.
        m2(0, 0) += area * (x * x + h * h / 12.0) * l;
        m2(1, 1) += area * (y * y + h * h / 12.0) * l;
        m2(2, 2) += area * szz;
        m2(0, 1) += area * x * y * l;
        m2(0, 2) += area * x * sz;
        m2(1, 2) += area * y * sz;
      };
      for (std::size_t k = 1; k < chords.size(); ++k) {
        if (chords[k].first <= b) b = std::max(b, chords[k].second);
        else {
          add(a, b);
          a = chords[k].first;
          b = chords[k].second;
        }
      }
      add(a, b);
    }
  m2(1, 0) = m2(0, 1);
  m2(2, 0) = m2(0, 2);
  m2(2, 1) = m2(1, 2);
  MassProperties p;
  p.volume = m0;
  p.mass = density * m0;
  p.center_of_mass = m1 / m0;
  const Eigen::Matrix3d c = m2 / m0 - p.center_of_mass * p.center_of_mass.transpose();  // covariance
  p.inertia = p.mass * (c.trace() * Eigen::Matrix3d::Identity() - c);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(p.inertia);
  p.principal_moments = es.eigenvalues();
  p.principal_axes = es.eigenvectors();
  if (p.principal_axes.determinant() < 0.0) p.principal_axes.col(2) *= -1.0;
  return p;
}

ClumpTemplate ClumpTemplate::from_spheres(const std::vector<ClumpSphere>& spheres, double density,
                                          int resolution) {
  const MassProperties p = integrate_mass_properties(spheres, density, resolution);
  ClumpTemplate t;
  t.density = density;
  for (const auto& s : spheres)
    t.spheres.push_back({p.principal_axes.transpose() * (s.center - p.center_of_mass), s.radius});
  t.properties = p;
  t.properties.center_of_mass.setZero();
  t.properties.inertia = p.principal_moments.asDiagonal();
  t.properties.principal_axes.setIdentity();
  return t;
}

ClumpTemplate red_clover_seed_template() {
  constexpr double mm = 1e-3;
  // Half extents 1.0 × 0.75 × 0.55 mm are set by the tip spheres (x), the side spheres (y) and
  // the central sphere (z); the spheres in between follow the ellipsoid's shrinking section.
  const std::vector<ClumpSphere> s = {
      {{0, 0, 0}, 0.55 * mm},
      {{0.40 * mm, 0, 0}, 0.45 * mm},   {{-0.40 * mm, 0, 0}, 0.45 * mm},
      {{0.72 * mm, 0, 0}, 0.28 * mm},   {{-0.72 * mm, 0, 0}, 0.28 * mm},
      {{0, 0.40 * mm, 0}, 0.35 * mm},   {{0, -0.40 * mm, 0}, 0.35 * mm},
      {{0.40 * mm, 0.30 * mm, 0}, 0.33 * mm},  {{0.40 * mm, -0.30 * mm, 0}, 0.33 * mm},
      {{-0.40 * mm, 0.30 * mm, 0}, 0.33 * mm}, {{-0.40 * mm, -0.30 * mm, 0}, 0.33 * mm},
      {{0.64 * mm, 0, 0}, 0.34 * mm},   {{-0.64 * mm, 0, 0}, 0.34 * mm},
  };
  return ClumpTemplate::from_spheres(s, 1279.0, 400);
}

Eigen::Quaterniond random_orientation(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  return q.normalized();
}

}  // namespace demcal::dem
