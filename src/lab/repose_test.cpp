#include "demcal/lab/repose_test.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <numbers>

#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/dem/factory.hpp"
#include "demcal/dem/mesh_shapes.hpp"
#include "demcal/dem/scaling.hpp"
#include "demcal/dem/system.hpp"
#include "demcal/dem/time_step.hpp"
#include "demcal/lab/heap_render.hpp"
#include "demcal/lab/effects.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/snapshot.hpp"

namespace demcal::lab {

using core::InputError;
using nlohmann::json;

namespace {

constexpr std::size_t powder_id = 0, steel_id = 1;
constexpr double deg = 180.0 / std::numbers::pi;  // degrees per radian, for diagnostics and messages

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

void require_positive(const std::string& field, double v) {
  if (!std::isfinite(v) || v <= 0) throw InputError(field, fmt::format("value {} must be finite and > 0", v));
}

void validate_pour(const ReposePourSettings& p, const std::string& f) {
  require_positive(f + ".powder_mass", p.powder_mass);
  require_positive(f + ".mass_rate", p.mass_rate);
  require_positive(f + ".time_limit", p.time_limit);
  if (p.powder_mass / p.mass_rate >= p.time_limit)
    throw InputError(f + ".time_limit",
                     fmt::format("value {} s leaves no time to settle: pouring {} kg at {} kg/s takes {} s",
                                 p.time_limit, p.powder_mass, p.mass_rate, p.powder_mass / p.mass_rate));
}

// Least-squares slope dy/dt of the samples with t ≥ t_end − span (units of y per second); NaN for fewer than 3.
double slope_over_tail(const std::vector<double>& t, const std::vector<double>& y, double t_end, double span) {
  double n = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < t_end - span) continue;
    const double u = t[k] - t_end;  // centred near the samples, for conditioning
    n += 1;
    st += u;
    sy += y[k];
    stt += u * u;
    sty += u * y[k];
  }
  const double d = n * stt - st * st;
  return n >= 3 && d > 0 ? (n * sty - st * sy) / d : std::nan("");
}

std::string_view keyword(SurfaceProfile p) {
  switch (p) {
    case SurfaceProfile::highest_per_radial_bin: return "highest_per_radial_bin";
    case SurfaceProfile::outermost_per_height_band: return "outermost_per_height_band";
    case SurfaceProfile::exposed_top: break;
  }
  return "exposed_top";
}

}  // namespace

void ReposeTestConfig::validate() const {
  const auto& g = geometry;
  require_positive("repose.geometry.funnel_outlet_diameter", g.funnel_outlet_diameter);
  require_positive("repose.geometry.nozzle_height", g.nozzle_height);
  require_positive("repose.geometry.base_plate_diameter", g.base_plate_diameter);
  require_positive("repose.particle_diameter", particle_diameter);
  core::require_in_range("repose.scaling_factor", scaling_factor, 1.0, 100.0);
  if (!std::isfinite(radius_spread) || radius_spread < 0 || radius_spread >= 0.5)
    throw InputError("repose.radius_spread", fmt::format("value {} must be in [0, 0.5)", radius_spread));
  validate_pour(quick, "repose.quick");
  validate_pour(paper, "repose.paper");
  const double r_max = simulated_radius() * (1 + radius_spread);
  // The release box is inscribed in the outlet circle and holds whole spheres.
  const double half_side = 0.5 * g.funnel_outlet_diameter / std::numbers::sqrt2 - r_max;
  if (half_side <= 0)
    throw InputError("repose.geometry.funnel_outlet_diameter",
                     fmt::format("value {} m is too narrow for the simulated particles (radius up to {} m, h = {})",
                                 g.funnel_outlet_diameter, r_max, scaling_factor));
  if (!std::isfinite(release_height_diameters) || release_height_diameters < 1)
    throw InputError("repose.release_height_diameters",
                     fmt::format("value {} must be >= 1 (the release box must hold a particle)", release_height_diameters));
  if (!std::isfinite(release_speed) || release_speed < 0)
    throw InputError("repose.release_speed", fmt::format("value {} m/s must be finite and >= 0", release_speed));
  if (!std::isfinite(catch_floor_depth) || catch_floor_depth < 2 * r_max)
    throw InputError("repose.catch_floor_depth",
                     fmt::format("value {} m must be at least one particle diameter ({} m) so that particles on the "
                                 "catch floor lie below the plate and out of the measurement",
                                 catch_floor_depth, 2 * r_max));
  require_positive("repose.rest_kinetic_energy", rest_kinetic_energy);
  require_positive("repose.check_interval", check_interval);
  if (!std::isfinite(rest_angle_window) || rest_angle_window < 0)
    throw InputError("repose.rest_angle_window", fmt::format("value {} s must be >= 0 (0: stop by kinetic energy only)", rest_angle_window));
  core::require_in_range("repose.rest_angle_tolerance", rest_angle_tolerance, 1e-6, 0.2);
  core::require_in_range("repose.measurement.sectors", static_cast<long long>(measurement.sectors), 1LL, 360LL);
  if (!(measurement.fit_low >= 0 && measurement.fit_low < measurement.fit_high && measurement.fit_high <= 1))
    throw InputError("repose.measurement.fit_low",
                     fmt::format("fit band [{}, {}] must satisfy 0 <= fit_low < fit_high <= 1", measurement.fit_low,
                                 measurement.fit_high));
  if (!std::isfinite(measurement.bin_width) || measurement.bin_width < 0)
    throw InputError("repose.measurement.bin_width", fmt::format("value {} m must be >= 0", measurement.bin_width));
  core::require_in_range("repose.threads", static_cast<long long>(threads), 0LL, 1024LL);
  core::require_in_range("repose.skin_fraction", skin_fraction, 0.01, 2.0);
  core::require_in_range("repose.time_step_fraction", time_step_fraction, 0.01, 0.5);
}

