// A scene's canonical JSON (to_json, every key written) and its content hash.
#include "demcal/core/parameter_set.hpp"
#include "demcal/io/scene.hpp"
#include "scene_internal.hpp"

namespace demcal::io {

using dem::Vec3;
using detail::axis_names;
using nlohmann::json;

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
    j["materials"].push_back(m.rigid() ? json{{"name", m.name}, {"rigid", true}}
                                       : json{{"name", m.name}, {"shear_modulus", m.shear_modulus}, {"poisson_ratio", m.poisson_ratio}, {"density", m.density}});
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
  // These three are written only when the scene has some, so the canonical form (and scene_hash) of
  // other scenes is unchanged.
  for (const auto& m : s.motions) {
    json segments = json::array();
    for (const auto& g : m.segments) {
      json e{{"velocity", vec(g.velocity)}, {"angular_velocity", vec(g.angular_velocity)}};
      if (!std::isinf(g.until)) e["until"] = g.until;
      segments.push_back(e);
    }
    j["motions"].push_back({{"body", m.body}, {"segments", segments}});
  }
  for (const auto& c : s.gravity_changes) j["gravity_changes"].push_back({{"at", c.at}, {"gravity", vec(c.gravity)}});
  for (const auto& o : s.initial_overlaps) j["initial_overlaps"].push_back({{"between", {o.between[0], o.between[1]}}, {"up_to", o.up_to}});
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
         {"vtk_format", s.outputs.vtk_format == VtkFormat::ascii ? "ascii" : "binary"},
         {"energy_csv", s.outputs.energy_csv},
         {"contacts_csv", s.outputs.contacts_csv},
         {"contact_pairs_csv", s.outputs.contact_pairs_csv},
         {"tracked_particles", s.outputs.tracked_particles},
         {"tracked_clumps", s.outputs.tracked_clumps}};
  if (s.outputs.interval) o["interval"] = *s.outputs.interval;
  if (s.outputs.wall_quad_size) o["wall_quad_size"] = *s.outputs.wall_quad_size;
  j["outputs"] = o;
  return j;
}

std::string scene_hash(const SceneConfig& s) { return core::content_hash(to_json(s).dump()); }

}  // namespace demcal::io
