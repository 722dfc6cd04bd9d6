#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <Eigen/Geometry>
#include <fmt/format.h>

#include "demcal/calib/paper_calibration.hpp"
#include "demcal/core/error.hpp"
#include "demcal/lab/registry.hpp"
#include "demcal/lab/seed_tests.hpp"

using namespace demcal;
using namespace demcal::lab;

namespace {

core::ParameterSet paper_set() {
  static const core::ParameterSet s = calib::calibrate_from_paper_data({std::string(DEMCAL_SOURCE_DIR) + "/data/paper", 1});
  return s;
}

core::ParameterSet with(const std::string& name, double value) {
  core::ParameterSet s = paper_set();
  for (auto& p : s.parameters)
    if (p.name == name) p.value = value;
  return s;
}

RunOptions quick(std::uint64_t seed = 1) {
  RunOptions o;
  o.seed = seed;
  return o;
}

}  // namespace

TEST_CASE("rebound height rises with seed-powder restitution, the same seed repeats the run") {
  ReboundConfig c;
  c.drop_height = 0.05;
  c.orientations_quick = 3;
  const ReboundTest test(c);
  const double low = test.run(with("seed-powder.restitution", 0.1), quick()).value("rebound_height");
  const double high = test.run(with("seed-powder.restitution", 0.5), quick()).value("rebound_height");
  MESSAGE(fmt::format("rebound from 50 mm: e 0.1 -> {:.3f} mm, e 0.5 -> {:.3f} mm (upper bound e^2 H: {:.2f}, {:.2f} mm)",
                      low * 1e3, high * 1e3, 0.01 * 50, 0.25 * 50));
  CHECK(high > 2 * low);
  CHECK(high < 0.25 * 0.05 * 1.05);  // a rigid body cannot rebound higher than e²·H (plus sampling slack)
  CHECK(low > 0);
  CHECK(test.run(with("seed-powder.restitution", 0.1), quick()).value("rebound_height") == low);
  CHECK(test.run(with("seed-powder.restitution", 0.1), quick(2)).value("rebound_height") != low);
}