ReposeTestConfig paper_repose_config(const std::string& geometry_path) {
  ReposeTestConfig c;
  c.geometry = read_repose_geometry(geometry_path);
  return c;
}

ReposeTest::ReposeTest(ReposeTestConfig config) : config_(std::move(config)) { config_.validate(); }

std::vector<std::string> ReposeTest::factors() const {
  std::vector<std::string> f;
  append_unique(f, material_parameter_names("powder"));
  append_unique(f, material_parameter_names("steel"));
  append_unique(f, pair_parameter_names("powder", "powder", true));
  append_unique(f, pair_parameter_names("powder", "steel", false));
  return f;
}

std::vector<std::string> ReposeTest::optional_factors() const {
  return effect_parameter_names({"powder", "steel"}, {{"powder", "powder"}, {"powder", "steel"}});
}

std::uint64_t ReposeTest::factory_seed(std::uint64_t run_seed) {
  // Mixed with a constant of this test so that two tests run with the same seed draw different streams.
  return splitmix64(run_seed ^ 0x7265706f73650000ull);  // "repose"
}

Responses ReposeTest::evaluate(const core::ParameterSet& params, const std::vector<double>&,
                               const RunOptions& options) const {
  const auto wall_start = std::chrono::steady_clock::now();
  const auto& c = config_;
  const bool quick = options.profile == "quick";
  const auto& pour = c.pour(options.profile);

  // Steel is never softened: the time step is set by the powder particles alone, and a stiff plate is
  // what the powder really meets.
  const dem::Material powder = material_from(params, "powder", quick);
  const dem::Material steel = material_from(params, "steel", false);
  dem::ParticleScaling scaling;
  scaling.factor = c.scaling_factor;  // γ kept: the paper calibrates the surface energy at the scaled size
  const auto type_a = c.type_a_explicit ? dem::RollingModel::constant_torque_explicit : dem::RollingModel::constant_torque;
  const dem::PairParams pp = scaling.pair(pair_from(params, "powder", "powder", true, type_a));
  const dem::PairParams ps = scaling.pair(pair_from(params, "powder", "steel", false, type_a));

  dem::InteractionTable table({powder, steel});
  table.set_pair(powder_id, powder_id, pp);
  table.set_pair(powder_id, steel_id, ps);
  table.set_pair(steel_id, steel_id, ps);  // walls never touch each other; set so the table is complete

  dem::SystemOptions so;
  so.threads = c.threads;
  so.skin_fraction = c.skin_fraction;
  // Drag acts on the simulated (coarse-grained) particles as they are: it does not scale like the
  // contact forces, so a scaled pour feels less air than the real powder (see the airflow issue).
  so.air = air_drag_from(params);
  dem::System sys(table, so);
  sys.set_scaling(scaling);

  const double r = c.simulated_radius();
  const double r_min = r * (1 - c.radius_spread), r_max = r * (1 + c.radius_spread);
  // The system has no particles yet, so the step comes from the smallest particle the factory can make.
  const double t_rayleigh = dem::rayleigh_time(r_min, powder);
  const double dt = c.time_step_fraction * t_rayleigh;
  sys.set_time_step(dt);
  // As many parcels as the pour's mass in the smallest ones, for the whole time limit.
  const double smallest_parcel = powder.density * 4.0 / 3.0 * std::numbers::pi * r_min * r_min * r_min;
  require_affordable("repose", pour.time_limit, dt, pour.powder_mass / smallest_parcel, options);

  const double plate_radius = 0.5 * c.geometry.base_plate_diameter;
  dem::PlaneWall plate;
  plate.point = dem::Vec3::Zero();
  plate.normal = dem::Vec3::UnitZ();
  plate.material = steel_id;
  plate.radius = plate_radius;
  sys.add_wall(plate);
  // Unbounded: whatever falls off the plate stops here instead of falling forever (which would also
  // stretch the neighbour grid). It lies below the plate plane, so the measurement never sees it.
  dem::PlaneWall floor = plate;
  floor.point = dem::Vec3(0, 0, -c.catch_floor_depth);
  floor.radius = 0;
  sys.add_wall(floor);

  // Without the funnel, the stream leaving it: a box inscribed in the outlet circle, just above the
  // outlet. With it, the powder is generated in a box inscribed in the cone just below its rim and
  // flows through the cone (steel, a frustum mesh) and out of the outlet.
  dem::FactoryConfig fc;
  const double box_height = c.release_height_diameters * 2 * r;
  const double funnel_top = c.geometry.nozzle_height + c.geometry.funnel_height;
  const double z0 = c.simulate_funnel ? funnel_top - box_height - r_max : c.geometry.nozzle_height + r_max;
  // Cone radius at the box's bottom (the outlet radius without the funnel).
  const double box_radius = c.simulate_funnel
                                ? 0.5 * c.geometry.funnel_outlet_diameter +
                                      0.5 * (c.geometry.funnel_top_diameter - c.geometry.funnel_outlet_diameter) *
                                          (z0 - c.geometry.nozzle_height) / c.geometry.funnel_height
                                : 0.5 * c.geometry.funnel_outlet_diameter;
  const double half_side = box_radius / std::numbers::sqrt2 - r_max;
  fc.region_lo = dem::Vec3(-half_side, -half_side, z0);
  fc.region_hi = dem::Vec3(half_side, half_side, z0 + box_height);
  // Facets about as tall as they are wide at the rim, so that the mesh's search grid hands each
  // particle a few triangles rather than the whole cone's length.
  if (c.simulate_funnel)
    sys.add_mesh(dem::MeshWall{dem::frustum_mesh(0.5 * c.geometry.funnel_outlet_diameter, 0.5 * c.geometry.funnel_top_diameter,
                                                 c.geometry.nozzle_height, funnel_top, 64, 16),
                               steel_id});
  // What belongs to the heap: on or above the plate, within its radius, and below the outlet (not
  // still in the funnel).
  const double heap_ceiling = c.simulate_funnel ? c.geometry.nozzle_height : std::numeric_limits<double>::infinity();
  auto on_heap = [&](const dem::Vec3& x) {
    return x.z() >= 0 && x.z() < heap_ceiling && std::hypot(x.x(), x.y()) <= plate_radius;
  };
  fc.radius_min = r_min;
  fc.radius_max = r_max;
  fc.material = powder_id;
  fc.mass_rate = pour.mass_rate;
  fc.target_mass = pour.powder_mass;
  fc.velocity = dem::Vec3(0, 0, -c.release_speed);
  fc.seed = factory_seed(options.seed);
  dem::ParticleFactory factory(fc, sys);

  // Mean translational kinetic energy of the particles that can still shape the heap: centre above
  // the plate plane and within its radius (those in flight over it included). Rotation is left out:
  // the constant rolling torque (type A) makes resting particles' spins flip sign every few steps,
  // a jitter of order μr·|Fn|·R·Δt/I that moves nothing but would keep a total-energy test from
  // ever seeing rest. The rotational part is still reported.
  double last_rotational = 0;
  auto heap_kinetic_energy = [&](std::size_t& count) {
    double e = 0, e_rot = 0;
    count = 0;
    for (std::size_t i = 0; i < sys.size(); ++i) {
      if (!on_heap(sys.position(i))) continue;
      const double m = sys.mass(i), ri = sys.radius(i);
      e += 0.5 * m * sys.velocity(i).squaredNorm();
      e_rot += 0.5 * 0.4 * m * ri * ri * sys.angular_velocity(i).squaredNorm();
      ++count;
    }
    last_rotational = count > 0 ? e_rot / static_cast<double>(count) : 0.0;
    return count > 0 ? e / static_cast<double>(count) : 0.0;
  };

  // The plate stands on a pedestal, as on a real tester: its side is a cylinder mesh from the plate
  // top down to the catch floor, so a particle at the rim meets the plate's edge (the mesh's top edge)
  // and one that falls off slides down the side instead of passing under the one-sided disc.
  sys.add_mesh(dem::MeshWall{dem::frustum_mesh(plate_radius, plate_radius, -c.catch_floor_depth, 0.0, 96), steel_id});

  ReposeOptions mo = c.measurement;
  mo.centre = Eigen::Vector2d::Zero();
  mo.base_z = 0;
  mo.plate_radius = plate_radius;
  Eigen::MatrixX3d positions;
  Eigen::VectorXd radii;
  double funnel_mass = 0;  // still in the funnel (or above the outlet)
  auto collect_heap = [&] {
    std::vector<std::size_t> heap;
    funnel_mass = 0;
    for (std::size_t i = 0; i < sys.size(); ++i) {
      if (on_heap(sys.position(i))) heap.push_back(i);
      if (sys.position(i).z() >= heap_ceiling) funnel_mass += sys.mass(i);
    }
    positions.resize(static_cast<Eigen::Index>(heap.size()), 3);
    radii.resize(static_cast<Eigen::Index>(heap.size()));
    for (std::size_t k = 0; k < heap.size(); ++k) {
      positions.row(static_cast<Eigen::Index>(k)) = sys.position(heap[k]).transpose();
      radii[static_cast<Eigen::Index>(k)] = sys.radius(heap[k]);
    }
  };

  const long check_steps = std::max(1L, std::lround(c.check_interval / dt));
  std::string stop_reason;
  double last_ke = 0;
  std::size_t last_count = 0;
  long steps = 0;
  // After the pour, the angle the measurement reads at each check: the run may stop once it has moved
  // less than rest_angle_tolerance over rest_angle_window, long before the last particles' jiggle dies.
  std::vector<double> settle_times, settle_angles;
  auto angle_settled = [&] {
    collect_heap();
    try {
      settle_angles.push_back(measure_repose_angle(positions, radii, mo).mean_angle);
    } catch (const InputError&) {
      return false;  // no measurable heap yet
    }
    settle_times.push_back(sys.time());
    if (c.rest_angle_window <= 0) return false;
    const double t0 = sys.time() - c.rest_angle_window;
    if (settle_times.front() > t0) return false;
    double lo = INFINITY, hi = -INFINITY;
    for (std::size_t k = settle_times.size(); k-- > 0 && settle_times[k] >= t0;) {
      lo = std::min(lo, settle_angles[k]);
      hi = std::max(hi, settle_angles[k]);
    }
    return hi - lo <= c.rest_angle_tolerance;
  };
  while (true) {
    factory.update(sys);
    sys.step();
    ++steps;
    if (steps % check_steps != 0) continue;
    last_ke = heap_kinetic_energy(last_count);
    if (c.progress) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
      std::fprintf(stderr, "repose: t = %.3f s, %zu particles (%zu over the plate), KE/particle %.3g J, wall %.1f s\n",
                   sys.time(), sys.size(), last_count, last_ke, wall);
    }
    if (factory.done() && last_count > 0 && last_ke < c.rest_kinetic_energy) {
      stop_reason = fmt::format("at rest: KE per particle {:.3g} J below {:.3g} J", last_ke, c.rest_kinetic_energy);
      break;
    }
    if (factory.done() && last_count > 0 && angle_settled()) {
      stop_reason = fmt::format("angle settled: moved {:.3g} deg or less over the last {} s (KE per particle {:.3g} J)",
                                c.rest_angle_tolerance * deg, c.rest_angle_window, last_ke);
      break;
    }
    if (sys.time() >= pour.time_limit) {
      stop_reason = fmt::format("time limit {} s (KE per particle {:.3g} J, rest threshold {:.3g} J{})", pour.time_limit,
                                last_ke, c.rest_kinetic_energy, factory.done() ? "" : "; pouring not finished");
      break;
    }
  }
  collect_heap();
  // How fast the angle still moved when the run stopped: a heap under constant-torque rolling friction
  // creeps for seconds after its kinetic energy is small.
  const double creep = slope_over_tail(settle_times, settle_angles, sys.time(), 0.1);
  ReposeMeasurement m;
  try {
    m = measure_repose_angle(positions, radii, mo);
  } catch (const InputError& e) {
    // Say what the run produced, so a heap too small (or a tower) can be told from a bad option.
    double top = 0;
    for (Eigen::Index i = 0; i < positions.rows(); ++i) top = std::max(top, positions(i, 2) + radii[i]);
    throw InputError("repose.measurement",
                     fmt::format("the heap could not be measured ({} particles on the plate, top {:.4g} m above it, "
                                 "{:.3g} g left in the funnel, {}): {}",
                                 positions.rows(), top, funnel_mass * 1e3, stop_reason, e.what()));
  }

  // The four-silhouette reading of the same heap, for comparison with image-based protocols; a heap
  // too small for four sectors reports null rather than failing the run.
  json silhouette = nullptr;
  try {
    ReposeOptions so4 = silhouette_measurement();
    so4.plate_radius = plate_radius;
    silhouette = measure_repose_angle(positions, radii, so4).mean_angle * deg;
  } catch (const InputError&) {
  }

  std::string png = c.png_path;
  if (png.empty() && !options.vtk_dir.empty()) {
    std::filesystem::create_directories(options.vtk_dir);
    png = (std::filesystem::path(options.vtk_dir) / "repose_side_view.png").string();
  }
  if (!png.empty()) {
    write_png(render_heap_side_view(positions, radii, m).image, png);  // the heap only, as a photo shows it
  }
  write_snapshot(options.vtk_dir, "repose_heap", sys);  // the whole scene, funnel and pedestal included

  Responses out;
  out.values.push_back({"repose_angle", m.mean_angle, "rad"});
  json sectors = json::array();
  for (const auto& s : m.sectors) sectors.push_back(s.angle);
  const double wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  out.diagnostics = json{
      {"test", name()},
      {"profile", options.profile},
      {"seed", options.seed},
      {"factory_seed", fc.seed},
      {"scaling", scaling.describe()},
      {"scaling_factor", c.scaling_factor},
      {"particle_radius", r},
      {"particle_count", sys.size()},
      {"particles_on_plate", m.particles_used},
      {"powder_mass_inserted", factory.inserted_mass()},
      {"powder_shear_modulus", powder.shear_modulus},
      {"powder_powder_normal_model", std::string(dem::keyword(pp.normal))},
      {"powder_powder_rolling_model", std::string(dem::keyword(pp.rolling))},
      {"simulated_time", sys.time()},
      {"steps", steps},
      {"wall_time", wall_time},
      {"time_step", dt},
      {"rayleigh_time", t_rayleigh},
      {"rayleigh_fraction", c.time_step_fraction},
      {"stop_reason", stop_reason},
      {"kinetic_energy_per_particle", last_ke},
      {"rotational_energy_per_particle", last_rotational},
      {"repose_angle_deg", m.mean_angle * deg},
      {"sd_angle", m.sd_angle},
      {"sd_angle_deg", m.sd_angle * deg},
      {"sector_angles", sectors},
      {"angle_rate_at_stop_deg_per_s", std::isfinite(creep) ? json(creep * deg) : json(nullptr)},
      {"settle_times", settle_times},
      {"settle_angles_deg", [&] {
         std::vector<double> d;
         for (double a : settle_angles) d.push_back(a * deg);
         return d;
       }()},
      {"surface_profile", std::string(keyword(m.options.profile))},
      {"fit_points", m.sectors.front().fit_points},
      {"heap_axis", {m.axis.x(), m.axis.y()}},
      {"silhouette_angle_deg", silhouette},
      {"heap_height", m.heap_height},
      {"base_radius", m.base_radius},
      {"footprint_radius", m.footprint_radius},
      {"neighbour_rebuilds", sys.neighbour_rebuilds()},
      {"funnel", c.simulate_funnel ? "simulated (steel cone)" : "not simulated: released at the outlet"},
  };
  if (c.simulate_funnel) {
    out.diagnostics["powder_mass_in_funnel"] = funnel_mass;
    if (funnel_mass > 0.05 * factory.inserted_mass())
      out.diagnostics["warning"] = fmt::format("{:.0f} % of the powder is still in the funnel (arching or a slow "
                                               "outflow): the heap is smaller than the pour",
                                               100 * funnel_mass / factory.inserted_mass());
  }
  if (std::isfinite(creep) && std::abs(creep * deg) > 1.0)
    out.diagnostics["warning_creep"] = fmt::format(
        "the heap's angle was still changing at {:.2g} deg/s when the run stopped ({}): the angle depends on when the "
        "run stops; see experiments/test-precision/README.md", creep * deg, stop_reason);
  if (!png.empty()) out.diagnostics["png"] = png;
  return out;
}

