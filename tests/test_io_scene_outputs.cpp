// The scene runner's detailed outputs: tracked particles' and clumps' spin and total force in
// energy.csv, binary (appended raw) VTK against ASCII, and the per-contact contact_pairs.csv.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "demcal/core/csv.hpp"
#include "demcal/core/error.hpp"
#include "demcal/io/scene.hpp"
#include "demcal/io/scene_run.hpp"
#include "demcal/io/vtk_output.hpp"
#include "scene_fixture.hpp"
#include "support.hpp"
#include "vtk_reader.hpp"

using nlohmann::json;
using namespace demcal;
namespace fs = std::filesystem;

namespace {

using test_support::read_vtk_arrays;
using test_support::slurp;
using test_support::vtk_array;

const std::string scenes_dir = std::string(DEMCAL_SOURCE_DIR) + "/data/scenes";

fs::path fresh_dir(const std::string& name) { return test_support::fresh_dir("outputs_" + name); }

// Sphere 0 and clump 0 fall freely, spinning, from 0.5 m; sphere 1 and clump 1 start 0.1 mm above a
// floor and settle on it.
json tracking_scene() {
  return test_support::glass_and_steel_scene(R"({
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

namespace {

// Whether two files hold the same arrays, value for value and bit for bit.
void check_same_arrays(const std::string& ascii_file, const std::string& binary_file) {
  const auto ascii = read_vtk_arrays(slurp(ascii_file)), binary = read_vtk_arrays(slurp(binary_file));
  REQUIRE(ascii.size() == binary.size());
  for (std::size_t k = 0; k < ascii.size(); ++k) {
    CAPTURE(ascii[k].name);
    CHECK(ascii[k].name == binary[k].name);
    CHECK(ascii[k].type == binary[k].type);
    CHECK(ascii[k].components == binary[k].components);
    CHECK(ascii[k].bits.size() > 0);
    CHECK(ascii[k].bits == binary[k].bits);
  }
}

}  // namespace

TEST_CASE("scene outputs: binary VTK (appended raw) holds the same values as ASCII, bit for bit") {
  // Spheres dropped into the tray mesh over a floor wall, run until they touch, so that forces,
  // velocities and spins are non-trivial numbers.
  json j = tracking_scene();
  j["particles"].push_back({{"position", {0.003, 0.002, 0.0062}}, {"radius", 0.001}, {"material", "glass"},
                            {"velocity", {0.1, -0.2, -0.3}}, {"angular_velocity", {1, 2, 3}}});
  j["meshes"] = json::array({{{"stl", "tray.stl"}, {"scale", 0.001}, {"material", "steel"},
                              {"translate", {0, 0, 0.005}}, {"velocity", {0, 0, 0.01}}, {"angular_velocity", {0, 0, 0.5}}}});
  io::Scene scene = io::build_scene(io::parse_scene(j, scenes_dir));
  dem::System& sys = scene.system;
  sys.run(15000);  // 0.16 s: everything has landed
  REQUIRE(sys.contact_count() >= 3);
  REQUIRE(sys.mesh_force(0).norm() > 0.0);
  const fs::path dir = fresh_dir("vtk_formats");
  fs::create_directories(dir);
  const auto file = [&](const char* name) { return (dir / name).string(); };
  io::write_particles_vtp(file("p_ascii.vtp"), sys, io::VtkFormat::ascii);
  io::write_particles_vtp(file("p_binary.vtp"), sys, io::VtkFormat::binary);
  io::write_walls_vtp(file("w_ascii.vtp"), sys, 0.1, io::VtkFormat::ascii);
  io::write_walls_vtp(file("w_binary.vtp"), sys, 0.1, io::VtkFormat::binary);
  io::write_meshes_vtp(file("m_ascii.vtp"), sys, io::VtkFormat::ascii);
  io::write_meshes_vtp(file("m_binary.vtp"), sys, io::VtkFormat::binary);
  for (const char* kind : {"p", "w", "m"}) {
    CAPTURE(kind);
    const std::string ascii = file((std::string(kind) + "_ascii.vtp").c_str());
    const std::string binary = file((std::string(kind) + "_binary.vtp").c_str());
    CHECK(slurp(ascii).find("format=\"ascii\"") != std::string::npos);
    const std::string b = slurp(binary);
    CHECK(b.find("format=\"ascii\"") == std::string::npos);
    CHECK(b.find("header_type=\"UInt64\"") != std::string::npos);
    CHECK(b.find("<AppendedData encoding=\"raw\">") != std::string::npos);
    check_same_arrays(ascii, binary);
  }
  // And the binary values are the System's own.
  const auto arrays = read_vtk_arrays(slurp(file("p_binary.vtp")));
  const auto& position = vtk_array(arrays, "position");
  const auto& force = vtk_array(arrays, "force");
  const auto& id = vtk_array(arrays, "id");
  REQUIRE(position.bits.size() == 3 * sys.size());
  for (std::size_t i = 0; i < sys.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      CHECK(position.number(3 * i + c) == sys.position(i)[c]);
      CHECK(force.number(3 * i + c) == sys.force(i)[c]);
      CHECK(id.number(i) == static_cast<double>(i));
    }
  CHECK(vtk_array(read_vtk_arrays(slurp(file("m_binary.vtp"))), "mesh_force").number(2) == sys.mesh_force(0).z());
  fs::remove_all(dir);
}

TEST_CASE("scene outputs: outputs.vtk_format is binary by default, ascii on request, and checked") {
  json j = tracking_scene();
  j["duration"] = 0.01;
  j["outputs"] = {{"interval", 0.01}, {"vtk", true}, {"wall_quad_size", 0.1}};
  CHECK(io::parse_scene(j).outputs.vtk_format == io::VtkFormat::binary);
  const fs::path dir = fresh_dir("vtk_format");
  io::SceneRunOptions options;
  options.output_directory = (dir / "binary").string();
  io::run_scene(io::parse_scene(j), options);
  CHECK(slurp(dir / "binary" / "particles_000001.vtp").find("format=\"appended\"") != std::string::npos);
  CHECK(slurp(dir / "binary" / "walls_000001.vtp").find("format=\"appended\"") != std::string::npos);
  j["outputs"]["vtk_format"] = "ascii";
  const io::SceneConfig ascii = io::parse_scene(j);
  CHECK(ascii.outputs.vtk_format == io::VtkFormat::ascii);
  // The canonical scene keeps the format.
  CHECK(io::to_json(ascii)["outputs"]["vtk_format"] == "ascii");
  CHECK(io::to_json(io::parse_scene(io::to_json(ascii))) == io::to_json(ascii));
  options.output_directory = (dir / "ascii").string();
  io::run_scene(ascii, options);
  CHECK(slurp(dir / "ascii" / "particles_000001.vtp").find("format=\"appended\"") == std::string::npos);
  check_same_arrays((dir / "ascii" / "particles_000001.vtp").string(), (dir / "binary" / "particles_000001.vtp").string());
  for (const json& bad : {json("hex"), json(1), json(true)}) {
    j["outputs"]["vtk_format"] = bad;
    CAPTURE(bad);
    std::string field;
    try {
      io::parse_scene(j);
    } catch (const core::InputError& e) {
      field = e.field();
    }
    CHECK(field == "outputs.vtk_format");
  }
  fs::remove_all(dir);
}

namespace {

// Hertz's static overlap under a load F: F = 4/3·E*·√R*·δ^(3/2) [m].
double hertz_static_overlap(double load, double e_star, double r_eff) {
  return std::pow(3.0 * load / (4.0 * e_star * std::sqrt(r_eff)), 2.0 / 3.0);
}

// The tray scene of the VTK test after 15000 steps (0.16 s, everything landed): contacts between particles, with the floor wall
// and with the moving tray mesh; `jkr` makes the glass pairs cohesive (the general law's kernel).
io::Scene settled_tray_scene(bool jkr) {
  json j = tracking_scene();
  j["particles"].push_back({{"position", {0.003, 0.002, 0.0062}}, {"radius", 0.001}, {"material", "glass"},
                            {"velocity", {0.1, -0.2, -0.3}}, {"angular_velocity", {1, 2, 3}}});
  j["particles"].push_back({{"position", {0.003, 0.002, 0.0083}}, {"radius", 0.001}, {"material", "glass"},
                            {"velocity", {0, 0, -0.3}}});
  j["particles"].push_back({{"position", {0.05, 0, 0.0153}}, {"radius", 0.005}, {"material", "glass"}});
  j["meshes"] = json::array({{{"stl", "tray.stl"}, {"scale", 0.001}, {"material", "steel"},
                              {"translate", {0, 0, 0.005}}, {"velocity", {0, 0, 0.01}}}});
  if (jkr)
    for (auto& i : j["interactions"]) {
      i["normal"] = "jkr";
      i["surface_energy"] = 0.05;
    }
  io::Scene scene = io::build_scene(io::parse_scene(j, scenes_dir));
  scene.system.run(15000);
  return scene;
}

}  // namespace

TEST_CASE("scene outputs: for_each_contact lists every contact with the force the last step applied") {
  for (const bool jkr : {false, true}) {
    CAPTURE(jkr);
    io::Scene scene = settled_tray_scene(jkr);
    const dem::System& sys = scene.system;
    std::vector<dem::Vec3> sum(sys.size(), dem::Vec3::Zero());
    std::size_t listed = 0, walls = 0, meshes = 0, pairs = 0;
    double largest = 0.0;
    sys.for_each_contact([&](const dem::ContactRecord& c) {
      ++listed;
      const dem::Vec3 f = c.normal_force + c.tangential_force;
      sum[c.i] += f;
      if (c.with == dem::ContactRecord::With::particle) {
        sum[c.other] -= f;
        ++pairs;
      }
      walls += c.with == dem::ContactRecord::With::wall;
      meshes += c.with == dem::ContactRecord::With::mesh;
      largest = std::max(largest, f.norm());
      CHECK(c.normal.norm() == doctest::Approx(1.0));
      CHECK(std::abs(c.tangential_force.dot(c.normal)) <= 1e-12 * f.norm());
      CHECK(c.normal_force.cross(c.normal).norm() <= 1e-12 * f.norm());
      CHECK(c.contact_radius > 0.0);
      if (!jkr) CHECK(c.contact_radius == doctest::Approx(std::sqrt(c.overlap * sys.radius(c.i) *
                                                                    (c.with == dem::ContactRecord::With::particle
                                                                         ? sys.radius(c.other) / (sys.radius(c.i) + sys.radius(c.other))
                                                                         : 1.0))));
    });
    CHECK(listed == sys.contact_count());
    CHECK(pairs >= 1);   // the stack (and the small spheres, if they still touch)
    CHECK(walls >= 3);   // the stack's bottom sphere and the resting clump's two members
    CHECK(meshes >= 1);  // the small sphere on the tray
    // Every particle's contact force is the sum of its listed contacts' (the clump members', free
    // spheres' and fixed ones' alike).
    for (std::size_t i = 0; i < sys.size(); ++i) {
      CAPTURE(i);
      CHECK((sum[i] - sys.force(i)).norm() <= 1e-12 * largest);
    }
    // Listing changes nothing: a twin system stepped on stays bit-identical.
    io::Scene twin = settled_tray_scene(jkr);
    scene.system.run(200);
    twin.system.run(200);
    for (std::size_t i = 0; i < sys.size(); ++i) CHECK(twin.system.position(i) == scene.system.position(i));
  }
}

TEST_CASE("scene outputs: contact_pairs.csv gives a resting stack's Hertz overlaps, forces and contact radii") {
  json j = tracking_scene();
  j["particles"].push_back({{"position", {0.05, 0, 0.0153}}, {"radius", 0.005}, {"material", "glass"}});  // on sphere 1
  j["outputs"] = {{"interval", 0.05}, {"contact_pairs_csv", true}};
  const io::SceneConfig config = io::parse_scene(j);
  CHECK(io::to_json(config)["outputs"]["contact_pairs_csv"] == true);
  CHECK(io::to_json(io::parse_scene(io::to_json(config))) == io::to_json(config));
  const io::Scene built = io::build_scene(config);
  const double g = 9.81, m = built.system.mass(1), r = 0.005;
  const double e_glass_steel = built.system.interactions().pair(0, 1).e_star;
  const double e_glass = built.system.interactions().pair(0, 0).e_star;
  const fs::path dir = fresh_dir("contact_pairs");
  io::SceneRunOptions options;
  options.output_directory = dir.string();
  io::run_scene(config, options);
  const auto table = core::CsvTable::read((dir / "contact_pairs.csv").string());
  const double t_end = table.number(table.rows() - 1, "time");
  CHECK(t_end == doctest::Approx(0.15).epsilon(1e-3));
  int found = 0;
  double clump_load = 0.0;
  for (std::size_t row = 0; row < table.rows(); ++row) {
    if (table.number(row, "time") != t_end) continue;
    const std::string particle = table.cell(row, "particle"), other = table.cell(row, "other");
    CAPTURE(particle);
    CAPTURE(other);
    const double fn = table.number(row, "fn_z"), overlap = table.number(row, "overlap");
    const double a = table.number(row, "contact_radius");
    CHECK(std::abs(table.number(row, "ft_x")) < 1e-6 * m * g);
    if (particle == "1" && other == "wall:0") {  // the floor carries both spheres
      const double delta = hertz_static_overlap(2 * m * g, e_glass_steel, r);
      CHECK(fn == doctest::Approx(2 * m * g).epsilon(1e-4));
      CHECK(overlap == doctest::Approx(delta).epsilon(1e-4));
      CHECK(a == doctest::Approx(std::sqrt(r * delta)).epsilon(1e-4));
      ++found;
    } else if (particle == "1" && other == "2") {  // sphere 1 carries sphere 2 (explicit particles come first)
      const double delta = hertz_static_overlap(m * g, e_glass, r / 2);
      CHECK(fn == doctest::Approx(-m * g).epsilon(1e-4));  // on the lower sphere, pushed down
      CHECK(overlap == doctest::Approx(delta).epsilon(1e-4));
      CHECK(a == doctest::Approx(std::sqrt(r / 2 * delta)).epsilon(1e-4));
      ++found;
    } else {
      CHECK(other.substr(0, 5) == "wall:");  // the resting clump's members, and nothing else
      clump_load += fn;
    }
  }
  CHECK(found == 2);
  CHECK(clump_load == doctest::Approx(built.system.body_mass(1) * g).epsilon(1e-4));
  // Before the first step no contact was evaluated: the t = 0 row has none.
  CHECK(table.number(0, "time") > 0.0);
  fs::remove_all(dir);
}
