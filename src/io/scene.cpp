#include "demcal/io/scene.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>

#include "demcal/core/error.hpp"
#include "demcal/core/input_file.hpp"
#include "demcal/core/parameter_set.hpp"
#include "demcal/dem/time_step.hpp"

namespace demcal::io {

using core::InputError;
using dem::Vec3;
using nlohmann::json;

namespace {

// ---- strict JSON access: every helper names the field by its JSON path -------------------------

std::string join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

void require_object(const json& j, const std::string& field, std::initializer_list<const char*> allowed) {
  if (!j.is_object()) throw InputError(field, fmt::format("must be a JSON object, not {}", j.type_name()));
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) {
      std::vector<std::string> list(allowed.begin(), allowed.end());
      throw InputError(field.empty() ? key : field + "." + key, "unknown key; allowed keys: " + join(list));
    }
  }
}

std::string path(const std::string& field, const char* key) { return field.empty() ? key : field + "." + key; }

const json& member(const json& j, const char* key, const std::string& field) {
  if (!j.contains(key)) throw InputError(path(field, key), "is required");
  return j.at(key);
}

double number(const json& v, const std::string& field) {
  if (!v.is_number()) throw InputError(field, fmt::format("must be a number, not {}", v.type_name()));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(field, "must be finite");
  return x;
}
double number(const json& j, const char* key, const std::string& field) {
  return number(member(j, key, field), path(field, key));
}
std::optional<double> optional_number(const json& j, const char* key, const std::string& field) {
  if (!j.contains(key)) return std::nullopt;
  return number(j.at(key), path(field, key));
}

bool boolean(const json& j, const char* key, const std::string& field, bool fallback) {
  if (!j.contains(key)) return fallback;
  if (!j.at(key).is_boolean())
    throw InputError(path(field, key), fmt::format("must be true or false, not {}", j.at(key).type_name()));
  return j.at(key).get<bool>();
}

std::string text(const json& v, const std::string& field) {
  if (!v.is_string()) throw InputError(field, fmt::format("must be a string, not {}", v.type_name()));
  return v.get<std::string>();
}
std::string text(const json& j, const char* key, const std::string& field) {
  return text(member(j, key, field), path(field, key));
}
std::string optional_text(const json& j, const char* key, const std::string& field, std::string fallback) {
  return j.contains(key) ? text(j.at(key), path(field, key)) : fallback;
}

std::uint64_t unsigned_integer(const json& v, const std::string& field) {
  if (!v.is_number_integer() || (v.is_number_integer() && !v.is_number_unsigned() && v.get<long long>() < 0))
    throw InputError(field, fmt::format("must be a non-negative integer, not {}", v.dump()));
  return v.get<std::uint64_t>();
}

Vec3 vector3(const json& v, const std::string& field) {
  if (!v.is_array() || v.size() != 3)
    throw InputError(field, fmt::format("must be an array of 3 numbers [x, y, z], not {}", v.dump()));
  Vec3 r;
  for (int k = 0; k < 3; ++k) r[k] = number(v.at(k), fmt::format("{}[{}]", field, k));
  return r;
}
Vec3 vector3(const json& j, const char* key, const std::string& field) {
  return vector3(member(j, key, field), path(field, key));
}
Vec3 optional_vector3(const json& j, const char* key, const std::string& field, const Vec3& fallback) {
  return j.contains(key) ? vector3(j.at(key), path(field, key)) : fallback;
}

const json& optional_array(const json& j, const char* key, const std::string& field) {
  static const json empty = json::array();
  if (!j.contains(key)) return empty;
  if (!j.at(key).is_array())
    throw InputError(path(field, key), fmt::format("must be an array, not {}", j.at(key).type_name()));
  return j.at(key);
}

std::size_t material_index(const std::vector<dem::Material>& materials, const json& v, const std::string& field) {
  const std::string name = text(v, field);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < materials.size(); ++i) {
    if (materials[i].name == name) return i;
    names.push_back(materials[i].name);
  }
  throw InputError(field, fmt::format("unknown material '{}'; defined materials: {}", name, join(names)));
}

