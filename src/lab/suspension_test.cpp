#include "demcal/lab/suspension_test.hpp"

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/dem/clump.hpp"
#include "demcal/dem/system.hpp"

namespace demcal::lab {

using Vec3 = Eigen::Vector3d;
using json = nlohmann::json;

double ellipsoid_sphericity(double length, double width, double height) {
  const double a = length / 2, b = width / 2, c = height / 2, p = 1.6075;
  const double surface =
      4 * std::numbers::pi * std::pow((std::pow(a * b, p) + std::pow(a * c, p) + std::pow(b * c, p)) / 3, 1 / p);
  const double d = std::cbrt(8 * a * b * c);  // equal-volume sphere: (π/6)d³ = (4π/3)abc
  return std::numbers::pi * d * d / surface;
}

SuspensionTest::SuspensionTest(SuspensionConfig c) : config_(c) {
  for (auto [field, v] : {std::pair{"suspension.seed_dimensions_mm", c.seed_length}, {"suspension.seed_dimensions_mm", c.seed_width},
                          {"suspension.seed_dimensions_mm", c.seed_height}})
    core::require_in_range(field, v, 1e-5, 0.05);
  core::require_in_range("suspension.powder_diameter_mm", c.powder_diameter, 1e-6, 0.01);
  if (c.coarse_grain != 0) core::require_in_range("suspension.coarse_grain", c.coarse_grain, 1.0, 100.0);
  core::require_in_range("suspension.time_step", c.time_step, 1e-6, 1e-2);
  dem::DragLaw law;
  law.density = c.gas_density;
  law.viscosity = c.gas_viscosity;
  dem::validate(law, "suspension.gas");
}

namespace {

// A body released at rest in air rising at u: the DEM velocity after `duration`, the drag law acting
// through System's external force (one-way: a single body does not change the air).
struct HoverRun {
  double final_velocity;  // vertical [m/s]
  long steps;
};

HoverRun release_in_rising_air(const dem::DragLaw& law, double density, bool seed, double diameter, double coarse_grain,
                               double gas_speed, double duration, double dt) {
  // No contact ever happens, so the stiffness only sets the refused-step bound: soft enough for dt.
  dem::InteractionTable table({dem::Material{"body", 1e5, 0.3, density}});
  table.set_pair(0, 0, dem::PairParams{});
  dem::SystemOptions o;
  o.max_time_step_fraction = 10;
  o.threads = 1;
  dem::System s(table, o);
  const dem::ClumpTemplate clump = dem::red_clover_seed_template();
  if (seed) s.add_clump(clump, dem::ClumpSpec{});
  else s.add_sphere(dem::SphereSpec{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), diameter / 2, 0});
  s.set_time_step(dt);
  const Vec3 gas(0, 0, gas_speed);
  const long steps = static_cast<long>(std::ceil(duration / dt));
  for (long k = 0; k < steps; ++k) {
    const Vec3 v = seed ? s.body_velocity(0) : s.velocity(0);
    const Vec3 f = law.force(gas - v, diameter, 1.0, coarse_grain);
    if (seed) s.set_body_external_force(0, f);
    else s.set_external_force(0, f);
    s.step();
  }
  return {seed ? s.body_velocity(0).z() : s.velocity(0).z(), steps};
}

}  // namespace

