#include <doctest/doctest.h>

#include "demcal/stats/distributions.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <fmt/format.h>

#include "demcal/core/error.hpp"
#include "demcal/io/vtk_output.hpp"
#include "demcal/lab/repose_test.hpp"
#include "demcal/lab/snapshot.hpp"
#include "support.hpp"
#include "vtk_reader.hpp"

using demcal::core::InputError;
using namespace demcal::lab;

namespace {

constexpr double deg = std::numbers::pi / 180;

const std::string geometry_file = std::string(DEMCAL_SOURCE_DIR) + "/data/geometry/ft104b_repose.json";

// The paper's fixed inputs (Table 3, steel assumed) and the centre of Table 5's factor ranges.
demcal::core::ParameterSet centre_parameters(double rolling = 0.35, double surface_energy = 0.2) {
  demcal::core::ParameterSet s;
  auto put = [&](const std::string& n, double v, const std::string& unit) {
    demcal::core::Parameter p;
    p.name = n;
    p.value = v;
    p.unit = unit;
    p.source = "fixed";
    p.stage = "test";
    s.set(p);
  };
  put("powder.density", 1833, "kg/m^3");
  put("powder.shear_modulus", 3e7, "Pa");
  put("powder.poisson_ratio", 0.296, "-");
  put("steel.density", 7800, "kg/m^3");
  put("steel.shear_modulus", 7e10, "Pa");
  put("steel.poisson_ratio", 0.3, "-");
  put("powder-powder.restitution", 0.15, "-");           // A
  put("powder-powder.static_friction", 0.8, "-");        // B
  put("powder-powder.rolling_friction", rolling, "-");   // C
  put("powder-steel.restitution", 0.15, "-");            // D
  put("powder-steel.static_friction", 0.72, "-");        // E
  put("powder-steel.rolling_friction", 0.29, "-");       // F
  put("powder-powder.surface_energy", surface_energy, "J/m^2");  // G
  return s;
}

// A heap small enough for a unit test: 0.8 g of h = 6 powder (~400 particles) poured at 4 g/s from a
// 15 mm high nozzle onto an 18 mm plate, so the heap reaches the rim and stands ~8 particles tall.
// The parameter sets below also soften the powder to G = 1 MPa (under the quick cap) to halve the
// number of steps; a run takes about 2 s on one core.
ReposeTestConfig tiny_config() {
  ReposeTestConfig c = paper_repose_config(geometry_file);
  c.geometry.nozzle_height = 0.015;
  c.geometry.base_plate_diameter = 0.018;
  c.quick = {0.8e-3, 4e-3, 1.5};
  c.measurement.sectors = 4;
  c.measurement.bin_width = 0.6e-3;  // about half a particle diameter: enough profile points on a small heap
  c.threads = 1;  // 400 particles gain nothing from a second thread, and lose much when the machine is busy
  return c;
}

demcal::core::ParameterSet test_parameters(double rolling, double surface_energy) {
  auto s = centre_parameters(rolling, surface_energy);
  auto g = s.get("powder.shear_modulus");
  g.value = 1e6;
  s.set(g);
  return s;
}

Responses run_tiny(double rolling, double surface_energy, std::uint64_t seed = 1, const std::string& png = "",
                   const std::string& vtk_dir = "") {
  auto c = tiny_config();
  c.png_path = png;
  RunOptions o;
  o.seed = seed;
  o.vtk_dir = vtk_dir;
  return ReposeTest(c).run(test_parameters(rolling, surface_energy), o);
}

// The cohesionless reference run (μr = 0.35, γ = 0), shared by the cases that compare against it.
const Responses& reference_run() {
  static const Responses r = run_tiny(0.35, 0.0);
  return r;
}

std::string summary(const Responses& r) {
  const auto& d = r.diagnostics;
  return fmt::format("{:.2f} +- {:.2f} deg ({} particles, {} on the plate; {}; simulated {:.3f} s in {:.2f} s wall)",
                     d["repose_angle_deg"].get<double>(), d["sd_angle_deg"].get<double>(),
                     d["particle_count"].get<int>(), d["particles_on_plate"].get<int>(),
                     d["stop_reason"].get<std::string>(), d["simulated_time"].get<double>(),
                     d["wall_time"].get<double>());
}

}  // namespace