namespace {

using core::get_as;

void pour_from_json(const json& j, ReposePourSettings& p, const std::string& f) {
  if (!j.is_object()) throw InputError(f, "must be an object {powder_mass, mass_rate, time_limit}");
  for (const auto& [key, v] : j.items()) {
    if (key == "powder_mass") p.powder_mass = get_as<double>(v, f + "." + key);
    else if (key == "mass_rate") p.mass_rate = get_as<double>(v, f + "." + key);
    else if (key == "time_limit") p.time_limit = get_as<double>(v, f + "." + key);
    else throw InputError(f + "." + key, "unknown key; allowed keys: powder_mass, mass_rate, time_limit");
  }
}

void measurement_from_json(const json& j, ReposeOptions& o, const std::string& f) {
  if (!j.is_object()) throw InputError(f, "must be an object");
  for (const auto& [key, v] : j.items()) {
    const std::string fk = f + "." + key;
    if (key == "sectors") o.sectors = get_as<int>(v, fk);
    else if (key == "fit_low") o.fit_low = get_as<double>(v, fk);
    else if (key == "fit_high") o.fit_high = get_as<double>(v, fk);
    else if (key == "bin_width") o.bin_width = get_as<double>(v, fk);
    else if (key == "fit_axis") o.fit_axis = get_as<bool>(v, fk);
    else if (key == "surface_profile") {
      const auto s = get_as<std::string>(v, fk);
      if (s == "exposed_top") o.profile = SurfaceProfile::exposed_top;
      else if (s == "highest_per_radial_bin") o.profile = SurfaceProfile::highest_per_radial_bin;
      else if (s == "outermost_per_height_band") o.profile = SurfaceProfile::outermost_per_height_band;
      else throw InputError(fk, "'" + s + "' is not one of exposed_top, highest_per_radial_bin, outermost_per_height_band");
    } else
      throw InputError(fk, "unknown key; allowed keys: sectors, fit_low, fit_high, surface_profile, bin_width, fit_axis");
  }
}

}  // namespace