// A factory without a seed of its own: one stream per factory from the scene seed (splitmix64).
std::uint64_t derived_seed(std::uint64_t root, std::size_t index) {
  std::uint64_t z = root + 0x9e3779b97f4a7c15ull * (index + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

constexpr const char* axis_names[3] = {"x", "y", "z"};

// ---- range checks ------------------------------------------------------------------------------

void require_positive(const std::string& field, double v) {
  if (!std::isfinite(v) || v <= 0.0) throw InputError(field, fmt::format("value {} must be finite and > 0", v));
}
void require_non_negative(const std::string& field, double v) {
  if (!std::isfinite(v) || v < 0.0) throw InputError(field, fmt::format("value {} must be finite and >= 0", v));
}
void require_finite(const std::string& field, const Vec3& v) {
  if (!v.allFinite()) throw InputError(field, "every component must be finite");
}


}  // namespace

// ---- parsing -----------------------------------------------------------------------------------

SceneConfig parse_scene(const json& j, const std::string& base_directory) {
  require_object(j, "", {"schema", "name", "description", "materials", "interactions", "particles", "templates",
                         "clumps", "factories", "walls", "meshes", "periodic", "gravity", "time_step", "duration",
                         "threads", "scaling", "seed", "outputs"});
  const std::string schema = text(j, "schema", "");
  if (schema != scene_schema) throw InputError("schema", fmt::format("is '{}'; expected '{}'", schema, scene_schema));
  SceneConfig s;
  s.base_directory = base_directory;
  s.name = optional_text(j, "name", "", "");
  s.description = optional_text(j, "description", "", "");
  s.seed = j.contains("seed") ? unsigned_integer(j.at("seed"), "seed") : 1;

  const json& materials = member(j, "materials", "");
  if (!materials.is_array() || materials.empty())
    throw InputError("materials", "must be a non-empty array of {name, shear_modulus, poisson_ratio, density}");
  for (std::size_t i = 0; i < materials.size(); ++i) {
    const std::string f = fmt::format("materials[{}]", i);
    const json& m = materials[i];
    require_object(m, f, {"name", "shear_modulus", "poisson_ratio", "density"});
    dem::Material mat;
    mat.name = text(m, "name", f);
    mat.shear_modulus = number(m, "shear_modulus", f);
    mat.poisson_ratio = number(m, "poisson_ratio", f);
    mat.density = number(m, "density", f);
    s.materials.push_back(mat);
  }

  const json& interactions = member(j, "interactions", "");
  if (!interactions.is_array()) throw InputError("interactions", "must be an array");
  for (std::size_t k = 0; k < interactions.size(); ++k) {
    const std::string f = fmt::format("interactions[{}]", k);
    const json& e = interactions[k];
    require_object(e, f, {"pair", "restitution", "static_friction", "rolling_friction", "surface_energy", "normal",
                          "rolling", "jkr_hysteretic", "rolling_damping_ratio"});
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
    try {
      p.normal = dem::normal_model_from_keyword(optional_text(e, "normal", f, "hertz"));
    } catch (const InputError& err) {
      throw InputError(f + ".normal", err.what() + err.field().size() + 2);
    }
    try {
      p.rolling = dem::rolling_model_from_keyword(optional_text(e, "rolling", f, "none"));
    } catch (const InputError& err) {
      throw InputError(f + ".rolling", err.what() + err.field().size() + 2);
    }
    p.jkr_hysteretic = boolean(e, "jkr_hysteretic", f, false);
    p.rolling_damping_ratio = optional_number(e, "rolling_damping_ratio", f).value_or(p.rolling_damping_ratio);
    s.interactions.push_back(in);
  }

  const json& particles = optional_array(j, "particles", "");
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const std::string f = fmt::format("particles[{}]", i);
    const json& e = particles[i];
    require_object(e, f, {"position", "velocity", "angular_velocity", "radius", "material", "fixed",
                          "rotation_locked"});
    dem::SphereSpec sp;
    sp.position = vector3(e, "position", f);
    sp.velocity = optional_vector3(e, "velocity", f, Vec3::Zero());
    sp.angular_velocity = optional_vector3(e, "angular_velocity", f, Vec3::Zero());
    sp.radius = number(e, "radius", f);
    sp.material = material_index(s.materials, member(e, "material", f), f + ".material");
    sp.fixed = boolean(e, "fixed", f, false);
    sp.rotation_locked = boolean(e, "rotation_locked", f, false);
    s.particles.push_back(sp);
  }

  const json& templates = optional_array(j, "templates", "");
  for (std::size_t k = 0; k < templates.size(); ++k) {
    const std::string f = fmt::format("templates[{}]", k);
    const json& e = templates[k];
    require_object(e, f, {"name", "spheres", "builtin"});
    SceneTemplate t;
    t.name = text(e, "name", f);
    // Checked here already (validate does too): clumps below look templates up by name.
    for (const auto& other : s.templates)
      if (other.name == t.name) throw InputError(f + ".name", fmt::format("'{}' is defined twice", t.name));
    if (e.contains("spheres") == e.contains("builtin"))
      throw InputError(f, "give exactly one of \"spheres\": [{center, radius}, ...] or \"builtin\": \"red_clover_seed\"");
    t.builtin = optional_text(e, "builtin", f, "");
    const json& spheres = optional_array(e, "spheres", f);
    for (std::size_t m = 0; m < spheres.size(); ++m) {
      const std::string fm = fmt::format("{}.spheres[{}]", f, m);
      require_object(spheres[m], fm, {"center", "radius"});
      t.spheres.push_back({vector3(spheres[m], "center", fm), number(spheres[m], "radius", fm)});
    }
    s.templates.push_back(t);
  }

  const json& clumps = optional_array(j, "clumps", "");
  for (std::size_t i = 0; i < clumps.size(); ++i) {
    const std::string f = fmt::format("clumps[{}]", i);
    const json& e = clumps[i];
    require_object(e, f, {"template", "material", "position", "orientation", "axis_angle_deg", "velocity",
                          "angular_velocity", "rotation_locked"});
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
    if (e.contains("orientation") && e.contains("axis_angle_deg"))
      throw InputError(f + ".axis_angle_deg", "give at most one of orientation and axis_angle_deg");
    if (e.contains("orientation")) {
      const json& q = e.at("orientation");
      if (!q.is_array() || q.size() != 4)
        throw InputError(f + ".orientation", fmt::format("must be a quaternion [w, x, y, z], not {}", q.dump()));
      std::array<double, 4> w{};
      for (int a = 0; a < 4; ++a) w[a] = number(q.at(a), fmt::format("{}.orientation[{}]", f, a));
      c.orientation = Eigen::Quaterniond(w[0], w[1], w[2], w[3]);
    }
    if (e.contains("axis_angle_deg")) {
      const json& q = e.at("axis_angle_deg");
      const std::string fa = f + ".axis_angle_deg";
      if (!q.is_array() || q.size() != 4)
        throw InputError(fa, fmt::format("must be [axis x, axis y, axis z, angle in degrees], not {}", q.dump()));
      std::array<double, 4> w{};
      for (int a = 0; a < 4; ++a) w[a] = number(q.at(a), fmt::format("{}[{}]", fa, a));
      const Vec3 axis(w[0], w[1], w[2]);
      if (axis.norm() < 1e-12) throw InputError(fa, "the axis must be a non-zero vector");
      c.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(w[3] * std::numbers::pi / 180.0, axis.normalized()));
    }
    c.velocity = optional_vector3(e, "velocity", f, Vec3::Zero());
    c.angular_velocity = optional_vector3(e, "angular_velocity", f, Vec3::Zero());
    c.rotation_locked = boolean(e, "rotation_locked", f, false);
    s.clumps.push_back(c);
  }

  const json& factories = optional_array(j, "factories", "");
  for (std::size_t k = 0; k < factories.size(); ++k) {
    const std::string f = fmt::format("factories[{}]", k);
    const json& e = factories[k];
    require_object(e, f, {"region_lo", "region_hi", "radius_min", "radius_max", "material", "mass_rate",
                          "target_mass", "velocity", "seed", "update_steps", "attempts_per_particle"});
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
    const auto integer = [&](const char* key, long long fallback) -> long long {
      if (!e.contains(key)) return fallback;
      const json& v = e.at(key);
      if (!v.is_number_integer()) throw InputError(path(f, key), fmt::format("must be an integer, not {}", v.dump()));
      return v.get<long long>();
    };
    const long long update = integer("update_steps", 50);
    core::require_in_range(f + ".update_steps", update, 1LL, 1000000000LL);
    sf.update_steps = static_cast<long>(update);
    const long long attempts = integer("attempts_per_particle", c.attempts_per_particle);
    core::require_in_range(f + ".attempts_per_particle", attempts, 1LL, 1000000LL);
    c.attempts_per_particle = static_cast<int>(attempts);
    s.factories.push_back(sf);
  }

  const json& walls = optional_array(j, "walls", "");
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const std::string f = fmt::format("walls[{}]", k);
    const json& e = walls[k];
    require_object(e, f, {"point", "normal", "material", "velocity", "angular_velocity", "pivot", "radius"});
    dem::PlaneWall w;
    w.point = vector3(e, "point", f);
    w.normal = vector3(e, "normal", f);
    w.material = material_index(s.materials, member(e, "material", f), f + ".material");
    w.velocity = optional_vector3(e, "velocity", f, Vec3::Zero());
    w.angular_velocity = optional_vector3(e, "angular_velocity", f, Vec3::Zero());
    w.pivot = optional_vector3(e, "pivot", f, w.point);
    w.radius = optional_number(e, "radius", f).value_or(0.0);
    s.walls.push_back(w);
  }

  const json& meshes = optional_array(j, "meshes", "");
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const std::string f = fmt::format("meshes[{}]", k);
    const json& e = meshes[k];
    require_object(e, f, {"stl", "scale", "material", "translate", "velocity", "angular_velocity", "pivot"});
    SceneMesh m;
    m.stl = text(e, "stl", f);
    m.scale = optional_number(e, "scale", f).value_or(1.0);
    m.material = material_index(s.materials, member(e, "material", f), f + ".material");
    m.translate = optional_vector3(e, "translate", f, Vec3::Zero());
    m.velocity = optional_vector3(e, "velocity", f, Vec3::Zero());
    m.angular_velocity = optional_vector3(e, "angular_velocity", f, Vec3::Zero());
    if (e.contains("pivot")) m.pivot = vector3(e, "pivot", f);
    s.meshes.push_back(m);
  }

  const json& periodic = optional_array(j, "periodic", "");
  for (std::size_t k = 0; k < periodic.size(); ++k) {
    const std::string f = fmt::format("periodic[{}]", k);
    const json& e = periodic[k];
    require_object(e, f, {"axis", "lo", "hi"});
    const std::string axis = text(e, "axis", f);
    ScenePeriodic p;
    p.axis = axis == "x" ? 0 : axis == "y" ? 1 : axis == "z" ? 2 : -1;
    if (p.axis < 0) throw InputError(f + ".axis", fmt::format("is '{}'; allowed: x, y, z", axis));
    p.lo = number(e, "lo", f);
    p.hi = number(e, "hi", f);
    s.periodic.push_back(p);
  }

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

  if (j.contains("scaling")) {
    const json& e = j.at("scaling");
    require_object(e, "scaling", {"factor", "cohesion", "scale_modulus"});
    s.scaling.factor = number(e, "factor", "scaling");
    s.scaling.cohesion = dem::cohesion_scaling_from_keyword(optional_text(e, "cohesion", "scaling", "keep"));
    s.scaling.scale_modulus = boolean(e, "scale_modulus", "scaling", false);
  }

  if (j.contains("outputs")) {
    const json& e = j.at("outputs");
    const std::string f = "outputs";
    require_object(e, f, {"directory", "interval", "vtk", "energy_csv", "contacts_csv", "tracked_particles",
                          "tracked_clumps", "wall_quad_size"});
    s.outputs.directory = optional_text(e, "directory", f, s.outputs.directory);
    s.outputs.interval = optional_number(e, "interval", f);
    s.outputs.vtk = boolean(e, "vtk", f, false);
    s.outputs.energy_csv = boolean(e, "energy_csv", f, false);
    s.outputs.contacts_csv = boolean(e, "contacts_csv", f, false);
    const json& tracked = optional_array(e, "tracked_particles", f);
    for (std::size_t k = 0; k < tracked.size(); ++k)
      s.outputs.tracked_particles.push_back(
          static_cast<std::size_t>(unsigned_integer(tracked[k], fmt::format("outputs.tracked_particles[{}]", k))));
    const json& tracked_clumps = optional_array(e, "tracked_clumps", f);
    for (std::size_t k = 0; k < tracked_clumps.size(); ++k)
      s.outputs.tracked_clumps.push_back(
          static_cast<std::size_t>(unsigned_integer(tracked_clumps[k], fmt::format("outputs.tracked_clumps[{}]", k))));
    s.outputs.wall_quad_size = optional_number(e, "wall_quad_size", f);
  }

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

