// Scene validation: the range checks of every section, each field named by its JSON path.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <set>
#include <tuple>

#include "demcal/core/error.hpp"
#include "demcal/io/scene.hpp"
#include "scene_internal.hpp"

namespace demcal::io {

using core::InputError;
using dem::Vec3;
using detail::axis_names;

namespace {

void require_positive(const std::string& field, double v) {
  if (!std::isfinite(v) || v <= 0.0) throw InputError(field, fmt::format("value {} must be finite and > 0", v));
}
void require_non_negative(const std::string& field, double v) {
  if (!std::isfinite(v) || v < 0.0) throw InputError(field, fmt::format("value {} must be finite and >= 0", v));
}
void require_finite(const std::string& field, const Vec3& v) {
  if (!v.allFinite()) throw InputError(field, "every component must be finite");
}
void check_material(const SceneConfig& s, std::size_t m, const std::string& field) {
  if (m >= s.materials.size()) throw InputError(field, fmt::format("material index {} must be < {}", m, s.materials.size()));
}
// A particle's, clump's or factory's material: it has a mass and a stiffness, so it is not rigid.
void check_body_material(const SceneConfig& s, std::size_t m, const std::string& field) {
  check_material(s, m, field);
  if (s.materials[m].rigid())
    throw InputError(field, fmt::format("'{}' is rigid: a rigid material is for walls and meshes only", s.materials[m].name));
}

void validate_materials(const SceneConfig& s) {
  if (s.materials.empty()) throw InputError("materials", "at least one material is required");
  std::set<std::string> names;
  for (std::size_t i = 0; i < s.materials.size(); ++i) {
    const std::string f = fmt::format("materials[{}]", i);
    if (s.materials[i].name.empty()) throw InputError(f + ".name", "must not be empty");
    if (!names.insert(s.materials[i].name).second)
      throw InputError(f + ".name", fmt::format("'{}' is defined twice", s.materials[i].name));
    dem::validate(s.materials[i], f);
  }
}

// Exactly one entry per unordered pair of materials, each with parameters its models use.
void validate_interactions(const SceneConfig& s) {
  const std::size_t nm = s.materials.size();
  const auto index_of = [&](const std::string& name, const std::string& field) {
    for (std::size_t i = 0; i < nm; ++i)
      if (s.materials[i].name == name) return i;
    throw InputError(field, fmt::format("unknown material '{}'", name));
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
}

void validate_particles(const SceneConfig& s) {
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    const std::string f = fmt::format("particles[{}]", i);
    const dem::SphereSpec& p = s.particles[i];
    require_finite(f + ".position", p.position);
    require_finite(f + ".velocity", p.velocity);
    require_finite(f + ".angular_velocity", p.angular_velocity);
    require_positive(f + ".radius", p.radius);
    check_body_material(s, p.material, f + ".material");
  }
}

void validate_templates(const SceneConfig& s) {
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
}

void validate_clumps(const SceneConfig& s) {
  for (std::size_t i = 0; i < s.clumps.size(); ++i) {
    const std::string f = fmt::format("clumps[{}]", i);
    const SceneClump& c = s.clumps[i];
    if (c.template_index >= s.templates.size())
      throw InputError(f + ".template", fmt::format("template index {} must be < {} (the number of templates)",
                                                    c.template_index, s.templates.size()));
    check_body_material(s, c.material, f + ".material");
    require_finite(f + ".position", c.position);
    if (!c.orientation.coeffs().allFinite() || c.orientation.norm() < 1e-12)
      throw InputError(f + ".orientation", "must be a finite, non-zero quaternion [w, x, y, z] (it is normalised)");
    require_finite(f + ".velocity", c.velocity);
    require_finite(f + ".angular_velocity", c.angular_velocity);
  }
}

void validate_factories(const SceneConfig& s) {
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
    check_body_material(s, c.material, f + ".material");
    require_positive(f + ".mass_rate", c.mass_rate);
    require_positive(f + ".target_mass", c.target_mass);
    require_finite(f + ".velocity", c.velocity);
    core::require_in_range(f + ".update_steps", static_cast<long long>(s.factories[k].update_steps), 1LL,
                           1000000000LL);
    core::require_in_range(f + ".attempts_per_particle", static_cast<long long>(c.attempts_per_particle), 1LL,
                           1000000LL);
  }
}

void validate_walls(const SceneConfig& s) {
  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    const std::string f = fmt::format("walls[{}]", k);
    const dem::PlaneWall& w = s.walls[k];
    require_finite(f + ".point", w.point);
    require_finite(f + ".normal", w.normal);
    if (w.normal.norm() < 1e-12) throw InputError(f + ".normal", "must be a non-zero vector");
    check_material(s, w.material, f + ".material");
    require_finite(f + ".velocity", w.velocity);
    require_finite(f + ".angular_velocity", w.angular_velocity);
    require_finite(f + ".pivot", w.pivot);
    require_non_negative(f + ".radius", w.radius);
  }
}

void validate_meshes(const SceneConfig& s) {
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
    check_material(s, m.material, f + ".material");
    require_finite(f + ".translate", m.translate);
    require_finite(f + ".velocity", m.velocity);
    require_finite(f + ".angular_velocity", m.angular_velocity);
    if (m.pivot) require_finite(f + ".pivot", *m.pivot);
  }
}

void validate_periodic(const SceneConfig& s) {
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
}