void from_json(const json& j, ReposeTestConfig& c) {
  if (!j.is_object()) throw InputError("repose", "must be a JSON object");
  if (!j.contains("geometry"))
    throw InputError("repose.geometry", "is required: a path to a repose-geometry file or its object inline");
  ReposeTestConfig r;
  for (const auto& [key, v] : j.items()) {
    const std::string f = "repose." + key;
    if (key == "geometry") {
      if (v.is_string()) r.geometry = read_repose_geometry(v.get<std::string>());
      else if (v.is_object()) r.geometry = repose_geometry_from_json(v);
      else throw InputError(f, fmt::format("must be a path or an object, not {}", v.type_name()));
    } else if (key == "particle_diameter") r.particle_diameter = get_as<double>(v, f);
    else if (key == "scaling_factor") r.scaling_factor = get_as<double>(v, f);
    else if (key == "radius_spread") r.radius_spread = get_as<double>(v, f);
    else if (key == "quick") pour_from_json(v, r.quick, f);
    else if (key == "paper") pour_from_json(v, r.paper, f);
    else if (key == "release_height_diameters") r.release_height_diameters = get_as<double>(v, f);
    else if (key == "release_speed") r.release_speed = get_as<double>(v, f);
    else if (key == "catch_floor_depth") r.catch_floor_depth = get_as<double>(v, f);
    else if (key == "rest_kinetic_energy") r.rest_kinetic_energy = get_as<double>(v, f);
    else if (key == "check_interval") r.check_interval = get_as<double>(v, f);
    else if (key == "skin_fraction") r.skin_fraction = get_as<double>(v, f);
    else if (key == "time_step_fraction") r.time_step_fraction = get_as<double>(v, f);
    else if (key == "type_a") {
      const auto form = get_as<std::string>(v, f);
      if (form != "implicit" && form != "explicit") throw InputError(f, "'" + form + "': allowed values are implicit, explicit");
      r.type_a_explicit = form == "explicit";
    }
    else if (key == "rest_angle_window") r.rest_angle_window = get_as<double>(v, f);
    else if (key == "rest_angle_tolerance") r.rest_angle_tolerance = get_as<double>(v, f);
    else if (key == "simulate_funnel") r.simulate_funnel = get_as<bool>(v, f);
    else if (key == "measurement") measurement_from_json(v, r.measurement, f);
    else if (key == "png_path") r.png_path = get_as<std::string>(v, f);
    else if (key == "progress") r.progress = get_as<bool>(v, f);
    else if (key == "threads") r.threads = get_as<int>(v, f);
    else
      throw InputError(f, "unknown key; allowed keys: geometry, particle_diameter, scaling_factor, radius_spread, "
                          "quick, paper, release_height_diameters, release_speed, catch_floor_depth, "
                          "rest_kinetic_energy, check_interval, skin_fraction, time_step_fraction, type_a, rest_angle_window, rest_angle_tolerance, simulate_funnel, measurement, png_path, progress, threads");
  }
  r.validate();
  c = std::move(r);
}

