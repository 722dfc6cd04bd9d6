// Scene parsing: parse_scene reads the JSON section by section into a SceneConfig; read_scene reads a file.
#include <array>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <numbers>
#include <sstream>

#include "demcal/core/error.hpp"
#include "demcal/core/input_file.hpp"
#include "demcal/io/scene.hpp"
#include "scene_internal.hpp"

namespace demcal::io {

using core::InputError;
using dem::Vec3;
using nlohmann::json;
using namespace detail;

namespace {

// A factory without a seed of its own: one stream per factory from the scene seed (splitmix64).
std::uint64_t derived_seed(std::uint64_t root, std::size_t index) {
  std::uint64_t z = root + 0x9e3779b97f4a7c15ull * (index + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Appends one T per entry of the array `entries` (the section `section`) to out: each entry must be
// an object with only `allowed` keys, and read(entry, "section[k]", k) makes its T. Each entry is
// appended before the next is read, so a reader may look at the entries before it.
template <class T, class Read>
void read_entries(const json& entries, const char* section, std::initializer_list<const char*> allowed,
                  std::vector<T>& out, Read read) {
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const std::string f = fmt::format("{}[{}]", section, k);
    const json& e = entries[k];
    require_object(e, f, allowed);
    out.push_back(read(e, f, k));
  }
}

// A model keyword read with `parse`; its InputError is raised again under the entry's field.
template <class Parse>
auto keyword_at(const std::string& field, const std::string& keyword, Parse parse) {
  try {
    return parse(keyword);
  } catch (const InputError& err) {
    throw InputError(field, err.what() + err.field().size() + 2);
  }
}

void read_materials(const json& j, SceneConfig& s) {
  const json& materials = member(j, "materials", "");
  if (!materials.is_array() || materials.empty())
    throw InputError("materials", "must be a non-empty array of {name, shear_modulus, poisson_ratio, density} or {name, rigid: true}");
  read_entries(materials, "materials", {"name", "shear_modulus", "poisson_ratio", "density", "rigid"}, s.materials,
               [](const json& m, const std::string& f, std::size_t) {
                 if (boolean(m, "rigid", f, false)) {
                   for (const char* key : {"shear_modulus", "poisson_ratio", "density"})
                     if (m.contains(key)) throw InputError(path(f, key), "a rigid material has no elastic constants or density: drop the key");
                   return dem::Material::rigid_wall(text(m, "name", f));
                 }
                 dem::Material mat;
                 mat.name = text(m, "name", f);
                 mat.shear_modulus = number(m, "shear_modulus", f);
                 mat.poisson_ratio = number(m, "poisson_ratio", f);
                 mat.density = number(m, "density", f);
                 return mat;
               });
}

void read_interactions(const json& j, SceneConfig& s) {
  const json& interactions = member(j, "interactions", "");
  if (!interactions.is_array()) throw InputError("interactions", "must be an array");
  read_entries(interactions, "interactions",
               {"pair", "restitution", "static_friction", "rolling_friction", "surface_energy", "normal", "rolling",
                "jkr_hysteretic", "rolling_damping_ratio"},
               s.interactions, [&](const json& e, const std::string& f, std::size_t) {
                 const json& pair = member(e, "pair", f);
                 if (!pair.is_array() || pair.size() != 2)
                   throw InputError(f + ".pair", "must be an array of two material names");
                 SceneInteraction in;
                 in.material_a = s.materials[material_index(s.materials, pair[0], f + ".pair[0]")].name;
                 in.material_b = s.materials[material_index(s.materials, pair[1], f + ".pair[1]")].name;
                 dem::PairParams& p = in.params;
                 p.restitution = number(e, "restitution", f);
                 p.static_friction = number(e, "static_friction", f);
                 p.rolling_friction = optional_number(e, "rolling_friction", f).value_or(0.0);
                 p.surface_energy = optional_number(e, "surface_energy", f).value_or(0.0);
                 p.normal = keyword_at(f + ".normal", optional_text(e, "normal", f, "hertz"),
                                       [](const std::string& k) { return dem::normal_model_from_keyword(k); });
                 p.rolling = keyword_at(f + ".rolling", optional_text(e, "rolling", f, "none"),
                                        [](const std::string& k) { return dem::rolling_model_from_keyword(k); });
                 p.jkr_hysteretic = boolean(e, "jkr_hysteretic", f, false);
                 p.rolling_damping_ratio = optional_number(e, "rolling_damping_ratio", f).value_or(p.rolling_damping_ratio);
                 return in;
               });
}

void read_particles(const json& j, SceneConfig& s) {
  read_entries(optional_array(j, "particles", ""), "particles",
               {"position", "velocity", "angular_velocity", "radius", "material", "fixed", "rotation_locked"}, s.particles,
               [&](const json& e, const std::string& f, std::size_t) {
                 dem::SphereSpec sp;
                 sp.position = vector3(e, "position", f);
                 sp.velocity = optional_vector3(e, "velocity", f, Vec3::Zero());
                 sp.angular_velocity = optional_vector3(e, "angular_velocity", f, Vec3::Zero());
                 sp.radius = number(e, "radius", f);
                 sp.material = material_index(s.materials, member(e, "material", f), f + ".material");
                 sp.fixed = boolean(e, "fixed", f, false);
                 sp.rotation_locked = boolean(e, "rotation_locked", f, false);
                 return sp;
               });
}

void read_templates(const json& j, SceneConfig& s) {
  read_entries(optional_array(j, "templates", ""), "templates", {"name", "spheres", "builtin"}, s.templates,
               [&](const json& e, const std::string& f, std::size_t) {
                 SceneTemplate t;
                 t.name = text(e, "name", f);
                 // Checked here already (validate does too): clumps below look templates up by name.
                 for (const auto& other : s.templates)
                   if (other.name == t.name) throw InputError(f + ".name", fmt::format("'{}' is defined twice", t.name));
                 if (e.contains("spheres") == e.contains("builtin"))
                   throw InputError(f, "give exactly one of \"spheres\": [{center, radius}, ...] or \"builtin\": \"red_clover_seed\"");
                 t.builtin = optional_text(e, "builtin", f, "");
                 read_entries(optional_array(e, "spheres", f), (f + ".spheres").c_str(), {"center", "radius"}, t.spheres,
                              [](const json& sphere, const std::string& fm, std::size_t) {
                                return dem::ClumpSphere{vector3(sphere, "center", fm), number(sphere, "radius", fm)};
                              });
                 return t;
               });
}

// A clump's orientation, written as a quaternion or as an axis and an angle (at most one of them).
Eigen::Quaterniond clump_orientation(const json& e, const std::string& f) {
  if (e.contains("orientation") && e.contains("axis_angle_deg"))
    throw InputError(f + ".axis_angle_deg", "give at most one of orientation and axis_angle_deg");
  if (e.contains("orientation")) {
    const auto w = numbers<4>(e.at("orientation"), f + ".orientation", "a quaternion [w, x, y, z]");
    return Eigen::Quaterniond(w[0], w[1], w[2], w[3]);
  }
  if (e.contains("axis_angle_deg")) {
    const std::string fa = f + ".axis_angle_deg";
    const auto w = numbers<4>(e.at("axis_angle_deg"), fa, "[axis x, axis y, axis z, angle in degrees]");
    const Vec3 axis(w[0], w[1], w[2]);
    if (axis.norm() < 1e-12) throw InputError(fa, "the axis must be a non-zero vector");
    return Eigen::Quaterniond(Eigen::AngleAxisd(w[3] * std::numbers::pi / 180.0, axis.normalized()));
  }
  return SceneClump{}.orientation;
}

void read_clumps(const json& j, SceneConfig& s) {
  read_entries(optional_array(j, "clumps", ""), "clumps",
               {"template", "material", "position", "orientation", "axis_angle_deg", "velocity", "angular_velocity",
                "rotation_locked"},
               s.clumps, [&](const json& e, const std::string& f, std::size_t) {
                 SceneClump c;
                 const std::string name = text(e, "template", f);
                 std::vector<std::string> names;
                 c.template_index = s.templates.size();
                 for (std::size_t k = 0; k < s.templates.size(); ++k) {
                   if (s.templates[k].name == name) c.template_index = k;
                   names.push_back(s.templates[k].name);
                 }
                 if (c.template_index == s.templates.size())
                   throw InputError(f + ".template", fmt::format("unknown template '{}'; defined templates: {}", name,
                                                                 names.empty() ? std::string("none") : join(names)));
                 c.material = material_index(s.materials, member(e, "material", f), f + ".material");
                 c.position = vector3(e, "position", f);
                 c.orientation = clump_orientation(e, f);
                 c.velocity = optional_vector3(e, "velocity", f, Vec3::Zero());
                 c.angular_velocity = optional_vector3(e, "angular_velocity", f, Vec3::Zero());
                 c.rotation_locked = boolean(e, "rotation_locked", f, false);
                 return c;
               });
}

// An optional whole number of a JSON object (fallback when absent).
long long optional_integer(const json& e, const char* key, const std::string& f, long long fallback) {
  if (!e.contains(key)) return fallback;
  const json& v = e.at(key);
  if (!v.is_number_integer()) throw InputError(path(f, key), fmt::format("must be an integer, not {}", v.dump()));
  return v.get<long long>();
}

void read_factories(const json& j, SceneConfig& s) {
  read_entries(optional_array(j, "factories", ""), "factories",
               {"region_lo", "region_hi", "radius_min", "radius_max", "material", "mass_rate", "target_mass", "velocity",
                "seed", "update_steps", "attempts_per_particle"},
               s.factories, [&](const json& e, const std::string& f, std::size_t k) {
                 SceneFactory sf;
                 dem::FactoryConfig& c = sf.config;
                 c.region_lo = vector3(e, "region_lo", f);
                 c.region_hi = vector3(e, "region_hi", f);
                 c.radius_min = number(e, "radius_min", f);
                 c.radius_max = number(e, "radius_max", f);
                 c.material = material_index(s.materials, member(e, "material", f), f + ".material");
                 c.mass_rate = number(e, "mass_rate", f);
                 c.target_mass = number(e, "target_mass", f);
                 c.velocity = optional_vector3(e, "velocity", f, Vec3::Zero());
                 c.seed = e.contains("seed") ? unsigned_integer(e.at("seed"), f + ".seed") : derived_seed(s.seed, k);
                 const long long update = optional_integer(e, "update_steps", f, 50);
                 core::require_in_range(f + ".update_steps", update, 1LL, 1000000000LL);
                 sf.update_steps = static_cast<long>(update);
                 const long long attempts = optional_integer(e, "attempts_per_particle", f, c.attempts_per_particle);
                 core::require_in_range(f + ".attempts_per_particle", attempts, 1LL, 1000000LL);
                 c.attempts_per_particle = static_cast<int>(attempts);
                 return sf;
               });
}

void read_walls_and_meshes(const json& j, SceneConfig& s) {
  read_entries(optional_array(j, "walls", ""), "walls",
               {"point", "normal", "material", "velocity", "angular_velocity", "pivot", "radius"}, s.walls,
               [&](const json& e, const std::string& f, std::size_t) {
                 dem::PlaneWall w;
                 w.point = vector3(e, "point", f);
                 w.normal = vector3(e, "normal", f);
                 w.material = material_index(s.materials, member(e, "material", f), f + ".material");
                 w.velocity = optional_vector3(e, "velocity", f, Vec3::Zero());
                 w.angular_velocity = optional_vector3(e, "angular_velocity", f, Vec3::Zero());
                 w.pivot = optional_vector3(e, "pivot", f, w.point);
                 w.radius = optional_number(e, "radius", f).value_or(0.0);
                 return w;
               });
  read_entries(optional_array(j, "meshes", ""), "meshes",
               {"stl", "scale", "material", "translate", "velocity", "angular_velocity", "pivot"}, s.meshes,
               [&](const json& e, const std::string& f, std::size_t) {
                 SceneMesh m;
                 m.stl = text(e, "stl", f);
                 m.scale = optional_number(e, "scale", f).value_or(1.0);
                 m.material = material_index(s.materials, member(e, "material", f), f + ".material");
                 m.translate = optional_vector3(e, "translate", f, Vec3::Zero());
                 m.velocity = optional_vector3(e, "velocity", f, Vec3::Zero());
                 m.angular_velocity = optional_vector3(e, "angular_velocity", f, Vec3::Zero());
                 if (e.contains("pivot")) m.pivot = vector3(e, "pivot", f);
                 return m;
               });
}

void read_periodic(const json& j, SceneConfig& s) {
  read_entries(optional_array(j, "periodic", ""), "periodic", {"axis", "lo", "hi"}, s.periodic,
               [](const json& e, const std::string& f, std::size_t) {
                 const std::string axis = text(e, "axis", f);
                 ScenePeriodic p;
                 p.axis = axis == "x" ? 0 : axis == "y" ? 1 : axis == "z" ? 2 : -1;
                 if (p.axis < 0) throw InputError(f + ".axis", fmt::format("is '{}'; allowed: x, y, z", axis));
                 p.lo = number(e, "lo", f);
                 p.hi = number(e, "hi", f);
                 return p;
               });
}

void read_initial_overlaps(const json& j, SceneConfig& s) {
  read_entries(optional_array(j, "initial_overlaps", ""), "initial_overlaps", {"between", "up_to"}, s.initial_overlaps,
               [](const json& e, const std::string& f, std::size_t) {
                 const json& between = member(e, "between", f);
                 if (!between.is_array() || between.size() != 2)
                   throw InputError(f + ".between", "must be two bodies, e.g. [\"particles[0]\", \"walls[0]\"]");
                 SceneInitialOverlap o;
                 for (std::size_t k = 0; k < 2; ++k) o.between[k] = text(between[k], fmt::format("{}.between[{}]", f, k));
                 o.up_to = number(e, "up_to", f);
                 return o;
               });
}

void read_motions(const json& j, SceneConfig& s) {
  read_entries(optional_array(j, "motions", ""), "motions", {"body", "segments"}, s.motions, [](const json& e, const std::string& f, std::size_t) {
    SceneMotion m;
    m.body = text(e, "body", f);
    const std::string sf = f + ".segments";
    const json& segments = member(e, "segments", f);
    if (!segments.is_array() || segments.empty()) throw InputError(sf, "must be a non-empty array of {until, velocity, angular_velocity}");
    read_entries(segments, sf.c_str(), {"until", "velocity", "angular_velocity"}, m.segments, [](const json& g, const std::string& gf, std::size_t) {
      MotionSegment seg;
      if (g.contains("until")) seg.until = number(g, "until", gf);
      seg.velocity = optional_vector3(g, "velocity", gf, Vec3::Zero());
      seg.angular_velocity = optional_vector3(g, "angular_velocity", gf, Vec3::Zero());
      return seg;
    });
    return m;
  });
  read_entries(optional_array(j, "gravity_changes", ""), "gravity_changes", {"at", "gravity"}, s.gravity_changes,
               [](const json& e, const std::string& f, std::size_t) { return GravityChange{number(e, "at", f), vector3(e, "gravity", f)}; });
}

// Gravity, the time step, the duration and the thread count.
void read_run(const json& j, SceneConfig& s) {
  s.gravity = optional_vector3(j, "gravity", "", s.gravity);
  const json& ts = member(j, "time_step", "");
  require_object(ts, "time_step", {"seconds", "rayleigh_fraction"});
  s.time_step.seconds = optional_number(ts, "seconds", "time_step");
  s.time_step.rayleigh_fraction = optional_number(ts, "rayleigh_fraction", "time_step");
  s.duration = number(j, "duration", "");
  if (j.contains("threads")) {
    const json& v = j.at("threads");
    if (!v.is_number_integer()) throw InputError("threads", fmt::format("must be an integer, not {}", v.dump()));
    const long long n = v.get<long long>();
    core::require_in_range("threads", n, 0LL, 1024LL);
    s.threads = static_cast<int>(n);
  }
}

void read_scaling(const json& j, SceneConfig& s) {
  if (!j.contains("scaling")) return;
  const json& e = j.at("scaling");
  require_object(e, "scaling", {"factor", "cohesion", "scale_modulus"});
  s.scaling.factor = number(e, "factor", "scaling");
  s.scaling.cohesion = dem::cohesion_scaling_from_keyword(optional_text(e, "cohesion", "scaling", "keep"));
  s.scaling.scale_modulus = boolean(e, "scale_modulus", "scaling", false);
}

// outputs.<key>: a list of indices (of explicit particles or of clumps).
std::vector<std::size_t> index_list(const json& e, const char* key) {
  const json& list = optional_array(e, key, "outputs");
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < list.size(); ++k)
    out.push_back(static_cast<std::size_t>(unsigned_integer(list[k], fmt::format("outputs.{}[{}]", key, k))));
  return out;
}

void read_outputs(const json& j, SceneConfig& s) {
  if (!j.contains("outputs")) return;
  const json& e = j.at("outputs");
  const std::string f = "outputs";
  require_object(e, f, {"directory", "interval", "vtk", "vtk_format", "energy_csv", "contacts_csv", "contact_pairs_csv",
                        "tracked_particles",
                        "tracked_clumps", "wall_quad_size"});
  s.outputs.directory = optional_text(e, "directory", f, s.outputs.directory);
  s.outputs.interval = optional_number(e, "interval", f);
  s.outputs.vtk = boolean(e, "vtk", f, false);
  const std::string format = optional_text(e, "vtk_format", f, "binary");
  if (format != "ascii" && format != "binary")
    throw InputError("outputs.vtk_format", fmt::format("must be \"ascii\" or \"binary\", not \"{}\"", format));
  s.outputs.vtk_format = format == "ascii" ? VtkFormat::ascii : VtkFormat::binary;
  s.outputs.energy_csv = boolean(e, "energy_csv", f, false);
  s.outputs.contacts_csv = boolean(e, "contacts_csv", f, false);
  s.outputs.contact_pairs_csv = boolean(e, "contact_pairs_csv", f, false);
  s.outputs.tracked_particles = index_list(e, "tracked_particles");
  s.outputs.tracked_clumps = index_list(e, "tracked_clumps");
  s.outputs.wall_quad_size = optional_number(e, "wall_quad_size", f);
}

}  // namespace

SceneConfig parse_scene(const json& j, const std::string& base_directory) {
  require_object(j, "", {"schema", "name", "description", "materials", "interactions", "particles", "templates",
                         "clumps", "factories", "walls", "meshes", "periodic", "initial_overlaps", "motions", "gravity_changes", "gravity", "time_step", "duration",
                         "threads", "scaling", "seed", "outputs"});
  const std::string schema = text(j, "schema", "");
  if (schema != scene_schema) throw InputError("schema", fmt::format("is '{}'; expected '{}'", schema, scene_schema));
  SceneConfig s;
  s.base_directory = base_directory;
  s.name = optional_text(j, "name", "", "");
  s.description = optional_text(j, "description", "", "");
  s.seed = j.contains("seed") ? unsigned_integer(j.at("seed"), "seed") : 1;
  // In this order: names are looked up in the sections read before (materials, then templates).
  read_materials(j, s);
  read_interactions(j, s);
  read_particles(j, s);
  read_templates(j, s);
  read_clumps(j, s);
  read_factories(j, s);
  read_walls_and_meshes(j, s);
  read_periodic(j, s);
  read_initial_overlaps(j, s);
  read_motions(j, s);
  read_run(j, s);
  read_scaling(j, s);
  read_outputs(j, s);
  validate(s);
  return s;
}

SceneConfig read_scene(const std::string& file) {
  std::ifstream in = core::open_input_file(file, file);
  std::stringstream text;
  text << in.rdbuf();
  json j;
  try {
    j = json::parse(text.str());
  } catch (const json::parse_error& e) {
    throw InputError(file, fmt::format("is not valid JSON ({})", e.what()));
  }
  return parse_scene(j, std::filesystem::path(file).parent_path().string());
}

std::string resolve_scene_file(const SceneConfig& scene, const std::string& file) {
  const std::filesystem::path p(file);
  if (p.is_absolute() || scene.base_directory.empty()) return p.string();
  return (std::filesystem::path(scene.base_directory) / p).string();
}

}  // namespace demcal::io
