// Scene files (demcal.scene/1): strict parsing, building, the run driver's CSV and VTK outputs, and
// `demcal simulate` end to end.
#include <doctest/doctest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "demcal/core/csv.hpp"
#include "demcal/core/error.hpp"
#include "demcal/dem/time_step.hpp"
#include "demcal/io/scene.hpp"
#include "demcal/io/scene_motion.hpp"
#include "demcal/io/scene_run.hpp"
#include "demcal/io/vtk_output.hpp"
#include "scene_fixture.hpp"
#include "support.hpp"

using nlohmann::json;
using namespace demcal;
namespace fs = std::filesystem;

namespace {

// A sphere of radius 5 mm at z = 30 mm above a floor, and a second, fixed one in the air far away.
json drop_scene() {
  return test_support::glass_and_steel_scene(R"({
    "name": "test-drop",
    "particles": [
      {"position": [0, 0, 0.03], "radius": 0.005, "material": "glass"},
      {"position": [0.1, 0, 0.03], "radius": 0.004, "material": "glass", "fixed": true}
    ],
    "walls": [{"point": [0, 0, 0], "normal": [0, 0, 2], "material": "steel"}],
    "time_step": {"rayleigh_fraction": 0.2},
    "duration": 0.4,
    "outputs": {"interval": 0.01, "energy_csv": true, "tracked_particles": [0]}
  })");
}

// The field named by the InputError that parsing and building `j` throw, or "" if none is thrown.
std::string error_field(const json& j) {
  try {
    io::build_scene(io::parse_scene(j));
  } catch (const core::InputError& e) {
    return e.field();
  }
  return "";
}

using test_support::count;
using test_support::fresh_dir;
using test_support::run_cli;
using test_support::slurp;

}  // namespace

TEST_CASE("scene: a parsed scene builds the system it describes and survives a JSON round trip") {
  json j = drop_scene();
  j["scaling"] = {{"factor", 2.0}, {"cohesion", "linear"}};
  j["periodic"] = json::array({{{"axis", "y"}, {"lo", -0.1}, {"hi", 0.1}}});
  j["factories"] = json::array({{{"region_lo", {-0.05, -0.05, 0.05}}, {"region_hi", {0.05, 0.05, 0.08}},
                                 {"radius_min", 0.002}, {"radius_max", 0.003}, {"material", "glass"},
                                 {"mass_rate", 0.01}, {"target_mass", 0.001}}});
  const io::SceneConfig c = io::parse_scene(j);
  REQUIRE(c.materials.size() == 2);
  CHECK(c.materials[1].name == "steel");
  REQUIRE(c.particles.size() == 2);
  CHECK(c.particles[1].material == 0);
  CHECK(c.walls[0].material == 1);
  CHECK(c.particles[1].fixed);
  CHECK(c.interactions[1].params.restitution == 0.3);
  CHECK(c.factories.size() == 1);
  CHECK(c.factories[0].update_steps == 50);
  // A factory without a seed gets one derived from the scene seed, different for another root seed.
  json j2 = j;
  j2["seed"] = 2;
  CHECK(io::parse_scene(j2).factories[0].config.seed != c.factories[0].config.seed);
  CHECK(c.gravity.z() == doctest::Approx(-9.81));

  // Round trip: the canonical JSON parses back to the same canonical JSON (and the same hash).
  const json canonical = io::to_json(c);
  CHECK(io::to_json(io::parse_scene(canonical)) == canonical);
  CHECK(io::scene_hash(io::parse_scene(canonical)) == io::scene_hash(c));
  CHECK(io::scene_hash(io::parse_scene(j2)) != io::scene_hash(c));

  const io::Scene s = io::build_scene(c);
  REQUIRE(s.system.size() == 2);
  CHECK(s.system.wall_count() == 1);
  CHECK(s.system.wall(0).normal.z() == doctest::Approx(1.0));  // normalised
  CHECK(s.system.radius(0) == doctest::Approx(0.010));           // radius × h = 2
  CHECK(s.system.wall(0).material == 1);
  CHECK(s.system.scaling().factor == 2.0);
  CHECK(s.factories.size() == 1);
  // Linear cohesion rule and E kept: the steel–glass restitution is unchanged by scaling.
  CHECK(s.system.interactions().pair(0, 1).params.restitution == 0.3);
  // The step is 0.2 × the smallest Rayleigh time, here the factory's smallest sphere (2 mm × 2).
  const double tr = dem::rayleigh_time(0.004, c.materials[0]);
  CHECK(s.rayleigh_time == doctest::Approx(tr));
  CHECK(s.system.time_step() == doctest::Approx(0.2 * s.rayleigh_time));
}