// ---- validation --------------------------------------------------------------------------------

void validate(const SceneConfig& s) {
  const std::size_t nm = s.materials.size();
  if (nm == 0) throw InputError("materials", "at least one material is required");
  std::set<std::string> names;
  for (std::size_t i = 0; i < nm; ++i) {
    const std::string f = fmt::format("materials[{}]", i);
    if (s.materials[i].name.empty()) throw InputError(f + ".name", "must not be empty");
    if (!names.insert(s.materials[i].name).second)
      throw InputError(f + ".name", fmt::format("'{}' is defined twice", s.materials[i].name));
    dem::validate(s.materials[i], f);
  }
  const auto index_of = [&](const std::string& name, const std::string& field) {
    for (std::size_t i = 0; i < nm; ++i)
      if (s.materials[i].name == name) return i;
    throw InputError(field, fmt::format("unknown material '{}'", name));
  };
  const auto check_material = [&](std::size_t m, const std::string& field) {
    if (m >= nm) throw InputError(field, fmt::format("material index {} must be < {}", m, nm));
  };

  std::vector<long> pair_entry(nm * nm, -1);
  for (std::size_t k = 0; k < s.interactions.size(); ++k) {
    const std::string f = fmt::format("interactions[{}]", k);
    const SceneInteraction& in = s.interactions[k];
    const std::size_t a = index_of(in.material_a, f + ".pair[0]"), b = index_of(in.material_b, f + ".pair[1]");
    if (pair_entry[a * nm + b] >= 0)
      throw InputError(f + ".pair", fmt::format("[{}, {}] is already set by interactions[{}]", in.material_a,
                                                in.material_b, pair_entry[a * nm + b]));
    pair_entry[a * nm + b] = pair_entry[b * nm + a] = static_cast<long>(k);
    dem::validate(in.params, f);
    // Parameters the chosen models would ignore are refused rather than silently dropped.
    if (in.params.surface_energy > 0.0 && in.params.normal != dem::NormalModel::jkr)
      throw InputError(f + ".surface_energy", "is > 0 but normal is not \"jkr\" (the Hertz law has no cohesion)");
    if (in.params.rolling_friction > 0.0 && in.params.rolling == dem::RollingModel::none)
      throw InputError(f + ".rolling_friction", "is > 0 but rolling is \"none\"; choose \"type_a\" or \"type_c\"");
  }
  for (std::size_t a = 0; a < nm; ++a)
    for (std::size_t b = a; b < nm; ++b)
      if (pair_entry[a * nm + b] < 0)
        throw InputError("interactions", fmt::format("no entry for the pair [{}, {}]; every pair of materials "
                                                     "(including a material with itself) needs one",
                                                     s.materials[a].name, s.materials[b].name));

  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    const std::string f = fmt::format("particles[{}]", i);
    const dem::SphereSpec& p = s.particles[i];
    require_finite(f + ".position", p.position);
    require_finite(f + ".velocity", p.velocity);
    require_finite(f + ".angular_velocity", p.angular_velocity);
    require_positive(f + ".radius", p.radius);
    check_material(p.material, f + ".material");
  }

  std::set<std::string> template_names;
  for (std::size_t k = 0; k < s.templates.size(); ++k) {
    const std::string f = fmt::format("templates[{}]", k);
    const SceneTemplate& t = s.templates[k];
    if (t.name.empty()) throw InputError(f + ".name", "must not be empty");
    if (!template_names.insert(t.name).second)
      throw InputError(f + ".name", fmt::format("'{}' is defined twice", t.name));
    if (!t.builtin.empty()) {
      if (t.builtin != "red_clover_seed")
        throw InputError(f + ".builtin", fmt::format("is '{}'; allowed: red_clover_seed", t.builtin));
      if (!t.spheres.empty())
        throw InputError(f, "give exactly one of \"spheres\" or \"builtin\"");
      continue;
    }
    if (t.spheres.empty()) throw InputError(f + ".spheres", "must hold at least one sphere {center, radius}");
    if (t.spheres.size() > 100000)
      throw InputError(f + ".spheres", fmt::format("{} spheres; at most 100000 are allowed", t.spheres.size()));
    for (std::size_t m = 0; m < t.spheres.size(); ++m) {
      const std::string fm = fmt::format("{}.spheres[{}]", f, m);
      require_finite(fm + ".center", t.spheres[m].center);
      require_positive(fm + ".radius", t.spheres[m].radius);
    }
  }

  for (std::size_t i = 0; i < s.clumps.size(); ++i) {
    const std::string f = fmt::format("clumps[{}]", i);
    const SceneClump& c = s.clumps[i];
    if (c.template_index >= s.templates.size())
      throw InputError(f + ".template", fmt::format("template index {} must be < {} (the number of templates)",
                                                    c.template_index, s.templates.size()));
    check_material(c.material, f + ".material");
    require_finite(f + ".position", c.position);
    if (!c.orientation.coeffs().allFinite() || c.orientation.norm() < 1e-12)
      throw InputError(f + ".orientation", "must be a finite, non-zero quaternion [w, x, y, z] (it is normalised)");
    require_finite(f + ".velocity", c.velocity);
    require_finite(f + ".angular_velocity", c.angular_velocity);
  }

  for (std::size_t k = 0; k < s.factories.size(); ++k) {
    const std::string f = fmt::format("factories[{}]", k);
    const dem::FactoryConfig& c = s.factories[k].config;
    require_finite(f + ".region_lo", c.region_lo);
    require_finite(f + ".region_hi", c.region_hi);
    for (int a = 0; a < 3; ++a)
      if (c.region_hi[a] < c.region_lo[a])
        throw InputError(f + ".region_hi", fmt::format("{} = {} is below region_lo's {} = {}", axis_names[a],
                                                       c.region_hi[a], axis_names[a], c.region_lo[a]));
    require_positive(f + ".radius_min", c.radius_min);
    if (!std::isfinite(c.radius_max) || c.radius_max < c.radius_min)
      throw InputError(f + ".radius_max", fmt::format("value {} must be >= radius_min ({})", c.radius_max, c.radius_min));
    check_material(c.material, f + ".material");
    require_positive(f + ".mass_rate", c.mass_rate);
    require_positive(f + ".target_mass", c.target_mass);
    require_finite(f + ".velocity", c.velocity);
    core::require_in_range(f + ".update_steps", static_cast<long long>(s.factories[k].update_steps), 1LL,
                           1000000000LL);
    core::require_in_range(f + ".attempts_per_particle", static_cast<long long>(c.attempts_per_particle), 1LL,
                           1000000LL);
  }

  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    const std::string f = fmt::format("walls[{}]", k);
    const dem::PlaneWall& w = s.walls[k];
    require_finite(f + ".point", w.point);
    require_finite(f + ".normal", w.normal);
    if (w.normal.norm() < 1e-12) throw InputError(f + ".normal", "must be a non-zero vector");
    check_material(w.material, f + ".material");
    require_finite(f + ".velocity", w.velocity);
    require_finite(f + ".angular_velocity", w.angular_velocity);
    require_finite(f + ".pivot", w.pivot);
    require_non_negative(f + ".radius", w.radius);
  }

  for (std::size_t k = 0; k < s.meshes.size(); ++k) {
    const std::string f = fmt::format("meshes[{}]", k);
    const SceneMesh& m = s.meshes[k];
    if (m.stl.empty()) throw InputError(f + ".stl", "must not be empty");
    const std::string file = resolve_scene_file(s, m.stl);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
      throw InputError(f + ".stl", fmt::format("file '{}' not found (a relative path is taken from the scene "
                                               "file's directory)", file));
    require_positive(f + ".scale", m.scale);
    check_material(m.material, f + ".material");
    require_finite(f + ".translate", m.translate);
    require_finite(f + ".velocity", m.velocity);
    require_finite(f + ".angular_velocity", m.angular_velocity);
    if (m.pivot) require_finite(f + ".pivot", *m.pivot);
  }

  std::array<bool, 3> seen{false, false, false};
  for (std::size_t k = 0; k < s.periodic.size(); ++k) {
    const std::string f = fmt::format("periodic[{}]", k);
    const ScenePeriodic& p = s.periodic[k];
    core::require_in_range(f + ".axis", static_cast<long long>(p.axis), 0LL, 2LL);
    if (seen[p.axis]) throw InputError(f + ".axis", fmt::format("axis {} is periodic twice", axis_names[p.axis]));
    seen[p.axis] = true;
    if (!std::isfinite(p.lo)) throw InputError(f + ".lo", "must be finite");
    if (!std::isfinite(p.hi) || p.hi <= p.lo)
      throw InputError(f + ".hi", fmt::format("value {} must be finite and > lo ({})", p.hi, p.lo));
  }

  require_finite("gravity", s.gravity);
  if (s.time_step.seconds.has_value() == s.time_step.rayleigh_fraction.has_value())
    throw InputError("time_step", "give exactly one of {\"seconds\": s} or {\"rayleigh_fraction\": f}");
  if (s.time_step.seconds) require_positive("time_step.seconds", *s.time_step.seconds);
  if (s.time_step.rayleigh_fraction) require_positive("time_step.rayleigh_fraction", *s.time_step.rayleigh_fraction);
  require_positive("duration", s.duration);
  core::require_in_range("threads", static_cast<long long>(s.threads), 0LL, 1024LL);
  dem::validate(s.scaling, "scaling");

  const SceneOutputs& o = s.outputs;
  if (o.directory.empty()) throw InputError("outputs.directory", "must not be empty");
  const bool any_output = o.vtk || o.energy_csv || o.contacts_csv;
  if (any_output && !o.interval)
    throw InputError("outputs.interval", "is required when vtk, energy_csv or contacts_csv is true");
  if (o.interval && (!std::isfinite(*o.interval) || *o.interval <= 0.0 || *o.interval > s.duration))
    throw InputError("outputs.interval", fmt::format("value {} must be in (0, duration = {}] s", *o.interval, s.duration));
  if (!o.tracked_particles.empty() && !o.energy_csv)
    throw InputError("outputs.tracked_particles", "are written to energy.csv: set outputs.energy_csv to true");
  for (std::size_t k = 0; k < o.tracked_particles.size(); ++k)
    if (o.tracked_particles[k] >= s.particles.size())
      throw InputError(fmt::format("outputs.tracked_particles[{}]", k),
                       fmt::format("index {} must be < {} (the number of explicit particles)", o.tracked_particles[k],
                                   s.particles.size()));
  if (!o.tracked_clumps.empty() && !o.energy_csv)
    throw InputError("outputs.tracked_clumps", "are written to energy.csv: set outputs.energy_csv to true");
  for (std::size_t k = 0; k < o.tracked_clumps.size(); ++k)
    if (o.tracked_clumps[k] >= s.clumps.size())
      throw InputError(fmt::format("outputs.tracked_clumps[{}]", k),
                       fmt::format("index {} must be < {} (the number of clumps)", o.tracked_clumps[k], s.clumps.size()));
  if (o.wall_quad_size) {
    require_positive("outputs.wall_quad_size", *o.wall_quad_size);
    if (!o.vtk) throw InputError("outputs.wall_quad_size", "draws walls in the VTK output: set outputs.vtk to true");
  }
  if (s.particles.empty() && s.clumps.empty() && s.factories.empty())
    throw InputError("particles", "the scene has no particles, clumps or factories");
}