void to_json(json& j, const ReposeTestConfig& c) {
  auto pour = [](const ReposePourSettings& p) {
    return json{{"powder_mass", p.powder_mass}, {"mass_rate", p.mass_rate}, {"time_limit", p.time_limit}};
  };
  j = json{{"geometry", repose_geometry_to_json(c.geometry)},
           {"particle_diameter", c.particle_diameter},
           {"scaling_factor", c.scaling_factor},
           {"radius_spread", c.radius_spread},
           {"quick", pour(c.quick)},
           {"paper", pour(c.paper)},
           {"release_height_diameters", c.release_height_diameters},
           {"release_speed", c.release_speed},
           {"catch_floor_depth", c.catch_floor_depth},
           {"rest_kinetic_energy", c.rest_kinetic_energy},
           {"check_interval", c.check_interval},
           {"skin_fraction", c.skin_fraction},
           {"time_step_fraction", c.time_step_fraction},
           {"type_a", c.type_a_explicit ? "explicit" : "implicit"},
           {"rest_angle_window", c.rest_angle_window},
           {"rest_angle_tolerance", c.rest_angle_tolerance},
           {"simulate_funnel", c.simulate_funnel},
           {"measurement",
            {{"sectors", c.measurement.sectors},
             {"fit_low", c.measurement.fit_low},
             {"fit_high", c.measurement.fit_high},
             {"surface_profile", std::string(keyword(c.measurement.profile))},
             {"bin_width", c.measurement.bin_width},
             {"fit_axis", c.measurement.fit_axis}}},
           {"png_path", c.png_path},
           {"progress", c.progress},
           {"threads", c.threads}};
}

}  // namespace demcal::lab
