// Scene files with clump templates, clumps and STL triangle meshes: building, resting on a mesh,
// field-named errors, and the mesh / body VTK and CSV outputs.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <unistd.h>

#include "demcal/core/csv.hpp"
#include "demcal/core/error.hpp"
#include "demcal/dem/clump.hpp"
#include "demcal/dem/time_step.hpp"
#include "demcal/dem/triangle_mesh.hpp"
#include "demcal/io/scene.hpp"
#include "demcal/io/scene_run.hpp"
#include "support.hpp"
#include "vtk_reader.hpp"

using nlohmann::json;
using namespace demcal;
namespace fs = std::filesystem;

namespace {

const std::string scenes_dir = std::string(DEMCAL_SOURCE_DIR) + "/data/scenes";

// A seed clump 5 mm above a steel plane, plus a two-sphere "dumbbell" template written along y.
json clump_scene() {
  return json::parse(R"({
    "schema": "demcal.scene/1",
    "materials": [
      {"name": "seed", "shear_modulus": 5e6, "poisson_ratio": 0.3, "density": 1000},
      {"name": "steel", "shear_modulus": 7e10, "poisson_ratio": 0.3, "density": 7800}
    ],
    "interactions": [
      {"pair": ["seed", "seed"], "restitution": 0.4, "static_friction": 0.5},
      {"pair": ["seed", "steel"], "restitution": 0.4, "static_friction": 0.4},
      {"pair": ["steel", "steel"], "restitution": 0.5, "static_friction": 0.3}
    ],
    "particles": [{"position": [0.02, 0, 0.01], "radius": 0.001, "material": "seed"}],
    "templates": [
      {"name": "clover", "builtin": "red_clover_seed"},
      {"name": "dumbbell", "spheres": [{"center": [0, 0.002, 0], "radius": 0.001},
                                       {"center": [0, -0.002, 0], "radius": 0.001}]}
    ],
    "clumps": [
      {"template": "clover", "material": "seed", "position": [0, 0, 0.005]},
      {"template": "dumbbell", "material": "steel", "position": [0, 0.01, 0.005]},
      {"template": "dumbbell", "material": "seed", "position": [0, -0.01, 0.005], "axis_angle_deg": [0, 0, 1, 90]}
    ],
    "walls": [{"point": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}],
    "time_step": {"rayleigh_fraction": 0.2},
    "duration": 0.01
  })");
}

// The field named by the InputError that parsing and building `j` throw, or "" if none is thrown.
std::string error_field(const json& j) {
  try {
    io::build_scene(io::parse_scene(j, scenes_dir));
  } catch (const core::InputError& e) {
    return e.field();
  }
  return "";
}

using test_support::count;
using test_support::slurp;
// Scene-body tests keep their own directory prefix so both suites can run at once.
fs::path fresh_dir(const std::string& name) { return test_support::fresh_dir("bodies_" + name); }

// The first point of a .vtp's <Points> array (ASCII or binary).
Eigen::Vector3d first_point(const std::string& vtp) {
  const auto arrays = test_support::read_vtk_arrays(vtp);  // kept: vtk_array returns a reference into it
  const auto& points = test_support::vtk_array(arrays, "position");
  REQUIRE(points.bits.size() >= 3);
  return {points.number(0), points.number(1), points.number(2)};
}

}  // namespace