TEST_CASE("repose test: a heap forms on the plate with a plausible angle; the side view and the 3-D snapshot are written") {
  const auto png = (std::filesystem::temp_directory_path() / "demcal_repose_test_side_view.png").string();
  const auto vtk = std::filesystem::temp_directory_path() / fmt::format("demcal_repose_test_vtk_{}", ::getpid());
  std::filesystem::remove(png);
  std::filesystem::remove_all(vtk);
  demcal::lab::set_snapshot_writer(demcal::io::write_system_snapshot);
  const Responses r = run_tiny(0.35, 0.0, 1, png, vtk.string());
  demcal::lab::set_snapshot_writer({});
  // The final state for ParaView: one vertex per particle with its radius, and the scene's meshes.
  const auto arrays = test_support::read_vtk_arrays(test_support::slurp(vtk / "repose_heap.vtp"));
  const auto& radius = test_support::vtk_array(arrays, "radius");
  CHECK(radius.bits.size() == r.diagnostics["particle_count"].get<std::size_t>());
  CHECK(std::filesystem::file_size(vtk / "repose_heap_meshes.vtp") > 1000);
  std::filesystem::remove_all(vtk);
  MESSAGE("cohesionless reference heap: ", summary(r));
  const double a = r.value("repose_angle");
  CHECK(a > 15 * deg);
  CHECK(a < 60 * deg);
  const double sd = r.diagnostics["sd_angle"].get<double>();
  CHECK(std::isfinite(sd));
  CHECK(sd >= 0);
  CHECK(sd < 15 * deg);
  CHECK(r.diagnostics["sector_angles"].size() == 4);
  CHECK(r.diagnostics["particles_on_plate"].get<int>() >= 200);
  CHECK(r.diagnostics["heap_height"].get<double>() > 4 * r.diagnostics["particle_radius"].get<double>());
  CHECK(r.diagnostics["stop_reason"].get<std::string>().rfind("at rest", 0) == 0);
  CHECK(r.diagnostics["factory_seed"].get<std::uint64_t>() == ReposeTest::factory_seed(1));
  CHECK(r.diagnostics["profile"] == "quick");
  CHECK(r.diagnostics["powder_shear_modulus"].get<double>() == doctest::Approx(1e6));
  CHECK(std::filesystem::file_size(png) > 1000);
  std::filesystem::remove(png);
}

TEST_CASE("repose test: a run can stop once the measured angle has settled, and it records the settling") {
  // Kinetic-energy rest made unreachable (1e-40 J, far below what a damped heap reaches in the run's
  // 1.5 s, whatever the compiler's flags): without the angle rule the run would go to its limit.
  // Type C rolling (a damping ratio on both powder pairs), since a heap under the constant torque of type A
  // creeps by degrees per second and never settles (experiments/test-precision/README.md).
  auto params = test_parameters(0.35, 0.0);
  for (const char* pair : {"powder-powder", "powder-steel"}) {
    demcal::core::Parameter p;
    p.name = std::string(pair) + ".rolling_damping_ratio";
    p.value = 0.3;
    p.unit = "-";
    p.source = "fixed";
    p.stage = "test";
    params.set(p);
  }
  auto c = tiny_config();
  c.rest_kinetic_energy = 1e-40;
  c.rest_angle_window = 0.2;
  c.rest_angle_tolerance = 1 * deg;
  RunOptions o;
  const Responses r = ReposeTest(c).run(params, o);
  MESSAGE("settled: ", summary(r));
  const auto& d = r.diagnostics;
  CHECK(d["stop_reason"].get<std::string>().rfind("angle settled", 0) == 0);
  CHECK(d["simulated_time"].get<double>() < c.quick.time_limit);
  const auto& angles = d["settle_angles_deg"];
  REQUIRE(angles.size() >= 10);
  CHECK(angles.size() == d["settle_times"].size());
  // The last 0.2 s of checks lie within the tolerance, and so the rate over the last 0.1 s is small (a
  // least-squares slope through points in a band of width w over a time T is at most about 2w/T).
  double lo = INFINITY, hi = -INFINITY;
  const double t_end = d["settle_times"].back().get<double>();
  for (std::size_t k = 0; k < angles.size(); ++k)
    if (d["settle_times"][k].get<double>() >= t_end - 0.2) {
      lo = std::min(lo, angles[k].get<double>());
      hi = std::max(hi, angles[k].get<double>());
    }
  CHECK(hi - lo <= 1 + 1e-12);
  CHECK(std::abs(d["angle_rate_at_stop_deg_per_s"].get<double>()) < 2 * 1 / 0.1);
  CHECK(angles.back().get<double>() == doctest::Approx(r.value("repose_angle") / deg).epsilon(1e-9));
}

