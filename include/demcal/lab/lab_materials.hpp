// Materials and pair contact parameters of a virtual test, read from a parameter set by name.
// Material "<m>.{density, shear_modulus, poisson_ratio}" → dem::Material (E = 2G(1+ν), Pa);
// pair "<a>-<b>.{restitution, static_friction, rolling_friction[, surface_energy]}" → dem::PairParams.
#pragma once
#include <string>
#include <vector>

#include "demcal/core/parameter_set.hpp"
#include "demcal/dem/material.hpp"

namespace demcal::lab {

// The coating powder's particle diameter (the paper's Table 1, sieving) [m], and the coarse-graining
// factor of its DEM parcels (section 2.2: "scaled six times").
inline constexpr double powder_particle_diameter = 0.212e-3;
inline constexpr double paper_scaling_factor = 6;
// Gas cells of a CFD-DEM test no smaller than this [m]: the seed is 2 mm long, and the coupling needs
// cells at least as large as the bodies it deposits.
inline constexpr double min_coupled_cell_size = 2.2e-3;
// The Rayleigh-step fraction every virtual test integrates at (the paper's EDEM runs use 20 %).
inline constexpr double lab_time_step_fraction = 0.2;
// Shear modulus ceiling of the "quick" profile [Pa]. Lowering G lengthens the contact and so the
// stable step as 1/√G; for Hertz–Mindlin the restitution and friction response are independent of
// stiffness, so rebound, sliding and rolling keep their trends (JKR cohesion does not: see README).
inline constexpr double quick_shear_modulus = 5e6;

// Parameter names a material / pair needs, in the order material_from / pair_from read them.
std::vector<std::string> material_parameter_names(const std::string& material);
std::vector<std::string> pair_parameter_names(const std::string& a, const std::string& b, bool with_surface_energy);

// Reads "<material>.*"; with quick = true the shear modulus is capped at quick_shear_modulus.
// InputError naming the parameter if absent; dem::validate checks the ranges.
dem::Material material_from(const core::ParameterSet& params, const std::string& material, bool quick);

// Reads "<a>-<b>.*" (or "<b>-<a>.*"). γ is required if with_surface_energy, else read when present;
// moisture adds (dγ/dw)·w, dγ/dw the larger of "<a>." and "<b>.surface_energy_per_water_content"
// (the wetter surface forms the bridges), w = "environment.water_content" (0 if absent). The normal
// model is JKR if γ > 0, else Hertz. Rolling is EDEM's constant torque (type A) unless `rolling`
// says otherwise or the pair carries "rolling_damping_ratio" (type C); a pair's
// "restitution_velocity_exponent" makes e depend on the impact speed (effects.hpp).
dem::PairParams pair_from(const core::ParameterSet& params, const std::string& a, const std::string& b,
                          bool with_surface_energy, dem::RollingModel rolling = dem::RollingModel::constant_torque);

// "<a>-<b>.<quantity>" as "<b>-<a>.<quantity>"; other names unchanged (pair parameters may be written in
// either order).
std::string swapped_pair_name(const std::string& name);

// Value of a parameter by name (either pair order for "<a>-<b>.<quantity>"); InputError if absent.
double parameter_value(const core::ParameterSet& params, const std::string& name);
// The same for parameters a test reads only when present (effects, conditions).
bool has_parameter(const core::ParameterSet& params, const std::string& name);
double optional_value(const core::ParameterSet& params, const std::string& name, double fallback);

// Appends `names` to `out` if not yet present (factor lists of tests that share materials).
void append_unique(std::vector<std::string>& out, const std::vector<std::string>& names);

}  // namespace demcal::lab