// ---- canonical JSON ----------------------------------------------------------------------------

namespace {
json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
}  // namespace

json to_json(const SceneConfig& s) {
  json j;
  j["schema"] = scene_schema;
  j["name"] = s.name;
  j["description"] = s.description;
  j["seed"] = s.seed;
  j["materials"] = json::array();
  for (const auto& m : s.materials)
    j["materials"].push_back(
        {{"name", m.name}, {"shear_modulus", m.shear_modulus}, {"poisson_ratio", m.poisson_ratio}, {"density", m.density}});
  j["interactions"] = json::array();
  for (const auto& in : s.interactions) {
    const dem::PairParams& p = in.params;
    j["interactions"].push_back({{"pair", {in.material_a, in.material_b}},
                                 {"restitution", p.restitution},
                                 {"static_friction", p.static_friction},
                                 {"rolling_friction", p.rolling_friction},
                                 {"surface_energy", p.surface_energy},
                                 {"normal", std::string(dem::keyword(p.normal))},
                                 {"rolling", std::string(dem::keyword(p.rolling))},
                                 {"jkr_hysteretic", p.jkr_hysteretic},
                                 {"rolling_damping_ratio", p.rolling_damping_ratio}});
  }
  const auto material_name = [&](std::size_t m) { return m < s.materials.size() ? s.materials[m].name : "?"; };
  j["particles"] = json::array();
  for (const auto& p : s.particles)
    j["particles"].push_back({{"position", vec(p.position)},
                              {"velocity", vec(p.velocity)},
                              {"angular_velocity", vec(p.angular_velocity)},
                              {"radius", p.radius},
                              {"material", material_name(p.material)},
                              {"fixed", p.fixed},
                              {"rotation_locked", p.rotation_locked}});
  j["templates"] = json::array();
  for (const auto& t : s.templates) {
    json e{{"name", t.name}};
    if (!t.builtin.empty()) {
      e["builtin"] = t.builtin;
    } else {
      e["spheres"] = json::array();
      for (const auto& sp : t.spheres) e["spheres"].push_back({{"center", vec(sp.center)}, {"radius", sp.radius}});
    }
    j["templates"].push_back(e);
  }
  j["clumps"] = json::array();
  for (const auto& c : s.clumps) {
    const Eigen::Quaterniond& q = c.orientation;
    j["clumps"].push_back({{"template", c.template_index < s.templates.size() ? s.templates[c.template_index].name : "?"},
                           {"material", material_name(c.material)},
                           {"position", vec(c.position)},
                           {"orientation", json::array({q.w(), q.x(), q.y(), q.z()})},
                           {"velocity", vec(c.velocity)},
                           {"angular_velocity", vec(c.angular_velocity)},
                           {"rotation_locked", c.rotation_locked}});
  }
  j["factories"] = json::array();
  for (const auto& f : s.factories) {
    const dem::FactoryConfig& c = f.config;
    j["factories"].push_back({{"region_lo", vec(c.region_lo)},
                              {"region_hi", vec(c.region_hi)},
                              {"radius_min", c.radius_min},
                              {"radius_max", c.radius_max},
                              {"material", material_name(c.material)},
                              {"mass_rate", c.mass_rate},
                              {"target_mass", c.target_mass},
                              {"velocity", vec(c.velocity)},
                              {"seed", c.seed},
                              {"update_steps", f.update_steps},
                              {"attempts_per_particle", c.attempts_per_particle}});
  }
  j["walls"] = json::array();
  for (const auto& w : s.walls)
    j["walls"].push_back({{"point", vec(w.point)},
                          {"normal", vec(w.normal)},
                          {"material", material_name(w.material)},
                          {"velocity", vec(w.velocity)},
                          {"angular_velocity", vec(w.angular_velocity)},
                          {"pivot", vec(w.pivot)},
                          {"radius", w.radius}});
  j["meshes"] = json::array();
  for (const auto& m : s.meshes) {
    json e{{"stl", m.stl},
           {"scale", m.scale},
           {"material", material_name(m.material)},
           {"translate", vec(m.translate)},
           {"velocity", vec(m.velocity)},
           {"angular_velocity", vec(m.angular_velocity)}};
    if (m.pivot) e["pivot"] = vec(*m.pivot);  // unset: derived from the mesh, which the JSON does not hold
    j["meshes"].push_back(e);
  }
  j["periodic"] = json::array();
  for (const auto& p : s.periodic)
    j["periodic"].push_back({{"axis", p.axis >= 0 && p.axis < 3 ? axis_names[p.axis] : "?"}, {"lo", p.lo}, {"hi", p.hi}});
  j["gravity"] = vec(s.gravity);
  j["time_step"] = json::object();
  if (s.time_step.seconds) j["time_step"]["seconds"] = *s.time_step.seconds;
  if (s.time_step.rayleigh_fraction) j["time_step"]["rayleigh_fraction"] = *s.time_step.rayleigh_fraction;
  j["duration"] = s.duration;
  j["threads"] = s.threads;
  j["scaling"] = {{"factor", s.scaling.factor},
                  {"cohesion", std::string(dem::keyword(s.scaling.cohesion))},
                  {"scale_modulus", s.scaling.scale_modulus}};
  json o{{"directory", s.outputs.directory},
         {"vtk", s.outputs.vtk},
         {"energy_csv", s.outputs.energy_csv},
         {"contacts_csv", s.outputs.contacts_csv},
         {"tracked_particles", s.outputs.tracked_particles},
         {"tracked_clumps", s.outputs.tracked_clumps}};
  if (s.outputs.interval) o["interval"] = *s.outputs.interval;
  if (s.outputs.wall_quad_size) o["wall_quad_size"] = *s.outputs.wall_quad_size;
  j["outputs"] = o;
  return j;
}