TEST_CASE("scene bodies: a clump builds a body of its template's members with its material's mass") {
  const io::SceneConfig c = io::parse_scene(clump_scene());
  REQUIRE(c.templates.size() == 2);
  REQUIRE(c.clumps.size() == 3);
  CHECK(c.clumps[1].template_index == 1);
  CHECK(c.clumps[1].material == 1);
  const io::Scene s = io::build_scene(c);
  const dem::System& sys = s.system;
  REQUIRE(sys.body_count() == 3);
  const dem::ClumpTemplate clover = dem::red_clover_seed_template();
  // Explicit particles come first, then the clumps' members in order.
  CHECK(sys.body_of(0) == -1);
  CHECK(sys.body_first_member(0) == 1);
  CHECK(sys.body_member_count(0) == clover.spheres.size());
  CHECK(sys.body_member_count(1) == 2);
  CHECK(sys.size() == 1 + clover.spheres.size() + 4);
  CHECK(sys.body_of(sys.body_first_member(2) + 1) == 2);
  // The builtin template's density (1279 kg/m³) is replaced by the material's (1000).
  CHECK(sys.body_mass(0) == doctest::Approx(clover.properties.mass * 1000.0 / clover.density).epsilon(1e-9));
  CHECK(sys.body_mass(0) < 0.9 * clover.properties.mass);
  // Two separate 1 mm spheres: 2·ρ·4/3·π·r³, steel for clump 1 and seed for clump 2.
  const double ball = 4.0 / 3.0 * std::numbers::pi * 1e-9;
  CHECK(sys.body_mass(1) == doctest::Approx(2 * 7800.0 * ball).epsilon(5e-3));
  CHECK(sys.body_mass(2) == doctest::Approx(2 * 1000.0 * ball).epsilon(5e-3));
  CHECK(sys.body_position(1).y() == doctest::Approx(0.01));
  // Orientation turns the frame the spheres are written in: the dumbbell lies along y unturned and
  // along x after 90° about z (the template's principal frame would put it along x in both).
  // (Member to member: the gridded centre of mass is off by ~1e-7 m, the geometry is not.)
  const auto axis = [&](std::size_t b) {
    const std::size_t m = sys.body_first_member(b);
    return Eigen::Vector3d(sys.position(m + 1) - sys.position(m));
  };
  CHECK(axis(1).y() == doctest::Approx(-0.004).epsilon(1e-9));
  CHECK(std::abs(axis(1).x()) < 1e-12);
  CHECK(axis(2).x() == doctest::Approx(0.004).epsilon(1e-9));  // y → x under +90° about z
  CHECK(std::abs(axis(2).y()) < 1e-12);
  CHECK((sys.position(sys.body_first_member(1)) - sys.body_position(1)).norm() == doctest::Approx(0.002).epsilon(1e-4));
  // The seed's members bound the time step (its 0.28 mm tip spheres are the smallest).
  CHECK(s.rayleigh_time == doctest::Approx(sys.rayleigh_time()));
  CHECK(s.rayleigh_time < dem::rayleigh_time(0.001, c.materials[0]));

  // The canonical JSON holds the clumps and templates and parses back to itself.
  const json canonical = io::to_json(c);
  CHECK(canonical["clumps"][2]["orientation"][0].get<double>() == doctest::Approx(std::sqrt(0.5)));
  CHECK(io::to_json(io::parse_scene(canonical)) == canonical);
  json other = clump_scene();
  other["clumps"][0]["position"][2] = 0.006;
  CHECK(io::scene_hash(io::parse_scene(other)) != io::scene_hash(c));
}

TEST_CASE("scene bodies: the seed_drop example comes to rest on the tray mesh") {
  io::SceneConfig c = io::read_scene(scenes_dir + "/seed_drop.json");
  REQUIRE(c.meshes.size() == 1);
  REQUIRE(c.clumps.size() == 1);
  c.duration = 0.25;  // at rest from ≈ 0.2 s on; keeps the test short
  c.outputs.vtk = false;
  c.outputs.interval = 0.01;
  const fs::path dir = fresh_dir("rest");
  io::SceneRunOptions options;
  options.output_directory = dir.string();
  io::run_scene(c, options);
  const auto energy = core::CsvTable::read((dir / "energy.csv").string());
  const std::size_t last = energy.rows() - 1;
  CHECK(energy.number(0, "c0_z") == doctest::Approx(0.008));
  // Flat on the floor: the centre of mass sits the seed's half thickness (the 0.55 mm central
  // sphere) above it, less a Hertz overlap well below 1 µm; and it has stopped.
  CHECK(energy.number(last, "c0_z") == doctest::Approx(0.55e-3).epsilon(5e-3));
  CHECK(std::abs(energy.number(last, "c0_vz")) < 1e-5);
  CHECK(std::abs(energy.number(last, "c0_wx")) < 1e-3);
  CHECK(energy.number(last, "kinetic") < 1e-12);
  // Its weight rests on the mesh: the force on the mesh is −m·g.
  const io::Scene built = io::build_scene(c);
  const double weight = built.system.body_mass(0) * 9.81;
  const auto contacts = core::CsvTable::read((dir / "contacts.csv").string());
  CHECK(contacts.number(contacts.rows() - 1, "mesh0_fz") == doctest::Approx(-weight).epsilon(1e-3));
  CHECK(std::abs(contacts.number(contacts.rows() - 1, "mesh0_fx")) < 1e-3 * weight);
  // run.json records the STL file's hash next to the scene's.
  const json run = json::parse(slurp(dir / "run.json"));
  REQUIRE(run["mesh_files"].size() == 1);
  CHECK(run["mesh_files"][0]["hash"].get<std::string>().starts_with("fnv1a64:"));
  CHECK(run["clumps"] == 1);
  // ... and the clump's mass, principal moments and axes: the mass of the built body; moments near
  // those of the 2.0 x 1.5 x 1.1 mm ellipsoid of that mass, I_x = m(b² + c²)/5 (the clump is
  // rounder at the ends); axes the template's principal axes turned by the scene's 30° about (1, 1, 0).
  const json& body = run["clump_bodies"][0];
  const double m = built.system.body_mass(0);
  CHECK(body["mass_kg"].get<double>() == doctest::Approx(m));
  const double a = 1.0e-3, b = 0.75e-3, cc = 0.55e-3;
  const std::array<double, 3> ellipsoid{m * (a * a + b * b) / 5, m * (a * a + cc * cc) / 5, m * (b * b + cc * cc) / 5};
  std::array<double, 3> moments{};
  for (int k = 0; k < 3; ++k) moments[k] = body["principal_moments_kg_m2"][k].get<double>();
  std::array<double, 3> sorted = moments;
  std::sort(sorted.begin(), sorted.end());
  std::array<double, 3> expected{ellipsoid[2], ellipsoid[1], ellipsoid[0]};
  for (int k = 0; k < 3; ++k) CHECK(sorted[k] == doctest::Approx(expected[k]).epsilon(0.2));
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(30.0 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis(body["principal_axes_world"][k][0].get<double>(), body["principal_axes_world"][k][1].get<double>(),
                               body["principal_axes_world"][k][2].get<double>());
    CHECK(axis.norm() == doctest::Approx(1));
    CHECK(std::abs(axis.dot(turn.col(k))) == doctest::Approx(1).epsilon(1e-9));
  }
  fs::remove_all(dir);
}