TEST_CASE("scene: the data/scenes examples parse and build") {
  for (const char* name : {"drop.json", "jkr_pile.json", "seed_drop.json"}) {
    CAPTURE(name);
    const io::SceneConfig c = io::read_scene(std::string(DEMCAL_SOURCE_DIR) + "/data/scenes/" + name);
    const io::Scene s = io::build_scene(c);
    CHECK(s.system.time_step() > 0.0);
    CHECK(s.system.wall_count() + s.system.mesh_count() >= 1);
  }
}

TEST_CASE("scene: a dropped sphere lands on the floor (tracked z in energy.csv)") {
  const fs::path dir = fresh_dir("drop");
  io::SceneRunOptions options;
  options.output_directory = dir.string();
  const io::SceneRunSummary summary = io::run_scene(io::parse_scene(drop_scene()), options);
  CHECK(summary.simulated_time == doctest::Approx(0.4).epsilon(1e-3));
  const auto table = core::CsvTable::read((dir / "energy.csv").string());
  const Eigen::VectorXd z = table.numeric_column("p0_z");
  const Eigen::VectorXd t = table.numeric_column("time");
  REQUIRE(static_cast<std::size_t>(z.size()) == summary.snapshots);
  CHECK(z(0) == doctest::Approx(0.03));
  CHECK(t(0) == 0.0);
  // Rows sit on the step nearest each multiple of the interval.
  CHECK(t(10) == doctest::Approx(0.1).epsilon(0.005));
  // Free fall from 25 mm above contact takes 71 ms; after 0.4 s it rests at the floor + radius
  // (the Hertz static overlap is ≈ 5 µm).
  CHECK(z(z.size() - 1) == doctest::Approx(0.005).epsilon(0.004));
  CHECK(z(z.size() - 1) < 0.005);
  CHECK(std::abs(table.number(table.rows() - 1, "p0_vz")) < 1e-3);
  CHECK(table.number(table.rows() - 1, "contacts") == 1.0);
  // The fixed sphere never moves; its mass counts in the gravitational energy but not the kinetic.
  CHECK(table.number(table.rows() - 1, "kinetic") < 1e-6);
  // run.json records the scene hash, seed and version.
  const json run = json::parse(slurp(dir / "run.json"));
  CHECK(run["status"] == "finished");
  CHECK(run["scene_hash"] == io::scene_hash(io::parse_scene(drop_scene())));
  CHECK(run["demcal_version"].get<std::string>().size() > 0);
  CHECK(run["seed"] == 1);
  fs::remove_all(dir);
}

