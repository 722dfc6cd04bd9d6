// Rigid multi-sphere clump templates: mass m = ρ·∫_U dV [kg], centre of mass, inertia tensor
// I = ρ·∫_U (|r|²·1 − r·rᵀ) dV [kg·m²] over the union U of overlapping spheres (overlaps counted
// once), and principal axes; plus the red clover seed template of the paper (Figure 2b).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <random>
#include <vector>

namespace demcal::dem {

struct ClumpSphere {
  Eigen::Vector3d center;  // [m]
  double radius;           // [m]
};

struct MassProperties {
  double volume = 0.0;                                   // [m³]
  double mass = 0.0;                                     // [kg]
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();     // about the centre of mass, input axes
  Eigen::Vector3d principal_moments = Eigen::Vector3d::Zero();  // ascending
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();  // columns, right-handed
};

// Integrates over a grid of `resolution` columns along the longest horizontal extent; along
// each column the union of the spheres' chords is merged and integrated exactly, so the only
// error is the lateral sampling (≈0.1 % at 200). Throws InputError for empty input, bad radii,
// density ≤ 0 or resolution outside [8, 4000].
MassProperties integrate_mass_properties(const std::vector<ClumpSphere>& spheres, double density,
                                         int resolution = 200);

// A clump ready for simulation: spheres expressed in the principal frame with the centre of
// mass at the origin.
struct ClumpTemplate {
  std::vector<ClumpSphere> spheres;
  double density = 0.0;
  MassProperties properties;  // in the principal frame (inertia diagonal)

  static ClumpTemplate from_spheres(const std::vector<ClumpSphere>& spheres, double density,
                                    int resolution = 200);
};

// The red clover seed's measured size, L × W × H (paper Table 1) [m].
inline constexpr double red_clover_seed_length = 2.0e-3, red_clover_seed_width = 1.5e-3, red_clover_seed_height = 1.1e-3;

// Red clover seed: 2.0 × 1.5 × 1.1 mm (x × y × z), density 1279 kg/m³ (paper Table 1), an
// ellipsoid-like cluster of 13 overlapping spheres whose outer spheres round the edges.
ClumpTemplate red_clover_seed_template();

// An orientation drawn uniformly over all rotations (a normalised Gaussian quaternion).
Eigen::Quaterniond random_orientation(std::mt19937_64& rng);

}  // namespace demcal::dem