Responses SuspensionTest::evaluate(const core::ParameterSet& params, const std::vector<double>& factor_values,
                                   const RunOptions&) const {
  const auto clock = std::chrono::steady_clock::now();
  const double seed_density = factor_values[0], powder_density = factor_values[1];
  const double h = config_.coarse_grain > 0 ? config_.coarse_grain : params.scaling_factor;
  core::require_in_range("suspension.coarse_grain (or the parameter set's scaling_factor)", h, 1.0, 100.0);
  const dem::ClumpTemplate clump = dem::red_clover_seed_template();
  const double seed_d = std::cbrt(6 * clump.properties.volume / std::numbers::pi);
  const double ellipsoid_d = std::cbrt(config_.seed_length * config_.seed_width * config_.seed_height);
  const double psi = ellipsoid_sphericity(config_.seed_length, config_.seed_width, config_.seed_height);
  const double parcel_d = h * config_.powder_diameter;

  auto law_for = [&](dem::DragCorrelation c, dem::ShapeCorrection shape) {
    dem::DragLaw law;
    law.correlation = c;
    law.shape = shape;
    law.sphericity = shape == dem::ShapeCorrection::none ? 1.0 : psi;
    law.density = config_.gas_density;
    law.viscosity = config_.gas_viscosity;
    return law;
  };
  const dem::DragLaw seed_law = law_for(config_.correlation, config_.seed_shape);
  const dem::DragLaw powder_law = law_for(config_.correlation, dem::ShapeCorrection::none);
  const double seed_u = dem::terminal_velocity(seed_law, seed_d, seed_density);
  const double powder_u = dem::terminal_velocity(powder_law, parcel_d, powder_density, h);

  json laws = json::array();
  for (auto c : {dem::DragCorrelation::paper, dem::DragCorrelation::schiller_naumann, dem::DragCorrelation::gidaspow}) {
    const dem::DragLaw sphere = law_for(c, dem::ShapeCorrection::none), shaped = law_for(c, config_.seed_shape);
    laws.push_back({{"drag", dem::keyword(c)},
                    {"seed_m_per_s", dem::terminal_velocity(shaped, seed_d, seed_density)},
                    {"seed_as_sphere_m_per_s", dem::terminal_velocity(sphere, seed_d, seed_density)},
                    {"seed_measured_ellipsoid_m_per_s", dem::terminal_velocity(shaped, ellipsoid_d, seed_density)},
                    {"powder_real_m_per_s", dem::terminal_velocity(sphere, config_.powder_diameter, powder_density)},
                    {"powder_parcel_coarse_grain_drag_m_per_s", dem::terminal_velocity(sphere, parcel_d, powder_density, h)},
                    {"powder_parcel_unscaled_drag_m_per_s", dem::terminal_velocity(sphere, parcel_d, powder_density)}});
  }

  Responses out;
  out.values.push_back({"seed_suspension_velocity", seed_u, "m/s"});
  out.values.push_back({"powder_suspension_velocity", powder_u, "m/s"});
  json& d = out.diagnostics;
  d["drag"] = dem::keyword(config_.correlation);
  d["seed_shape"] = dem::keyword(config_.seed_shape);
  d["seed_sphericity"] = psi;
  d["seed_equivalent_diameter_mm"] = seed_d * 1e3;
  d["seed_measured_ellipsoid_equivalent_diameter_mm"] = ellipsoid_d * 1e3;
  d["powder_parcel_diameter_mm"] = parcel_d * 1e3;
  d["coarse_grain"] = h;
  d["laws"] = laws;

  if (config_.dem_check) {
    // Every law's force balance is confirmed by its own DEM releases.
    json checks = json::object();
    long steps = 0;
    bool all = true;
    for (auto c : {dem::DragCorrelation::paper, dem::DragCorrelation::schiller_naumann, dem::DragCorrelation::gidaspow}) {
      const dem::DragLaw laws[2] = {law_for(c, config_.seed_shape), law_for(c, dem::ShapeCorrection::none)};
      json& per_law = checks[std::string(dem::keyword(c))];
      for (bool seed : {true, false}) {
        const dem::DragLaw& law = laws[seed ? 0 : 1];
        const double density = seed ? seed_density : powder_density;
        const double diameter = seed ? seed_d : parcel_d, coarse = seed ? 1.0 : h;
        const double u = dem::terminal_velocity(law, diameter, density, coarse);
        const double duration = 6 * u / 9.81;  // ≈ 6 relaxation times v_t/g
        const double dt = std::min(config_.time_step, duration / 300);
        const HoverRun below = release_in_rising_air(law, density, seed, diameter, coarse, 0.97 * u, duration, dt);
        const HoverRun above = release_in_rising_air(law, density, seed, diameter, coarse, 1.03 * u, duration, dt);
        steps += below.steps + above.steps;
        const double slip_below = 0.97 * u - below.final_velocity, slip_above = 1.03 * u - above.final_velocity;
        const bool ok = below.final_velocity < 0 && above.final_velocity > 0 && std::abs(slip_below / u - 1) < 0.01 &&
                        std::abs(slip_above / u - 1) < 0.01;
        all = all && ok;
        per_law[seed ? "seed" : "powder"] = {{"suspension_m_per_s", u},
                                             {"velocity_at_0.97u_m_per_s", below.final_velocity},
                                             {"velocity_at_1.03u_m_per_s", above.final_velocity},
                                             {"slip_over_u_at_0.97u", slip_below / u},
                                             {"slip_over_u_at_1.03u", slip_above / u},
                                             {"simulated_time_s", duration},
                                             {"time_step_s", dt},
                                             {"confirmed", ok}};
      }
    }
    d["dem_check"] = checks;
    d["dem_confirmed"] = all;
    d["dem_steps"] = steps;
  }
  // The paper (section 4): at 2 m/s powder is suspended while seeds are not; at 8 m/s both are carried
  // to the top. Zhao measured 3.06–5.77 m/s and Li 5.06 m/s for alfalfa seeds (smaller than red clover).
  d["paper"] = {{"powder_suspended_at_2_m_per_s", powder_u < 2.0},
                {"seed_not_suspended_at_2_m_per_s", seed_u > 2.0},
                {"both_carried_at_8_m_per_s", seed_u < 8.0 && powder_u < 8.0},
                {"alfalfa_literature_m_per_s", {3.06, 5.77}},
                {"seed_within_alfalfa_range", seed_u >= 3.06 && seed_u <= 5.77}};
  d["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  return out;
}

void read_drag_keys(const json& j, json& rest, const std::string& what, dem::DragCorrelation& correlation,
                    dem::ShapeCorrection& seed_shape) {
  if (j.contains("drag")) {
    const std::string field = what + ".drag";
    correlation = dem::drag_correlation_from_keyword(core::get_as<std::string>(j["drag"], field), field);
    rest.erase("drag");
  }
  if (j.contains("seed_shape")) {
    const std::string field = what + ".seed_shape";
    seed_shape = dem::shape_correction_from_keyword(core::get_as<std::string>(j["seed_shape"], field), field);
    rest.erase("seed_shape");
  }
}

void from_json(const json& j, SuspensionConfig& c) {
  if (!j.is_object()) throw core::InputError("suspension", "must be a JSON object");
  json numbers = j;
  read_drag_keys(j, numbers, "suspension", c.correlation, c.seed_shape);
  if (j.contains("dem_check")) {
    c.dem_check = core::get_as<bool>(j["dem_check"], "suspension.dem_check");
    numbers.erase("dem_check");
  }
  if (j.contains("seed_dimensions_mm")) {
    const auto dims = core::get_as<std::vector<double>>(j["seed_dimensions_mm"], "suspension.seed_dimensions_mm");
    if (dims.size() != 3) throw core::InputError("suspension.seed_dimensions_mm", "must be [L, W, H] in mm");
    for (double v : dims) core::require_in_range("suspension.seed_dimensions_mm", v, 0.01, 50.0);
    c.seed_length = dims[0] * 1e-3;
    c.seed_width = dims[1] * 1e-3;
    c.seed_height = dims[2] * 1e-3;
    numbers.erase("seed_dimensions_mm");
  }
  core::read_number_fields(numbers, "suspension", {{"powder_diameter_mm", &c.powder_diameter, 1e-3, 10, 1e-3},
                                                   {"coarse_grain", &c.coarse_grain, 1, 100, 1},
                                                   {"gas_density", &c.gas_density, dem::min_gas_density, dem::max_gas_density, 1},
                                                   {"gas_viscosity", &c.gas_viscosity, dem::min_gas_viscosity, dem::max_gas_viscosity, 1},
                                                   {"time_step", &c.time_step, 1e-6, 1e-2, 1}});
}

}  // namespace demcal::lab
