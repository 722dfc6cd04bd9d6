// The empty coating pot's gas field (lab pot-flow): a short coarse run keeps the column's axial speed
// above the inlet's (the walls slow the gas near them, so the axis carries more than the mean), k–ε
// leaves turbulence on the axis and laminar none, and bad keys name themselves.
#include <doctest/doctest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "demcal/core/error.hpp"
#include "demcal/lab/registry.hpp"

namespace {
const std::string pot = std::string(DEMCAL_SOURCE_DIR) + "/data/geometry/coating_pot.json";

demcal::lab::Responses run(const std::string& turbulence) {
  const nlohmann::json config{{"geometry", pot}, {"inlet_velocity", 3.5}, {"cell_size", 0.01}, {"flow_through_times", 2},
                              {"turbulence", turbulence}, {"progress", false}};
  return demcal::lab::make_virtual_test("pot-flow", config)->run(demcal::core::ParameterSet{}, demcal::lab::RunOptions{});
}
}  // namespace

TEST_CASE("pot flow: the column's axis runs faster than the inlet, and k-epsilon leaves turbulence where laminar has none") {
  const auto ke = run("k-epsilon");
  const auto laminar = run("laminar");
  for (const auto* r : {&ke, &laminar}) {
    const double centre = r->value("centre_velocity_z060");
    MESSAGE(fmt::format("{}: u_z(axis, 60 mm) {:.3f} m/s, dp {:.3f} Pa, {} gas steps", r->diagnostics["gas"]["model"].get<std::string>(),
                        centre, r->value("pressure_drop"), r->diagnostics["gas_steps"].get<long>()));
    CHECK(centre > 3.5);
    CHECK(centre < 1.3 * 3.5);
    CHECK(std::isfinite(r->value("pressure_drop")));
  }
  const auto& k_ke = ke.diagnostics["centre"]["k"];
  const auto& k_laminar = laminar.diagnostics["centre"]["k"];
  CHECK(k_ke[24].get<double>() > 1e-4);  // 60 mm up; the inlet's k is 1.5 (0.05 · 3.5)² = 0.046 m²/s²
  CHECK(k_laminar[24].get<double>() == 0.0);
  CHECK(ke.diagnostics["radial_z060"]["r_mm"].size() == 26);  // 0 .. 25 mm every 1 mm
}

TEST_CASE("pot flow: bad keys name the field") {
  using demcal::core::InputError;
  auto make = [](nlohmann::json extra) {
    nlohmann::json c{{"geometry", pot}};
    c.update(extra);
    return demcal::lab::make_virtual_test("pot-flow", c);
  };
  CHECK_THROWS_WITH_AS(make({{"turbulence", "k-omega"}}), doctest::Contains("pot-flow.turbulence"), InputError);
  CHECK_THROWS_WITH_AS(make({{"eddy_viscosity", 1e-3}}), doctest::Contains("pot-flow.eddy_viscosity"), InputError);
  CHECK_THROWS_WITH_AS(make({{"inlet_velocity", 0}}), doctest::Contains("pot-flow.inlet_velocity"), InputError);
  CHECK_THROWS_WITH_AS(make({{"inlet_turbulence_intensity", 3}}), doctest::Contains("pot-flow.inlet_turbulence_intensity"), InputError);
  CHECK_THROWS_WITH_AS(make({{"cell_size", 0.001}}), doctest::Contains("pot-flow.cell_size"), InputError);
  CHECK_THROWS_WITH_AS(demcal::lab::make_virtual_test("pot-flow", nlohmann::json::object()), doctest::Contains("pot-flow.geometry"), InputError);
}