TEST_CASE("scene bodies: bad templates, clumps and meshes are InputErrors naming the field") {
  CHECK(error_field(clump_scene()) == "");
  json j = clump_scene();
  j["clumps"][1]["template"] = "peanut";
  CHECK(error_field(j) == "clumps[1].template");
  j = clump_scene();
  j["clumps"][0]["orientation"] = {0, 0, 0, 0};
  CHECK(error_field(j) == "clumps[0].orientation");
  j["clumps"][0]["orientation"] = {1, 0, 0};
  CHECK(error_field(j) == "clumps[0].orientation");
  j = clump_scene();
  j["clumps"][2]["axis_angle_deg"] = {0, 0, 0, 30};
  CHECK(error_field(j) == "clumps[2].axis_angle_deg");
  j["clumps"][2]["orientation"] = {1, 0, 0, 0};
  CHECK(error_field(j) == "clumps[2].axis_angle_deg");  // both given
  j = clump_scene();
  j["clumps"][0]["spin"] = 1;
  CHECK(error_field(j) == "clumps[0].spin");
  j = clump_scene();
  j["clumps"][0]["material"] = "wood";
  CHECK(error_field(j) == "clumps[0].material");
  j = clump_scene();
  j["templates"][0]["builtin"] = "white_clover";
  CHECK(error_field(j) == "templates[0].builtin");
  j = clump_scene();
  j["templates"][0]["spheres"] = j["templates"][1]["spheres"];
  CHECK(error_field(j) == "templates[0]");  // both builtin and spheres
  j = clump_scene();
  j["templates"][1]["spheres"][1]["radius"] = 0;
  CHECK(error_field(j) == "templates[1].spheres[1].radius");
  j = clump_scene();
  j["templates"][1]["name"] = "clover";
  CHECK(error_field(j) == "templates[1].name");  // defined twice
  j = clump_scene();
  j["clumps"][0]["position"] = {0, 0, 0.0003};  // through the floor
  CHECK(error_field(j) == "clumps[0]");
  j = clump_scene();
  j["clumps"][1]["position"] = {0, 0.001, 0.005};  // into the seed
  CHECK(error_field(j) == "clumps[1]");

  // Clumps and periodic axes combine (a clump is wrapped whole).
  j = clump_scene();
  j["periodic"] = json::array({{{"axis", "x"}, {"lo", -0.05}, {"hi", 0.05}}});
  CHECK(error_field(j) == "");

  j = clump_scene();
  j["meshes"] = json::array({{{"stl", "no_such_file.stl"}, {"material", "steel"}}});
  CHECK(error_field(j) == "meshes[0].stl");
  j["meshes"][0]["stl"] = "tray.stl";  // relative to the scene directory
  j["meshes"][0]["scale"] = 0.001;
  j["meshes"][0]["translate"] = {0, 0, -0.001};
  CHECK(error_field(j) == "");
  j["meshes"][0]["scale"] = 0;
  CHECK(error_field(j) == "meshes[0].scale");
  j["meshes"][0]["scale"] = 0.001;
  j["meshes"][0]["material"] = "glass";
  CHECK(error_field(j) == "meshes[0].material");
  j["meshes"][0]["material"] = "steel";
  j["meshes"][0]["rotation"] = 1;
  CHECK(error_field(j) == "meshes[0].rotation");
  j["meshes"][0].erase("rotation");
  j["meshes"][0]["scale"] = 0.0001;  // a 3 mm tray under the seed only
  j["meshes"][0]["translate"] = {0, 0, 0.0046};  // its floor cuts the seed
  CHECK(error_field(j) == "clumps[0]");

  // A file that is not an STL is named by the mesh field too.
  const fs::path dir = fresh_dir("badstl");
  fs::create_directories(dir);
  std::ofstream(dir / "junk.stl") << "solid x\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0\n";
  j = clump_scene();
  j["meshes"] = json::array({{{"stl", (dir / "junk.stl").string()}, {"material", "steel"}}});
  CHECK(error_field(j) == "meshes[0].stl");
  fs::remove_all(dir);

  j = clump_scene();
  j["outputs"] = {{"interval", 0.01}, {"energy_csv", true}, {"tracked_clumps", {3}}};
  CHECK(error_field(j) == "outputs.tracked_clumps[0]");
  j["outputs"]["tracked_clumps"] = {2};
  CHECK(error_field(j) == "");
  j["outputs"]["energy_csv"] = false;
  CHECK(error_field(j) == "outputs.tracked_clumps");
}