TEST_CASE("repose test: the angle rises with powder-powder rolling friction") {
  const Responses low = run_tiny(0.05, 0.0), high = run_tiny(0.45, 0.0);
  MESSAGE("mu_r = 0.05: ", summary(low));
  MESSAGE("mu_r = 0.45: ", summary(high));
  CHECK(high.value("repose_angle") > low.value("repose_angle") + 10 * deg);
}

TEST_CASE("repose test: the angle rises with JKR surface energy") {
  // γ = 0.3 J/m² (Table 5's high level) builds a cohesive tower with overhangs on this small plate;
  // 0.1 J/m² (its low level) already shows the trend. It is shown at
  // μr 0.05: at μr 0.35 rolling resistance already holds the slope and γ = 0.1 adds only about 1.5°
  // (40.0° → 41.5° over these five seeds), less than one heap's noise, so that contrast passed or
  // failed with the compiler's choice of fused multiply-adds. At μr 0.05 it is 22° → 50°.
  // A 400-particle heap is one realization of a chaotic pour (a last-bit change in the arithmetic
  // gives another heap, with a sector spread of up to 8°), so the trend is a significant rise of the
  // mean over five pour seeds (one-sided Welch t test at 5 %), not a margin on one heap. The cohesive
  // heap stands with overhangs that leave a quarter sector too few surface points, so the heaps are
  // read as the test reads them by default: one fit over every azimuth.
  auto run = [](double gamma, std::uint64_t seed) {
    auto c = tiny_config();
    c.measurement.sectors = 1;
    RunOptions o;
    o.seed = seed;
    return ReposeTest(c).run(test_parameters(0.05, gamma), o);
  };
  std::vector<double> none, sticky;
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    const Responses n = run(0.0, seed);
    const Responses s = run(0.1, seed);
    MESSAGE("seed ", seed, ": gamma = 0: ", summary(n));
    MESSAGE("seed ", seed, ": gamma = 0.1 J/m^2: ", summary(s));
    CHECK(s.diagnostics["powder_powder_normal_model"] == "jkr");
    CHECK(n.diagnostics["powder_powder_normal_model"] == "hertz");
    none.push_back(n.value("repose_angle") / deg);
    sticky.push_back(s.value("repose_angle") / deg);
  }
  auto mean_var = [](const std::vector<double>& v) {
    double m = 0, ss = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) ss += (x - m) * (x - m);
    return std::pair{m, ss / (v.size() - 1)};
  };
  const auto [m0, v0] = mean_var(none);
  const auto [m1, v1] = mean_var(sticky);
  const double se2 = v0 / 5 + v1 / 5, t = (m1 - m0) / std::sqrt(se2);
  const double df = se2 * se2 / ((v0 / 5) * (v0 / 5) / 4 + (v1 / 5) * (v1 / 5) / 4);
  MESSAGE("mean angle ", m0, " deg -> ", m1, " deg; Welch t = ", t, " on ", df, " df");
  CHECK(t > demcal::stats::t_quantile(0.95, df));
}

