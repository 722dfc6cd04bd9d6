// The scene runner's detailed outputs: tracked particles' and clumps' spin and total force in
// energy.csv.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "demcal/core/csv.hpp"
#include "demcal/io/scene.hpp"
#include "demcal/io/scene_run.hpp"
#include "support.hpp"

using nlohmann::json;
using namespace demcal;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) { return test_support::fresh_dir("outputs_" + name); }

// Sphere 0 and clump 0 fall freely, spinning, from 0.5 m; sphere 1 and clump 1 start 0.1 mm above a
// floor and settle on it.
json tracking_scene() {
  return json::parse(R"({
    "schema": "demcal.scene/1",
    "materials": [
      {"name": "glass", "shear_modulus": 1e7, "poisson_ratio": 0.25, "density": 2500},
      {"name": "steel", "shear_modulus": 7e10, "poisson_ratio": 0.3, "density": 7800}
    ],
    "interactions": [
      {"pair": ["glass", "glass"], "restitution": 0.5, "static_friction": 0.4},
      {"pair": ["steel", "glass"], "restitution": 0.3, "static_friction": 0.3},
      {"pair": ["steel", "steel"], "restitution": 0.5, "static_friction": 0.3}
    ],
    "particles": [
      {"position": [0, 0, 0.5], "radius": 0.005, "material": "glass", "angular_velocity": [3, -2, 30]},
      {"position": [0.05, 0, 0.0051], "radius": 0.005, "material": "glass"}
    ],
    "templates": [{"name": "pair", "spheres": [{"center": [-0.004, 0, 0], "radius": 0.005},
                                               {"center": [0.004, 0, 0], "radius": 0.005}]}],
    "clumps": [
      {"template": "pair", "material": "glass", "position": [0.1, 0, 0.5], "angular_velocity": [0, 0, 20]},
      {"template": "pair", "material": "glass", "position": [-0.05, 0, 0.0051]}
    ],
    "walls": [{"point": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}],
    "time_step": {"rayleigh_fraction": 0.2},
    "duration": 0.15,
    "outputs": {"interval": 0.05, "energy_csv": true, "tracked_particles": [0, 1], "tracked_clumps": [0, 1]}
  })");
}

}  // namespace

TEST_CASE("scene outputs: energy.csv gives tracked particles' and clumps' spin and total force") {
  const io::SceneConfig config = io::parse_scene(tracking_scene());
  const io::Scene built = io::build_scene(config);
  const double g = 9.81;
  const double m_sphere = built.system.mass(0), m_clump = built.system.body_mass(0);
  CHECK(m_sphere == doctest::Approx(4.0 / 3.0 * std::numbers::pi * 0.005 * 0.005 * 0.005 * 2500));
  const fs::path dir = fresh_dir("tracking");
  io::SceneRunOptions options;
  options.output_directory = dir.string();
  io::run_scene(config, options);
  const auto table = core::CsvTable::read((dir / "energy.csv").string());
  REQUIRE(table.rows() >= 4);  // t = 0, 0.05, 0.1, 0.15 (and the last step, if past it)
  for (std::size_t r = 0; r < table.rows(); ++r) {
    CAPTURE(r);
    // A free, spinning sphere keeps its ω (no torque) and feels its weight alone.
    CHECK(table.number(r, "p0_wx") == 3.0);
    CHECK(table.number(r, "p0_wy") == -2.0);
    CHECK(table.number(r, "p0_wz") == 30.0);
    CHECK(table.number(r, "p0_fx") == 0.0);
    CHECK(table.number(r, "p0_fz") == doctest::Approx(-m_sphere * g).epsilon(1e-8));
    // A free clump: its weight, no torque; spinning about its principal z axis, ω stays.
    CHECK(table.number(r, "c0_fz") == doctest::Approx(-m_clump * g).epsilon(1e-8));
    CHECK(table.number(r, "c0_tx") == 0.0);
    CHECK(table.number(r, "c0_tz") == 0.0);
    CHECK(table.number(r, "c0_wz") == doctest::Approx(20.0).epsilon(1e-9));
  }
  // Resting on the floor, the contact carries the weight: the total force is ≈ 0.
  const std::size_t last = table.rows() - 1;
  CHECK(std::abs(table.number(last, "p1_fz")) < 1e-4 * m_sphere * g);
  CHECK(std::abs(table.number(last, "c1_fz")) < 1e-4 * m_clump * g);
  CHECK(std::abs(table.number(last, "c1_ty")) < 1e-4 * m_clump * g * 0.01);
  // Row 0, before sphere 1 touches the floor: its total force is its weight.
  CHECK(table.number(0, "p1_fz") == doctest::Approx(-m_sphere * g));
  fs::remove_all(dir);
}