std::string scene_hash(const SceneConfig& s) { return core::content_hash(to_json(s).dump()); }

// ---- building ----------------------------------------------------------------------------------

namespace {

Vec3 bounding_box_centre(const dem::TriangleMesh& mesh) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec3& v : mesh.vertices()) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return 0.5 * (lo + hi);
}

struct BuiltTemplate {
  dem::ClumpTemplate clump;                 // principal frame, centre of mass at the origin
  Eigen::Quaterniond principal_to_input;    // turns the principal frame into the written frame
};

// Any density will do: the System rescales mass and inertia to the material of each clump.
constexpr double template_density = 1000.0;

BuiltTemplate build_template(const SceneTemplate& t, const dem::ParticleScaling& h, std::size_t k) {
  std::vector<dem::ClumpSphere> spheres = t.builtin.empty() ? t.spheres : dem::red_clover_seed_template().spheres;
  const int resolution = t.builtin.empty() ? 200 : 400;
  for (auto& sp : spheres) {
    sp.center *= h.factor;
    sp.radius = h.radius(sp.radius);
  }
  try {
    const dem::MassProperties p = dem::integrate_mass_properties(spheres, template_density, resolution);
    return {dem::ClumpTemplate::from_spheres(spheres, template_density, resolution),
            Eigen::Quaterniond(Eigen::Matrix3d(p.principal_axes)).normalized()};
  } catch (const InputError& e) {
    throw InputError(fmt::format("templates[{}]", k), e.what());
  }
}

}  // namespace

