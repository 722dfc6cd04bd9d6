// The angle-of-repose virtual test, injection method (FT-104B / ISO 4324 style): powder poured from a nozzle onto a round steel plate.
// Mass poured m(t) = ṁ·t up to m_target [kg]; at rest when ⟨E_k⟩ = Σ ½m v² / N < E_rest [J]; θ = mean_k atan|b_k| [rad].
#pragma once
#include <cstdint>
#include <numbers>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/repose_angle.hpp"
#include "demcal/lab/repose_geometry.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::lab {

// ReposeOptions of the test: one least-squares cone through the exposed particle tops over every azimuth
// (SurfaceProfile::exposed_top), about the heap's own fitted axis: it reads the whole free surface, where
// a few side silhouettes read a few dozen edge points of a lumpy heap.
inline ReposeOptions all_azimuth_measurement() {
  ReposeOptions o;
  o.profile = SurfaceProfile::exposed_top;
  o.sectors = 1;
  o.fit_axis = true;
  return o;
}

// Four side photos 90 degrees apart (SurfaceProfile::outermost_per_height_band), reported beside the
// response so that a run can be compared with an image-based protocol such as the paper's.
inline ReposeOptions silhouette_measurement() {
  ReposeOptions o;
  o.profile = SurfaceProfile::outermost_per_height_band;
  o.sectors = 4;
  return o;
}

// What changes between the "quick" and "paper" fidelity profiles (besides the shear-modulus cap of
// "quick", which lab_materials applies).
struct ReposePourSettings {
  double powder_mass = 0;  // m_target, kg (paper: 5 g)
  double mass_rate = 0;    // ṁ, kg/s
  double time_limit = 0;   // simulated time after which the run stops at rest or not, s (paper: 5 s)
};

struct ReposeTestConfig {
  // Funnel, nozzle and plate. By default the funnel cone is not simulated (see README): only the
  // outlet diameter and height and the plate diameter are used.
  ReposeGeometry geometry;
  // Simulate the funnel: the powder is generated under its rim and flows through the steel cone, so
  // the outflow rate, wall friction and any arching are the model's (the rate then only feeds it).
  bool simulate_funnel = false;
  double particle_diameter = powder_particle_diameter;  // physical powder diameter, m
  double scaling_factor = paper_scaling_factor;         // coarse-graining factor h: simulated diameter h·d
  double radius_spread = 0.05;          // radii uniform in r·(1 ± spread), [0, 0.5); breaks lattice packing
  ReposePourSettings quick{1.2e-3, 2.4e-3, 3.0};
  ReposePourSettings paper{5e-3, 2e-3, 5.0};
  // The stream leaving the outlet: particles appear in a box inscribed in the outlet circle, of this
  // height (in simulated particle diameters) just above the outlet, moving down at release_speed.
  double release_height_diameters = 4;  // -
  double release_speed = 0.1;           // m/s, downward
  double catch_floor_depth = 0.01;      // a plane this far below the plate stops particles that fall off, m
  double rest_kinetic_energy = 1e-11;   // E_rest per particle over the particles above the plate, J
  double check_interval = 5e-3;         // simulated time between rest checks (and progress lines), s
  // Rest by the measurement itself: after the pour, stop once the measured angle has moved no more than
  // rest_angle_tolerance (rad) over the last rest_angle_window (s); 0 s turns it off.
  double rest_angle_window = 0;
  double rest_angle_tolerance = 0.1 * std::numbers::pi / 180;
  // The measurement: centre, base height and plate radius are set by the test; the rest is read here.
  ReposeOptions measurement = all_azimuth_measurement();
  std::string png_path;  // non-empty: write the side view here (else <vtk_dir>/repose_side_view.png if vtk_dir set)
  bool progress = false;  // one line per check_interval on stderr
  int threads = 0;        // OpenMP threads of the DEM kernel, 0 = OpenMP default (results do not depend on it)
  // Verlet skin as a fraction of the largest simulated radius (dem::SystemOptions::skin_fraction): a
  // pour's free fall and a heap's jiggle trip a thin skin every few steps; results do not depend on it.
  double skin_fraction = 0.4;
  // Time step as a fraction of the smallest parcel's Rayleigh time (the lab tests' default unless set).
  double time_step_fraction = lab_time_step_fraction;
  // Type A rolling of both powder pairs from the spin at the step's start (dem::RollingModel::
  // constant_torque_explicit), as codes without a static rolling state do: the heap then creeps at a
  // speed that grows with the time step. Off: the kick applies it implicitly and the heap can stand.
  bool type_a_explicit = false;

  const ReposePourSettings& pour(const std::string& profile) const { return profile == "paper" ? paper : quick; }
  double simulated_radius() const { return 0.5 * scaling_factor * particle_diameter; }  // h·d/2 [m]
  // InputError naming the field ("repose.quick.powder_mass", "repose.release_speed", ...).
  void validate() const;
};

// The paper's set-up (5 g, h = 6, 5 s) with the apparatus read from a geometry file
// (data/geometry/ft104b_repose.json).
ReposeTestConfig paper_repose_config(const std::string& geometry_path);

class ReposeTest : public VirtualTest {
public:
  explicit ReposeTest(ReposeTestConfig config);  // validates the config

  std::string name() const override { return "repose"; }
  // powder.{density, shear_modulus, poisson_ratio}, steel.{...}, powder-powder.{restitution,
  // static_friction, rolling_friction, surface_energy}, powder-steel.{restitution, static_friction,
  // rolling_friction}.
  std::vector<std::string> factors() const override;
  std::vector<std::string> optional_factors() const override;
  std::vector<std::string> responses() const override { return {"repose_angle"}; }  // rad
  const ReposeTestConfig& config() const { return config_; }

  // The seed of the particle factory for a run seed (recorded in the diagnostics).
  static std::uint64_t factory_seed(std::uint64_t run_seed);

protected:
  Responses evaluate(const core::ParameterSet& params, const std::vector<double>& factor_values,
                     const RunOptions& options) const override;

private:
  ReposeTestConfig config_;
};

// Keys (SI units): geometry (a path to a repose-geometry file, or the file's object inline),
// particle_diameter, scaling_factor, radius_spread, quick and paper ({powder_mass, mass_rate,
// time_limit}, each key optional), release_height_diameters, release_speed, catch_floor_depth,
// rest_kinetic_energy, check_interval, skin_fraction, time_step_fraction, type_a ("implicit" | "explicit"), rest_angle_window, rest_angle_tolerance, simulate_funnel, measurement ({sectors, fit_low, fit_high, surface_profile
// "exposed_top" | "highest_per_radial_bin" | "outermost_per_height_band", bin_width, fit_axis}), png_path, progress, threads.
// Missing keys keep their defaults except geometry, which is required; unknown keys and wrong types
// are InputErrors naming the field ("repose.quick.powder_mass").
void from_json(const nlohmann::json& j, ReposeTestConfig& c);
void to_json(nlohmann::json& j, const ReposeTestConfig& c);

}  // namespace demcal::lab