// Gravity, the time step, the duration, the thread count and the scaling.
void validate_run(const SceneConfig& s) {
  require_finite("gravity", s.gravity);
  if (s.time_step.seconds.has_value() == s.time_step.rayleigh_fraction.has_value())
    throw InputError("time_step", "give exactly one of {\"seconds\": s} or {\"rayleigh_fraction\": f}");
  if (s.time_step.seconds) require_positive("time_step.seconds", *s.time_step.seconds);
  if (s.time_step.rayleigh_fraction) require_positive("time_step.rayleigh_fraction", *s.time_step.rayleigh_fraction);
  require_positive("duration", s.duration);
  core::require_in_range("threads", static_cast<long long>(s.threads), 0LL, 1024LL);
  dem::validate(s.scaling, "scaling");
}

void validate_outputs(const SceneConfig& s) {
  const SceneOutputs& o = s.outputs;
  if (o.directory.empty()) throw InputError("outputs.directory", "must not be empty");
  const bool any_output = o.vtk || o.energy_csv || o.contacts_csv || o.contact_pairs_csv;
  if (any_output && !o.interval)
    throw InputError("outputs.interval", "is required when vtk, energy_csv, contacts_csv or contact_pairs_csv is true");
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
}

}  // namespace

dem::System::BodyRef detail::scene_body(const SceneConfig& s, const std::string& name, const std::string& field) {
  using Kind = dem::System::BodyRef::Kind;
  const std::array<std::tuple<const char*, Kind, std::size_t>, 4> sections{{{"particles", Kind::particle, s.particles.size()},
                                                                            {"clumps", Kind::clump, s.clumps.size()},
                                                                            {"walls", Kind::wall, s.walls.size()},
                                                                            {"meshes", Kind::mesh, s.meshes.size()}}};
  for (const auto& [section, kind, count] : sections) {
    const std::string prefix = std::string(section) + "[";
    if (!name.starts_with(prefix) || !name.ends_with("]")) continue;
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - 1);
    if (digits.empty() || digits.size() > 9 || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      break;
    const std::size_t index = std::stoul(digits);
    if (index >= count)
      throw InputError(field, fmt::format("'{}': the scene has {} {}", name, count, section));
    return {kind, index};
  }
  throw InputError(field, fmt::format("'{}' names no body; write particles[i], clumps[k], walls[k] or meshes[k]", name));
}

namespace {

// Each allowed initial overlap: two distinct bodies, at least one of them a particle or clump, up_to > 0.
void validate_initial_overlaps(const SceneConfig& s) {
  using Kind = dem::System::BodyRef::Kind;
  for (std::size_t k = 0; k < s.initial_overlaps.size(); ++k) {
    const std::string f = fmt::format("initial_overlaps[{}]", k);
    const auto& o = s.initial_overlaps[k];
    const auto a = detail::scene_body(s, o.between[0], f + ".between[0]"), b = detail::scene_body(s, o.between[1], f + ".between[1]");
    if (a == b) throw InputError(f + ".between", "names the same body twice");
    const auto fixed = [](const dem::System::BodyRef& r) { return r.kind == Kind::wall || r.kind == Kind::mesh; };
    if (fixed(a) && fixed(b)) throw InputError(f + ".between", "walls and meshes never overlap-check each other: name a particle or clump");
    require_positive(f + ".up_to", o.up_to);
  }
}

// Each motion: a wall, a mesh or a fixed sphere, named once; segment times increasing, only the last open.
void validate_motions(const SceneConfig& s) {
  using Kind = dem::System::BodyRef::Kind;
  std::set<std::string> named;
  for (std::size_t k = 0; k < s.motions.size(); ++k) {
    const std::string f = fmt::format("motions[{}]", k);
    const SceneMotion& m = s.motions[k];
    const auto body = detail::scene_body(s, m.body, f + ".body");
    if (body.kind == Kind::clump || (body.kind == Kind::particle && !s.particles[body.index].fixed))
      throw InputError(f + ".body", fmt::format("'{}' is free: a motion drives a wall, a mesh or a fixed sphere", m.body));
    if (!named.insert(m.body).second) throw InputError(f + ".body", fmt::format("'{}' has a motion already", m.body));
    double previous = 0.0;
    for (std::size_t g = 0; g < m.segments.size(); ++g) {
      const double until = m.segments[g].until;
      const std::string gf = fmt::format("{}.segments[{}].until", f, g);
      if (std::isinf(until) && g + 1 < m.segments.size()) throw InputError(gf, "is required on every segment but the last");
      if (!(until > previous)) throw InputError(gf, fmt::format("value {} must be after the previous segment's end ({} s)", until, previous));
      previous = until;
    }
  }
  for (std::size_t k = 0; k < s.gravity_changes.size(); ++k) {
    const double at = s.gravity_changes[k].at, previous = k > 0 ? s.gravity_changes[k - 1].at : -1.0;
    if (!(at >= 0.0) || !(at > previous))
      throw InputError(fmt::format("gravity_changes[{}].at", k), fmt::format("value {} must be >= 0 and after the previous change", at));
  }
}

}  // namespace

void validate(const SceneConfig& s) {
  validate_materials(s);
  validate_interactions(s);
  validate_particles(s);
  validate_templates(s);
  validate_clumps(s);
  validate_factories(s);
  validate_walls(s);
  validate_meshes(s);
  validate_periodic(s);
  validate_initial_overlaps(s);
  validate_motions(s);
  validate_run(s);
  validate_outputs(s);
  if (s.particles.empty() && s.clumps.empty() && s.factories.empty())
    throw InputError("particles", "the scene has no particles, clumps or factories");
}

}  // namespace demcal::io