TEST_CASE("scene: bad input is an InputError naming the field") {
  json j = drop_scene();
  j["materials"][0]["colour"] = "green";
  CHECK(error_field(j) == "materials[0].colour");
  j = drop_scene();
  j["gravityy"] = {0, 0, -9.81};
  CHECK(error_field(j) == "gravityy");
  j = drop_scene();
  j["outputs"]["vtk_every"] = 3;
  CHECK(error_field(j) == "outputs.vtk_every");

  j = drop_scene();
  j["interactions"][1]["restitution"] = 0.0;
  CHECK(error_field(j) == "interactions[1].restitution");
  j["interactions"][1]["restitution"] = 1.2;
  CHECK(error_field(j) == "interactions[1].restitution");
  j["interactions"][1]["restitution"] = 1.0;  // e = 1 is allowed
  CHECK(error_field(j) == "");

  j = drop_scene();
  j["materials"][1]["poisson_ratio"] = 0.5;
  CHECK(error_field(j) == "materials[1].poisson_ratio");
  j["materials"][1]["poisson_ratio"] = -1.0;
  CHECK(error_field(j) == "materials[1].poisson_ratio");

  j = drop_scene();
  j["interactions"][0]["static_friction"] = -0.1;
  CHECK(error_field(j) == "interactions[0].static_friction");
  j = drop_scene();
  j["interactions"][2]["rolling_friction"] = -0.1;
  CHECK(error_field(j) == "interactions[2].rolling_friction");

  j = drop_scene();
  j["time_step"] = {{"seconds", 1e-2}};  // far above the Rayleigh time (≈ 0.27 ms)
  CHECK(error_field(j) == "time_step");
  j["time_step"] = {{"rayleigh_fraction", 1.5}};
  CHECK(error_field(j) == "time_step");
  j["time_step"] = {{"seconds", 1e-6}, {"rayleigh_fraction", 0.1}};
  CHECK(error_field(j) == "time_step");

  j = drop_scene();
  j["particles"].push_back({{"position", {0.004, 0, 0.03}}, {"radius", 0.002}, {"material", "glass"}});
  CHECK(error_field(j) == "particles[2]");  // overlaps particle 0
  j = drop_scene();
  j["particles"][0]["position"] = {0, 0, 0.004};
  CHECK(error_field(j) == "particles[0]");  // overlaps the floor

  j = drop_scene();
  j["interactions"].erase(1);
  const auto missing = [&] {
    try {
      io::parse_scene(j);
    } catch (const core::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  CHECK(missing.find("interactions") == 0);
  CHECK(missing.find("[glass, steel]") != std::string::npos);

  j = drop_scene();
  j["particles"][0]["material"] = "wood";
  CHECK(error_field(j) == "particles[0].material");
  j = drop_scene();
  j["interactions"][0]["normal"] = "dmt";
  CHECK(error_field(j) == "interactions[0].normal");
  j = drop_scene();
  j["interactions"][0]["surface_energy"] = 0.1;  // would be ignored by the Hertz law
  CHECK(error_field(j) == "interactions[0].surface_energy");
  j = drop_scene();
  j["particles"][0]["radius"] = "big";
  CHECK(error_field(j) == "particles[0].radius");
  j = drop_scene();
  j["particles"][0]["position"] = {0, 0};
  CHECK(error_field(j) == "particles[0].position");
  j = drop_scene();
  j["outputs"]["tracked_particles"] = {5};
  CHECK(error_field(j) == "outputs.tracked_particles[0]");
  j = drop_scene();
  j["outputs"].erase("interval");
  CHECK(error_field(j) == "outputs.interval");
  j = drop_scene();
  j["duration"] = -1;
  CHECK(error_field(j) == "duration");
  j = drop_scene();
  j["schema"] = "demcal.scene/2";
  CHECK(error_field(j) == "schema");
  j = drop_scene();
  j["scaling"] = {{"factor", 0.5}};
  CHECK(error_field(j) == "scaling.factor");
  j = drop_scene();
  j["periodic"] = json::array({{{"axis", "w"}, {"lo", 0}, {"hi", 1}}});
  CHECK(error_field(j) == "periodic[0].axis");
  j = drop_scene();
  j["factories"] = json::array({{{"region_lo", {0, 0, 0.05}}, {"region_hi", {0.01, 0.01, 0.06}}, {"radius_min", 0.002},
                                 {"radius_max", 0.001}, {"material", "glass"}, {"mass_rate", 1}, {"target_mass", 1}}});
  CHECK(error_field(j) == "factories[0].radius_max");
  // The factory's spheres bound the time step too: 40 µs is below the particles' Rayleigh time
  // (≈ 0.22 ms) but not below that of the factory's 0.2 mm spheres (≈ 11 µs).
  j["factories"][0]["radius_max"] = 0.002;
  j["factories"][0]["radius_min"] = 0.0002;
  j["time_step"] = {{"seconds", 4e-5}};
  CHECK(error_field(j) == "time_step");
}

TEST_CASE("scene: VTK snapshots hold every particle and the .pvd lists every snapshot") {
  json j = drop_scene();
  j["particles"].push_back({{"position", {-0.05, 0, 0.02}}, {"radius", 0.003}, {"material", "glass"},
                            {"velocity", {0, 0, 0.5}}});
  j["duration"] = 0.02;
  j["outputs"] = {{"interval", 0.01}, {"vtk", true}, {"wall_quad_size", 0.2}, {"contacts_csv", true}};
  const fs::path dir = fresh_dir("vtk");
  io::SceneRunOptions options;
  options.output_directory = dir.string();
  const io::SceneRunSummary s = io::run_scene(io::parse_scene(j), options);
  CHECK(s.snapshots == 3);  // t = 0, 0.01, 0.02
  const std::string vtp = slurp(dir / "particles_000002.vtp");
  CHECK(vtp.find("NumberOfPoints=\"3\"") != std::string::npos);
  CHECK(vtp.find("Name=\"radius\"") != std::string::npos);
  CHECK(vtp.find("Name=\"angular_velocity\"") != std::string::npos);
  CHECK(vtp.find("Name=\"force\"") != std::string::npos);
  CHECK(vtp.find("Name=\"material\"") != std::string::npos);
  CHECK(vtp.find("Name=\"id\"") != std::string::npos);
  const std::string pvd = slurp(dir / "particles.pvd");
  CHECK(count(pvd, "<DataSet ") == 3);
  CHECK(pvd.find("file=\"particles_000001.vtp\"") != std::string::npos);
  const std::string walls = slurp(dir / "walls_000000.vtp");
  CHECK(walls.find("NumberOfPoints=\"4\"") != std::string::npos);
  CHECK(walls.find("NumberOfPolys=\"1\"") != std::string::npos);
  const auto contacts = core::CsvTable::read((dir / "contacts.csv").string());
  CHECK(contacts.numeric_column("wall0_fz").size() == 3);
  fs::remove_all(dir);
}

TEST_CASE("scene: demcal simulate runs a scene file and reports bad ones by field") {
  const fs::path dir = fresh_dir("cli");
  auto r = run_cli("simulate " + std::string(DEMCAL_SOURCE_DIR) + "/data/scenes/drop.json --out " + dir.string());
  CHECK(r.code == 0);
  CHECK(r.output.find("particle-steps/s") != std::string::npos);
  CHECK(r.output.find("Rayleigh") != std::string::npos);
  CHECK(fs::exists(dir / "run.json"));
  CHECK(fs::exists(dir / "particles.pvd"));
  const json run = json::parse(slurp(dir / "run.json"));
  CHECK(run["scene_file_hash"].get<std::string>().starts_with("fnv1a64:"));
  CHECK(run["scene"]["name"] == "drop");

  json bad = drop_scene();
  bad["materials"][0]["poisson_ratio"] = 0.7;
  fs::create_directories(dir);
  const fs::path bad_file = dir / "bad.json";
  std::ofstream(bad_file) << bad.dump();
  r = run_cli("simulate " + bad_file.string() + " --quiet --out " + dir.string());
  CHECK(r.code == 2);
  CHECK(r.output.find("materials[0].poisson_ratio") != std::string::npos);
  r = run_cli("simulate " + (dir / "missing.json").string());
  CHECK(r.code == 2);
  r = run_cli("bench --size 2");
  CHECK(r.code == 2);
  CHECK(r.output.find("--size") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("scene: a rigid wall material ({name, rigid: true}) takes E* from the particle, is written back, and is for walls only") {
  json j = drop_scene();
  j["materials"][1] = {{"name", "steel"}, {"rigid", true}};
  const io::SceneConfig c = io::parse_scene(j);
  CHECK(c.materials[1].rigid());
  CHECK(io::to_json(c)["materials"][1] == json{{"name", "steel"}, {"rigid", true}});
  CHECK(io::to_json(io::parse_scene(io::to_json(c))) == io::to_json(c));
  const io::Scene built = io::build_scene(c);
  const auto& glass = c.materials[0];
  CHECK(dem::effective_youngs_modulus(glass, c.materials[1]) ==
        doctest::Approx(glass.youngs_modulus() / (1 - glass.poisson_ratio * glass.poisson_ratio)));
  json bad = j;
  bad["materials"][1]["density"] = 7800;
  CHECK(error_field(bad) == "materials[1].density");
  bad = j;
  bad["particles"][0]["material"] = "steel";
  CHECK(error_field(bad) == "particles[0].material");
}

TEST_CASE("scene: a start at a stated overlap is allowed per pair of bodies, and a sphere placed at its static overlap stays at rest") {
  // The glass sphere of the drop scene (R 5 mm) on the steel floor at the Hertz static overlap
  // δ_s = (m g / (4/3 E* √R))^(2/3): allowed, it stays put (placed just touching, it would first
  // sink to about 2δ_s); without the allowance the start is refused, as is an allowance below δ_s.
  json j = drop_scene();
  const io::SceneConfig plain = io::parse_scene(j);
  const double r = 0.005, m = 2500 * 4.0 / 3.0 * M_PI * r * r * r;
  const double estar = dem::effective_youngs_modulus(plain.materials[0], plain.materials[1]);
  const double delta = std::pow(m * 9.81 / (4.0 / 3.0 * estar * std::sqrt(r)), 2.0 / 3.0);
  j["particles"][0]["position"] = {0, 0, r - delta};
  j["duration"] = 0.05;
  CHECK(error_field(j) == "particles[0]");
  j["initial_overlaps"] = json::array({{{"between", {"walls[0]", "particles[0]"}}, {"up_to", 0.5 * delta}}});
  CHECK(error_field(j) == "particles[0]");
  j["initial_overlaps"][0]["up_to"] = 1.5 * delta;
  const io::SceneConfig c = io::parse_scene(j);
  CHECK(io::to_json(io::parse_scene(io::to_json(c))) == io::to_json(c));
  CHECK_FALSE(io::to_json(plain).contains("initial_overlaps"));  // other scenes' canonical form is unchanged
  const fs::path dir = fresh_dir("resting");
  io::SceneRunOptions options;
  options.output_directory = dir.string();
  io::run_scene(c, options);
  const auto table = core::CsvTable::read((dir / "energy.csv").string());
  double worst = 0, fastest = 0;
  for (std::size_t k = 0; k < table.rows(); ++k) {
    worst = std::max(worst, std::abs(table.number(k, "p0_z") - (r - delta)));
    fastest = std::max(fastest, std::abs(table.number(k, "p0_vz")));
  }
  MESSAGE(fmt::format("static overlap {:.4g} m: the centre stays within {:.3g} m of it, |vz| <= {:.3g} m/s", delta, worst, fastest));
  CHECK(worst < 0.01 * delta);
  CHECK(table.number(table.rows() - 1, "contacts") == 1.0);
  for (const auto& [bad, field] : std::vector<std::pair<json, std::string>>{
           {{{"between", {"walls[0]", "walls[0]"}}, {"up_to", 1e-6}}, "initial_overlaps[0].between"},
           {{{"between", {"particles[7]", "walls[0]"}}, {"up_to", 1e-6}}, "initial_overlaps[0].between[0]"},
           {{{"between", {"particle 0", "walls[0]"}}, {"up_to", 1e-6}}, "initial_overlaps[0].between[0]"},
           {{{"between", {"particles[0]", "walls[0]"}}, {"up_to", -1}}, "initial_overlaps[0].up_to"}}) {
    json b = j;
    b["initial_overlaps"][0] = bad;
    CHECK(error_field(b) == field);
  }
  fs::remove_all(dir);
}

TEST_CASE("scene: motion schedules drive a wall and a fixed sphere piecewise (approach, hold, separate), and gravity changes at a time") {
  json j = drop_scene();
  j["motions"] = json::array({{{"body", "walls[0]"},
                               {"segments", json::array({{{"until", 0.01}, {"velocity", {0, 0, 0.1}}},
                                                         {{"until", 0.02}},
                                                         {{"velocity", {0, 0, -0.1}}}})}},
                              {{"body", "particles[1]"},
                               {"segments", json::array({{{"until", 0.015}, {"velocity", {-0.2, 0, 0}}, {"angular_velocity", {0, 0, 3}}}})}}});
  j["gravity_changes"] = json::array({{{"at", 0.005}, {"gravity", {0, 0, 0}}}, {{"at", 0.025}, {"gravity", {0, 0, -1}}}});
  j["duration"] = 0.03;
  const io::SceneConfig c = io::parse_scene(j);
  CHECK(io::to_json(io::parse_scene(io::to_json(c))) == io::to_json(c));
  io::Scene scene = io::build_scene(c);
  dem::System& sys = scene.system;
  io::MotionSchedule motions(c);
  const double dt = sys.time_step();
  while (sys.time() < 0.03 - 0.5 * dt) {
    motions.apply(sys);
    sys.step();
    if (std::abs(sys.time() - 0.0125) < 0.5 * dt) CHECK(sys.wall(0).velocity.z() == 0.0);  // holding
  }
  const double t = sys.time();
  // Wall: up 1 mm, held, down from 0.02 s: z = 0.001 − 0.1 (t − 0.02), to within a step's travel.
  CHECK(std::abs(sys.wall(0).point.z() - (0.001 - 0.1 * (t - 0.02))) <= 0.2 * dt + 1e-12);
  // The fixed sphere moved 3 mm in −x and stopped when its only segment ended; its spin too.
  CHECK(std::abs(sys.position(1).x() - (0.1 - 0.2 * 0.015)) <= 0.2 * dt + 1e-12);
  CHECK(sys.velocity(1).norm() == 0.0);
  CHECK(sys.angular_velocity(1).norm() == 0.0);
  // The free sphere fell for 5 ms at 9.81, floated for 20 ms, then fell at 1 m/s² (it is 25 mm up: no contact).
  CHECK(sys.velocity(0).z() == doctest::Approx(-9.81 * 0.005 - 1.0 * (t - 0.025)).epsilon(0.01));
  // Bad schedules name the field.
  for (const auto& [edit, field] : std::vector<std::pair<std::function<void(json&)>, std::string>>{
           {[](json& b) { b["motions"][0]["body"] = "particles[0]"; }, "motions[0].body"},  // a free sphere
           {[](json& b) { b["motions"][1]["body"] = "walls[0]"; }, "motions[1].body"},      // driven twice
           {[](json& b) { b["motions"][0]["segments"][1]["until"] = 0.005; }, "motions[0].segments[1].until"},
           {[](json& b) { b["motions"][0]["segments"][0].erase("until"); }, "motions[0].segments[0].until"},
           {[](json& b) { b["motions"][0]["segments"] = json::array(); }, "motions[0].segments"},
           {[](json& b) { b["gravity_changes"][1]["at"] = 0.001; }, "gravity_changes[1].at"}}) {
    json b = j;
    edit(b);
    CHECK(error_field(b) == field);
  }
}

TEST_CASE("scene: a run whose cost exceeds the limit is refused before the first step, with the estimate") {
  json j = drop_scene();
  // 1 t of 0.1 mm glass spheres: ~1e11 particles.
  j["factories"] = json::array({{{"region_lo", {-0.05, -0.05, 0.05}}, {"region_hi", {0.05, 0.05, 0.1}}, {"radius_min", 1e-4},
                                 {"radius_max", 2e-4}, {"material", "glass"}, {"mass_rate", 1.0}, {"target_mass", 1000.0}}});
  const fs::path dir = fresh_dir("costly");
  io::SceneRunOptions options;
  options.output_directory = dir.string();
  const auto start = std::chrono::steady_clock::now();
  CHECK_THROWS_WITH_AS(io::run_scene(io::parse_scene(j), options), doctest::Contains("particle-steps, above the limit 1e+11"), core::InputError);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(30));  // refused, not run
  j["factories"][0]["target_mass"] = 1e-6;  // a few spheres: runs
  options.max_particle_steps = 1e9;
  CHECK_NOTHROW(io::run_scene(io::parse_scene(j), options));
  options.max_particle_steps = 10;
  CHECK_THROWS_AS(io::run_scene(io::parse_scene(j), options), core::InputError);
  fs::remove_all(dir);
}