TEST_CASE("repose test: with the funnel simulated, free-flowing powder runs through it and a cohesive one arches") {
  ReposeTestConfig c = tiny_config();
  c.simulate_funnel = true;
  c.geometry.funnel_top_diameter = 0.030;
  c.geometry.funnel_height = 0.012;
  c.quick.time_limit = 2.0;
  RunOptions o;
  const Responses r = ReposeTest(c).run(test_parameters(0.35, 0.0), o);
  MESSAGE("funnel, free-flowing: ", summary(r), "; in the funnel ", r.diagnostics["powder_mass_in_funnel"].get<double>() * 1e3,
          " g of ", r.diagnostics["powder_mass_inserted"].get<double>() * 1e3, " g");
  CHECK(r.diagnostics["funnel"] == "simulated (steel cone)");
  CHECK(!r.diagnostics.contains("warning"));
  CHECK(r.diagnostics["powder_mass_in_funnel"].get<double>() < 0.05 * r.diagnostics["powder_mass_inserted"].get<double>());
  CHECK(r.diagnostics["particles_on_plate"].get<int>() > 300);
  CHECK(r.value("repose_angle") > 20 * deg);
  // An outlet of 2.5 particle diameters with strong cohesion: the powder bridges over it.
  c.geometry.funnel_outlet_diameter = 2.5 * 2 * c.simulated_radius();
  c.quick.time_limit = 0.6;
  try {
    const Responses jammed = ReposeTest(c).run(test_parameters(0.35, 0.3), o);
    MESSAGE("funnel, cohesive: ", summary(jammed));
    CHECK(jammed.diagnostics.contains("warning"));
  } catch (const demcal::core::InputError& e) {  // nothing, or too little, reached the plate to measure
    MESSAGE("funnel, cohesive: ", std::string(e.what()));
    CHECK(std::string(e.what()).find("left in the funnel") != std::string::npos);
    CHECK(std::string(e.what()).find(" 0 g left") == std::string::npos);
  }
}

TEST_CASE("repose test: the same seed gives the same heap, another seed another") {
  const Responses again = run_tiny(0.35, 0.0, 1);
  CHECK(again.value("repose_angle") == reference_run().value("repose_angle"));
  CHECK(again.diagnostics["particle_count"] == reference_run().diagnostics["particle_count"]);
  const Responses other = run_tiny(0.35, 0.0, 2);
  CHECK(other.value("repose_angle") != reference_run().value("repose_angle"));
  CHECK(other.diagnostics["factory_seed"].get<std::uint64_t>() == ReposeTest::factory_seed(2));
  CHECK(other.diagnostics["powder_powder_rolling_model"] == "type_a");  // the run records its rolling model
}