TEST_CASE("scene bodies: meshes are written as .vtp triangles that move, listed in meshes.pvd") {
  // A moving tray written with write_stl_ascii from the example's, far below the seed.
  const fs::path dir = fresh_dir("vtp");
  fs::create_directories(dir);
  const dem::TriangleMesh tray = dem::TriangleMesh::read_stl(scenes_dir + "/tray.stl", 0.001);
  REQUIRE(tray.triangle_count() == 10);
  tray.write_stl_ascii((dir / "tray_m.stl").string());
  json j = clump_scene();
  j["meshes"] = json::array({{{"stl", "tray_m.stl"}, {"material", "steel"}, {"translate", {0, 0, -0.01}},
                              {"velocity", {0, 0, 0.5}}}});
  j["outputs"] = {{"interval", 0.005}, {"vtk", true}, {"contacts_csv", true}};
  const io::SceneConfig c = io::parse_scene(j, dir.string());
  // The round trip keeps the mesh (the pivot is left to the builder when not given).
  CHECK(io::to_json(io::parse_scene(io::to_json(c), dir.string())) == io::to_json(c));
  CHECK(!io::to_json(c)["meshes"][0].contains("pivot"));
  io::SceneRunOptions options;
  options.output_directory = (dir / "out").string();
  const io::SceneRunSummary s = io::run_scene(c, options);
  REQUIRE(s.snapshots == 3);  // t = 0, 0.005, 0.01
  const std::string first = slurp(dir / "out" / "meshes_000000.vtp");
  const std::string last = slurp(dir / "out" / "meshes_000002.vtp");
  CHECK(first.find(fmt::format("NumberOfPolys=\"{}\"", tray.triangle_count())) != std::string::npos);
  CHECK(first.find(fmt::format("NumberOfPoints=\"{}\"", tray.vertex_count())) != std::string::npos);
  CHECK(first.find("Name=\"mesh_force\"") != std::string::npos);
  // Translated once on load, then carried at 0.5 m/s for 0.01 s.
  CHECK(first_point(first).z() == doctest::Approx(tray.vertices()[0].z() - 0.01));
  CHECK(first_point(last).z() == doctest::Approx(tray.vertices()[0].z() - 0.01 + 0.005).epsilon(1e-3));
  const std::string pvd = slurp(dir / "out" / "meshes.pvd");
  CHECK(count(pvd, "<DataSet ") == 3);
  CHECK(pvd.find("file=\"meshes_000002.vtp\"") != std::string::npos);
  // Particles carry their body index.
  const std::string particles = slurp(dir / "out" / "particles_000000.vtp");
  CHECK(particles.find("Name=\"body\"") != std::string::npos);
  const auto contacts = core::CsvTable::read((dir / "out" / "contacts.csv").string());
  CHECK(contacts.numeric_column("mesh0_fz").size() == 3);
  fs::remove_all(dir);
}