TEST_CASE("rebound release pose: every drop's shortest axis within the tilt cap, and a flat drop is blind to its yaw") {
  // The body's z axis (its shortest, vertical when lying flat) is turned to R·e_z; its angle from the
  // vertical must stay within tilt_max_deg, and the drops' tilts must spread over the cap.
  ReboundConfig capped;
  capped.drop_height = 0.05;
  capped.orientations_quick = 8;
  capped.tilt_max = 40 * degree;
  const Responses r = ReboundTest(capped).run(paper_set(), quick());
  double largest = 0, smallest = 180;
  for (const auto& run : r.diagnostics["runs"]) {
    const auto& q = run["orientation_wxyz"];
    const Eigen::Quaterniond rot(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
    const double tilt = std::acos(std::clamp((rot * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0)) / degree;
    largest = std::max(largest, tilt), smallest = std::min(smallest, tilt);
  }
  MESSAGE(fmt::format("tilt cap 40 deg, 8 drops: tilts {:.1f}..{:.1f} deg", smallest, largest));
  CHECK(largest <= 40.0 + 1e-9);
  CHECK(largest - smallest > 10.0);
  CHECK(r.diagnostics["tilt_max_deg"].get<double>() == doctest::Approx(40));
  // Dropped flat (tilt 0) the drops differ only in yaw about the vertical, which the plane wall
  // cannot see: their rebound heights agree to round-off, where uniform poses scatter by millimetres.
  ReboundConfig flat = capped;
  flat.tilt_max = 0.0;
  const Responses f = ReboundTest(flat).run(paper_set(), quick());
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& run : f.diagnostics["runs"]) {
    lo = std::min(lo, run["rebound_height_m"].get<double>());
    hi = std::max(hi, run["rebound_height_m"].get<double>());
  }
  MESSAGE(fmt::format("dropped flat from 50 mm, 8 yaws: rebound {:.4f}..{:.4f} mm", lo * 1e3, hi * 1e3));
  CHECK(lo > 0);
  CHECK(hi - lo < 1e-6 * hi + 1e-9);
}

TEST_CASE("sliding angle rises with seed-powder static friction and sits near atan(mu_s) for a flat seed") {
  InclineConfig c;
  c.start_angle_quick = 15 * degree;
  c.tilt_rate_quick = 10 * degree;
  const InclineTest test(c);
  double previous = 0;
  for (double mu : {0.4, 0.8}) {
    const Responses r = test.run(with("seed-powder.static_friction", mu), quick());
    const double angle = r.value("sliding_angle");
    MESSAGE(fmt::format("mu_s {}: sliding at {:.2f} deg, atan(mu_s) {:.2f} deg ({:.2f} s wall)", mu, angle / degree,
                        std::atan(mu) / degree, r.diagnostics["wall_time_s"].get<double>()));
    CHECK(r.diagnostics["slid"].get<bool>());
    CHECK(angle > previous);
    CHECK(std::abs(angle - std::atan(mu)) < 2.0 * degree);
    previous = angle;
  }
}

TEST_CASE("rolling distance falls with seed-powder rolling friction") {
  const RollingTest test;
  const Responses low = test.run(with("seed-powder.rolling_friction", 0.05), quick());
  const Responses high = test.run(with("seed-powder.rolling_friction", 0.5), quick());
  MESSAGE(fmt::format("rolling: mu_r 0.05 -> {:.2f} mm, mu_r 0.5 -> {:.2f} mm", low.value("rolling_distance") * 1e3,
                      high.value("rolling_distance") * 1e3));
  for (const auto& run : low.diagnostics["runs"]) CHECK(run["came_to_rest"].get<bool>());
  CHECK(low.value("rolling_distance") > 1.5 * high.value("rolling_distance"));
}

TEST_CASE("glued powder bed: rebound, sliding and rolling keep their trends on the bed") {
  PowderPlate bed;  // the real 0.212 mm powder
  bed.bed = true;
  ReboundConfig rc;
  rc.drop_height = 0.05;
  rc.orientations_quick = 3;
  rc.plate = bed;
  const ReboundTest rebound(rc);
  const Responses r_low = rebound.run(with("seed-powder.restitution", 0.1), quick());
  const Responses r_high = rebound.run(with("seed-powder.restitution", 0.5), quick());
  CHECK(r_low.diagnostics["plate"]["bed_spheres"].get<int>() > 1000);
  CHECK(r_high.value("rebound_height") > 2 * r_low.value("rebound_height"));
  CHECK(r_high.value("rebound_height") < 0.25 * 0.05);  // below e²·H

  // The seed only has to slip 0.5 mm: a 3 mm margin of bed is enough. Each run starts 6° below
  // atan(μs). Bumps cannot make sliding easier than on a flat plate of the same friction.
  std::vector<double> angles;
  for (double mu : {0.4, 0.8}) {
    InclineConfig ic;
    ic.start_angle_quick = std::atan(mu) - 6 * degree;
    ic.tilt_rate_quick = 10 * degree;
    ic.plate = bed;
    ic.plate.bed_margin = 3e-3;
    const Responses r = InclineTest(ic).run(with("seed-powder.static_friction", mu), quick());
    MESSAGE(fmt::format("mu_s {}: sliding on the 0.212 mm bed at {:.2f} deg, atan(mu_s) {:.2f} deg ({:.1f} s wall)", mu,
                        r.value("sliding_angle") / degree, std::atan(mu) / degree, r.diagnostics["wall_time_s"].get<double>()));
    CHECK(r.diagnostics["slid"].get<bool>());
    CHECK(r.value("sliding_angle") > std::atan(mu) - 0.5 * degree);
    angles.push_back(r.value("sliding_angle"));
  }
  CHECK(angles[1] > angles[0] + 10 * degree);

  // Rolling on a 0.5 mm bed (a 0.212 mm bed along the whole path is ~10^5 spheres: docs/lab-tests.md), one
  // straight release.
  RollingConfig lc;
  lc.releases_quick = 1;
  lc.plate = bed;
  lc.plate.bed_diameter = 0.5e-3;
  lc.bed_length = 0.1;
  lc.bed_half_width = 0.02;
  const RollingTest rolling(lc);
  const Responses l_low = rolling.run(with("seed-powder.rolling_friction", 0.05), quick());
  const Responses l_high = rolling.run(with("seed-powder.rolling_friction", 0.5), quick());
  MESSAGE(fmt::format("on the bed: rebound e 0.1 -> {:.3f} mm, 0.5 -> {:.3f} mm; rolling mu_r 0.05 -> {:.2f} mm, 0.5 -> {:.2f} mm",
                      r_low.value("rebound_height") * 1e3, r_high.value("rebound_height") * 1e3,
                      l_low.value("rolling_distance") * 1e3, l_high.value("rolling_distance") * 1e3));
  for (const Responses* r : {&l_low, &l_high})
    for (const auto& run : r->diagnostics["runs"]) {
      CHECK(run["came_to_rest"].get<bool>());
      CHECK(!run.contains("warning"));  // the seed stayed on the bed
    }
  CHECK(l_low.value("rolling_distance") > 1.3 * l_high.value("rolling_distance"));
}

TEST_CASE("seed tests: registry, factors and bad configs name the field") {
  CHECK(virtual_test_names() == std::vector<std::string>{"rebound", "incline", "rolling", "repose", "suspension", "mixing", "fluidization", "pot-flow"});
  for (const std::string name : {"repose", "mixing", "pot-flow"}) {
    try {
      make_virtual_test(name);
      FAIL("expected an InputError: the test needs its apparatus");
    } catch (const core::InputError& e) {
      CHECK(e.field() == name + ".geometry");
    }
  }
  for (const std::string name : {"rebound", "incline", "rolling"}) {
    const auto t = make_virtual_test(name);
    CHECK(t->name() == name);
    CHECK(std::find(t->factors().begin(), t->factors().end(), "seed-powder.static_friction") != t->factors().end());
  }
  CHECK_THROWS_AS(make_virtual_test("pendulum"), core::InputError);
  try {
    make_virtual_test("rebound", nlohmann::json{{"drop_hieght", 0.1}});
    FAIL("expected an InputError");
  } catch (const core::InputError& e) {
    CHECK(e.field() == "rebound.drop_hieght");
  }
  try {
    make_virtual_test("rolling", nlohmann::json{{"incline_angle_deg", 95}});
    FAIL("expected an InputError");
  } catch (const core::InputError& e) {
    CHECK(e.field() == "rolling.incline_angle_deg");
  }
  for (const auto& [config, field] : std::vector<std::pair<nlohmann::json, std::string>>{
           {{{"plate", "carpet"}}, "rebound.plate"},
           {{{"plate", "bed"}, {"bed_diameter", 1.0}}, "rebound.bed_diameter"},
           {{{"bed_margin", -1}}, "rebound.bed_margin"},
           {{{"tilt_max_deg", 200}}, "rebound.tilt_max_deg"}}) {
    try {
      make_virtual_test("rebound", config);
      FAIL("expected an InputError for " << config.dump());
    } catch (const core::InputError& e) {
      CHECK(e.field() == field);
    }
  }
  core::ParameterSet missing = paper_set();
  std::erase_if(missing.parameters, [](const core::Parameter& p) { return p.name == "seed-powder.restitution"; });
  CHECK_THROWS_AS(ReboundTest().run(missing, quick()), core::InputError);
}

TEST_CASE("a run whose cost exceeds the limit is refused before it starts, with the estimate") {
  // A shear modulus of 1e308 Pa makes the Rayleigh step ~1e-157 s: without the bound the rebound
  // would run for ever; with it, the error comes at once and names the limit.
  // (The quick profile softens the incline's and rolling's materials, so those are refused at the paper's.)
  const auto stiff = with("seed.shear_modulus", 1e308);
  for (const std::string name : {"rebound", "incline", "rolling"}) {
    CAPTURE(name);
    RunOptions o = quick();
    if (name != "rebound") o.profile = "paper";
    try {
      make_virtual_test(name)->run(stiff, o);
      FAIL("expected an InputError");
    } catch (const core::InputError& e) {
      CHECK(e.field() == "max_particle_steps");
      CHECK(std::string(e.what()).find("particle-steps, above the limit 1e+11") != std::string::npos);
    }
  }
  // The estimate is an upper bound: the paper's set at the quick profile is far inside the default,
  // and refused by a limit below its own estimate.
  RunOptions tight = quick();
  tight.max_particle_steps = 1e6;
  CHECK_THROWS_WITH_AS(make_virtual_test("incline")->run(paper_set(), tight), doctest::Contains("above the limit 1e+06"), core::InputError);
  tight.max_particle_steps = 1e11;
  CHECK_NOTHROW(require_affordable("x", 1.0, 1e-6, 1e5, tight));
  CHECK_THROWS_AS(require_affordable("x", 1.0, 1e-6, 1.0000001e5, tight), core::InputError);
  CHECK_THROWS_AS(require_affordable("x", 0.0, 0.0, 1, tight), core::InputError);  // 0/0: no estimate
  tight.max_particle_steps = 0;
  CHECK_THROWS_WITH_AS(tight.validate(), doctest::Contains("max_particle_steps"), core::InputError);
}