Scene build_scene(const SceneConfig& s) {
  validate(s);
  const dem::ParticleScaling& h = s.scaling;
  std::vector<dem::Material> materials;
  for (const auto& m : s.materials) materials.push_back(h.material(m));
  dem::InteractionTable table(materials);
  const auto index_of = [&](const std::string& name) {
    for (std::size_t i = 0; i < s.materials.size(); ++i)
      if (s.materials[i].name == name) return i;
    return s.materials.size();  // unreachable after validate()
  };
  for (const auto& in : s.interactions) table.set_pair(index_of(in.material_a), index_of(in.material_b), h.pair(in.params));

  dem::SystemOptions options;
  options.gravity = s.gravity;
  options.threads = s.threads;
  Scene scene{dem::System(std::move(table), options), {}, {}, std::numeric_limits<double>::infinity(), {}};
  dem::System& sys = scene.system;
  sys.set_scaling(h);
  for (const auto& w : s.walls) sys.add_wall(w);
  for (std::size_t k = 0; k < s.meshes.size(); ++k) {
    const SceneMesh& m = s.meshes[k];
    const std::string file = resolve_scene_file(s, m.stl);
    dem::MeshWall wall;
    try {
      wall.mesh = dem::TriangleMesh::read_stl(file, m.scale);
    } catch (const InputError& e) {
      throw InputError(fmt::format("meshes[{}].stl", k), e.what());
    }
    if (wall.mesh.triangle_count() == 0)
      throw InputError(fmt::format("meshes[{}].stl", k), fmt::format("'{}' holds no (non-degenerate) triangles", file));
    wall.mesh.translate(m.translate);
    wall.material = m.material;
    wall.velocity = m.velocity;
    wall.angular_velocity = m.angular_velocity;
    wall.pivot = m.pivot ? *m.pivot : bounding_box_centre(wall.mesh);
    sys.add_mesh(std::move(wall));
    scene.mesh_files.push_back(file);
  }
  for (const auto& p : s.periodic) sys.set_periodic(p.axis, p.lo, p.hi);
  for (const auto& p : s.particles) {
    dem::SphereSpec scaled = p;
    scaled.radius = h.radius(p.radius);
    sys.add_sphere(scaled);
    scene.rayleigh_time = std::min(scene.rayleigh_time, dem::rayleigh_time(scaled.radius, materials[p.material]));
  }
  // Each template is integrated once (mass properties on a grid), whatever number of clumps use it.
  std::vector<BuiltTemplate> templates;
  for (std::size_t k = 0; k < s.templates.size(); ++k) templates.push_back(build_template(s.templates[k], h, k));
  for (std::size_t i = 0; i < s.clumps.size(); ++i) {
    const SceneClump& c = s.clumps[i];
    const BuiltTemplate& t = templates[c.template_index];
    dem::ClumpSpec spec;
    spec.position = c.position;
    // The system's template lives in its principal frame; the scene's orientation turns the frame
    // the spheres were written in.
    spec.orientation = (c.orientation.normalized() * t.principal_to_input).normalized();
    spec.velocity = c.velocity;
    spec.angular_velocity = c.angular_velocity;
    spec.material = c.material;
    spec.rotation_locked = c.rotation_locked;
    sys.add_clump(t.clump, spec);
  }
  if (sys.size() > 0) scene.rayleigh_time = std::min(scene.rayleigh_time, sys.rayleigh_time());
  // The factories' smallest spheres bound the step too, though they do not exist yet.
  double factory_rayleigh = std::numeric_limits<double>::infinity();
  std::size_t factory_of_bound = 0;
  for (std::size_t k = 0; k < s.factories.size(); ++k) {
    dem::FactoryConfig c = s.factories[k].config;
    c.radius_min = h.radius(c.radius_min);
    c.radius_max = h.radius(c.radius_max);
    const double t = dem::rayleigh_time(c.radius_min, materials[c.material]);
    if (t < factory_rayleigh) {
      factory_rayleigh = t;
      factory_of_bound = k;
    }
    scene.factories.emplace_back(c, sys);
    scene.factory_update_steps.push_back(s.factories[k].update_steps);
  }
  scene.rayleigh_time = std::min(scene.rayleigh_time, factory_rayleigh);

  const double dt = s.time_step.seconds ? *s.time_step.seconds : *s.time_step.rayleigh_fraction * scene.rayleigh_time;
  sys.set_time_step(dt);  // the System refuses a step above its bound for the particles it has
  const double bound_fraction = dem::SystemOptions{}.max_time_step_fraction;
  if (dt > bound_fraction * factory_rayleigh)
    throw InputError("time_step", fmt::format("value {} s exceeds the stability bound {} s ({} x the Rayleigh time "
                                              "{} s of the smallest spheres factories[{}] inserts)",
                                              dt, bound_fraction * factory_rayleigh, bound_fraction, factory_rayleigh,
                                              factory_of_bound));
  const double steps = std::ceil(s.duration / dt - 1e-9);
  if (steps > 1e12)
    throw InputError("duration", fmt::format("needs {:.3g} steps of {} s; at most 1e12 are allowed", steps, dt));
  try {
    sys.check_no_overlaps();
  } catch (const InputError& e) {
    // The System names particles by index; a clump member is named by its clump instead.
    unsigned long i = 0;
    if (std::sscanf(e.field().c_str(), "particles[%lu]", &i) == 1 && i >= s.particles.size() && i < sys.size() &&
        sys.body_of(i) >= 0) {
      const std::size_t b = static_cast<std::size_t>(sys.body_of(i));
      throw InputError(fmt::format("clumps[{}]", b),
                       fmt::format("member sphere {} (particle {}) {}", i - sys.body_first_member(b), i,
                                   e.what() + e.field().size() + 2));
    }
    throw;
  }
  return scene;
}

}  // namespace demcal::io
