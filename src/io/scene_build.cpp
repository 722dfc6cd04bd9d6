// Building a scene: SceneConfig -> dem::System with its walls, meshes, particles, clumps and factories, and the time step.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>
#include <fmt/format.h>
#include <limits>

#include "demcal/core/error.hpp"
#include "demcal/dem/time_step.hpp"
#include "demcal/io/scene.hpp"
#include "scene_internal.hpp"

namespace demcal::io {

using core::InputError;
using dem::Vec3;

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
  // The overlaps the scene allows, by pair of bodies (either order), each up to its stated depth.
  std::vector<std::tuple<dem::System::BodyRef, dem::System::BodyRef, double>> allowed;
  for (std::size_t k = 0; k < s.initial_overlaps.size(); ++k) {
    const auto& o = s.initial_overlaps[k];
    const std::string f = fmt::format("initial_overlaps[{}].between", k);
    allowed.emplace_back(detail::scene_body(s, o.between[0], f + "[0]"), detail::scene_body(s, o.between[1], f + "[1]"), o.up_to);
  }
  const auto meant = [&](const dem::System::BodyRef& a, const dem::System::BodyRef& b, double overlap) {
    return std::any_of(allowed.begin(), allowed.end(), [&](const auto& e) {
      const auto& [p, q, up_to] = e;
      return ((p == a && q == b) || (p == b && q == a)) && overlap <= up_to;
    });
  };
  try {
    sys.check_no_overlaps(meant);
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