TEST_CASE("repose test: bad configs are InputErrors naming the field") {
  auto expect_field = [](auto&& f, const std::string& field) {
    try {
      f();
      FAIL("no InputError for ", field);
    } catch (const InputError& e) {
      CHECK(e.field() == field);
    }
  };
  expect_field([] { auto c = tiny_config(); c.quick.powder_mass = -1e-3; ReposeTest t(c); }, "repose.quick.powder_mass");
  expect_field([] { auto c = tiny_config(); c.paper.mass_rate = 0; ReposeTest t(c); }, "repose.paper.mass_rate");
  expect_field([] { auto c = tiny_config(); c.quick.time_limit = 0.1; ReposeTest t(c); }, "repose.quick.time_limit");
  expect_field([] { auto c = tiny_config(); c.scaling_factor = 0.5; ReposeTest t(c); }, "repose.scaling_factor");
  expect_field([] { auto c = tiny_config(); c.scaling_factor = 35; ReposeTest t(c); },
               "repose.geometry.funnel_outlet_diameter");  // 7.4 mm spheres do not fit the 10 mm outlet box
  expect_field([] { auto c = tiny_config(); c.catch_floor_depth = 1e-4; ReposeTest t(c); }, "repose.catch_floor_depth");
  expect_field([] { auto c = tiny_config(); c.measurement.fit_high = 1.5; ReposeTest t(c); }, "repose.measurement.fit_low");
  expect_field([] { auto c = tiny_config(); c.time_step_fraction = 0.8; ReposeTest t(c); }, "repose.time_step_fraction");

  nlohmann::json j = {{"geometry", geometry_file}, {"quick", {{"powder_mass", -0.001}}}};
  expect_field([&] { ReposeTestConfig c; from_json(j, c); }, "repose.quick.powder_mass");
  j = {{"geometry", geometry_file}, {"pour_rate", 1}};
  expect_field([&] { ReposeTestConfig c; from_json(j, c); }, "repose.pour_rate");
  j = {{"geometry", geometry_file}, {"quick", {{"mass", 1}}}};
  expect_field([&] { ReposeTestConfig c; from_json(j, c); }, "repose.quick.mass");
  j = {{"geometry", geometry_file}, {"progress", "yes"}};
  expect_field([&] { ReposeTestConfig c; from_json(j, c); }, "repose.progress");
  j = {{"scaling_factor", 6}};
  expect_field([&] { ReposeTestConfig c; from_json(j, c); }, "repose.geometry");

  // The file form reads back what it wrote, and the paper's values are the defaults.
  ReposeTestConfig c;
  from_json(nlohmann::json{{"geometry", geometry_file}}, c);
  CHECK(c.scaling_factor == 6);
  CHECK(c.paper.powder_mass == doctest::Approx(5e-3));
  CHECK(c.paper.time_limit == 5);
  CHECK(c.geometry.funnel_outlet_diameter == doctest::Approx(0.010));
  nlohmann::json out;
  to_json(out, c);
  ReposeTestConfig back;
  from_json(out, back);
  nlohmann::json out2;
  to_json(out2, back);
  CHECK(out == out2);

  // A parameter set without a factor is refused before any simulation.
  auto p = test_parameters(0.35, 0.0);
  p.parameters.erase(p.parameters.begin());
  CHECK_THROWS_AS(ReposeTest(tiny_config()).run(p, RunOptions{}), InputError);
}

// Manual runs (skipped by default; run with --no-skip): the config is read from the JSON file named
// by REPOSE_CONFIG, the profile from REPOSE_PROFILE (default quick), rolling friction and surface
// energy from REPOSE_MUR / REPOSE_GAMMA (default Table 5's centre), and the diagnostics are printed.
TEST_CASE("repose test: manual run of REPOSE_CONFIG" * doctest::skip()) {
  const char* path = std::getenv("REPOSE_CONFIG");
  if (!path) return;
  std::ifstream in(path);
  ReposeTestConfig c;
  from_json(nlohmann::json::parse(in), c);
  RunOptions o;
  if (const char* p = std::getenv("REPOSE_PROFILE")) o.profile = p;
  if (const char* s = std::getenv("REPOSE_SEED")) o.seed = std::stoull(s);
  const double mur = std::getenv("REPOSE_MUR") ? std::stod(std::getenv("REPOSE_MUR")) : 0.35;
  const double gamma = std::getenv("REPOSE_GAMMA") ? std::stod(std::getenv("REPOSE_GAMMA")) : 0.2;
  auto params = centre_parameters(mur, gamma);
  if (const char* g = std::getenv("REPOSE_G")) {
    auto p = params.get("powder.shear_modulus");
    p.value = std::stod(g);
    params.set(p);
  }
  const auto r = ReposeTest(c).run(params, o);
  MESSAGE(r.diagnostics.dump(1));
}
