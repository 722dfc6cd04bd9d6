#include "demcal/io/scene_run.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>

#include "demcal/core/error.hpp"
#include "demcal/core/parameter_set.hpp"
#include "demcal/core/version.hpp"
#include "demcal/io/scene_motion.hpp"
#include "demcal/io/vtk_output.hpp"

namespace demcal::io {

using core::InputError;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

void write_json(const fs::path& file, const json& j) {
  std::ofstream out(file);
  if (!out) throw InputError(file.string(), "cannot create the output file");
  out << j.dump(2) << "\n";
  if (!out) throw InputError(file.string(), "writing the output file failed");
}

// The cost bound of a scene: its particles at the start plus what every factory can insert (its
// target mass in spheres of radius_min), for every step of the duration.
void require_affordable_scene(const SceneConfig& config, const Scene& scene, double limit) {
  double particles = static_cast<double>(scene.system.size());
  for (std::size_t k = 0; k < config.factories.size(); ++k) {
    const dem::FactoryConfig& f = config.factories[k].config;
    const double r = f.radius_min * config.scaling.factor, rho = config.materials[f.material].density;
    particles += f.target_mass / (rho * 4.0 / 3.0 * std::numbers::pi * r * r * r);
  }
  lab::require_affordable("scene (its factories at their full target mass)", config.duration, scene.system.time_step(), particles, limit,
                          "duration");
}

}  // namespace

SceneRunSummary run_scene(const SceneConfig& config, const SceneRunOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  const auto wall_seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  };
  Scene scene = build_scene(config);
  dem::System& sys = scene.system;
  const double dt = sys.time_step();
  require_affordable_scene(config, scene, options.max_particle_steps);
  const long total_steps = static_cast<long>(std::ceil(config.duration / dt - 1e-9));
  const SceneOutputs& o = config.outputs;

  SceneRunSummary summary;
  summary.time_step = dt;
  summary.rayleigh_time = scene.rayleigh_time;
  summary.output_directory = options.output_directory.empty() ? o.directory : options.output_directory;
  const fs::path dir(summary.output_directory);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError("outputs.directory", fmt::format("cannot create '{}': {}", dir.string(), ec.message()));

  // run.json first, so the seeds and the scene are on disk even if the run stops part way.
  json run{{"demcal_version", demcal::version},
           {"scene_file", options.scene_file},
           {"scene_hash", scene_hash(config)},
           {"seed", config.seed},
           {"factory_seeds", json::array()},
           {"time_step", dt},
           {"rayleigh_time", scene.rayleigh_time},
           {"time_step_fraction_of_rayleigh", dt / scene.rayleigh_time},
           {"total_steps", total_steps},
           {"threads", config.threads},
           {"scaling", sys.scaling().describe()},
           {"status", "running"},
           {"scene", to_json(config)}};
  for (const auto& f : config.factories) run["factory_seeds"].push_back(f.config.seed);
  // The canonical scene names its STL files only; their bytes are recorded so a changed mesh shows.
  run["mesh_files"] = json::array();
  for (const auto& file : scene.mesh_files) {
    std::ifstream in(file, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    run["mesh_files"].push_back({{"file", file}, {"hash", core::content_hash(bytes.str())}});
  }
  run["clumps"] = sys.body_count();
  // Each clump as built (scaled): mass, principal moments and axes, so a user can check a template's
  // inertia against a CAD model or a hand computation without reading the kernel.
  run["clump_bodies"] = json::array();
  for (std::size_t b = 0; b < sys.body_count(); ++b) {
    const Eigen::Matrix3d axes = sys.body_orientation(b).toRotationMatrix();  // columns: principal axes in the world frame
    const dem::Vec3 moments = sys.body_principal_inertia(b);
    json a = json::array();
    for (int k = 0; k < 3; ++k) a.push_back({axes(0, k), axes(1, k), axes(2, k)});
    run["clump_bodies"].push_back({{"mass_kg", sys.body_mass(b)},
                                   {"principal_moments_kg_m2", {moments.x(), moments.y(), moments.z()}},
                                   {"principal_axes_world", a},
                                   {"centre_of_mass_m", {sys.body_position(b).x(), sys.body_position(b).y(), sys.body_position(b).z()}}});
  }
  if (!options.scene_file.empty()) {
    std::ifstream in(options.scene_file, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    if (in) run["scene_file_hash"] = core::content_hash(text.str());
  }
  write_json(dir / "run.json", run);
  summary.files.push_back("run.json");

  std::optional<PvdCollection> particles_pvd, walls_pvd, meshes_pvd;
  std::unique_ptr<EnergyCsv> energy;
  std::unique_ptr<ContactsCsv> contacts;
  std::unique_ptr<ContactPairsCsv> contact_pairs;
  if (o.vtk) {
    particles_pvd.emplace((dir / "particles.pvd").string());
    summary.files.push_back("particles.pvd");
    if (o.wall_quad_size && sys.wall_count() > 0) {
      walls_pvd.emplace((dir / "walls.pvd").string());
      summary.files.push_back("walls.pvd");
    }
    if (sys.mesh_count() > 0) {
      meshes_pvd.emplace((dir / "meshes.pvd").string());
      summary.files.push_back("meshes.pvd");
    }
  }
  if (o.energy_csv) {
    // Clump k of the scene is body k of the system (clumps are its only bodies).
    energy = std::make_unique<EnergyCsv>((dir / "energy.csv").string(), o.tracked_particles, sys, o.tracked_clumps);
    summary.files.push_back("energy.csv");
  }
  if (o.contacts_csv) {
    contacts = std::make_unique<ContactsCsv>((dir / "contacts.csv").string(), sys);
    summary.files.push_back("contacts.csv");
  }
  if (o.contact_pairs_csv) {
    contact_pairs = std::make_unique<ContactPairsCsv>((dir / "contact_pairs.csv").string());
    summary.files.push_back("contact_pairs.csv");
  }

  long step = 0;
  const auto write_outputs = [&] {
    if (particles_pvd) {
      const std::string name = fmt::format("particles_{:06d}.vtp", summary.snapshots);
      write_particles_vtp((dir / name).string(), sys, o.vtk_format);
      particles_pvd->add(sys.time(), name);
      summary.files.push_back(name);
    }
    if (walls_pvd) {
      const std::string name = fmt::format("walls_{:06d}.vtp", summary.snapshots);
      write_walls_vtp((dir / name).string(), sys, *o.wall_quad_size, o.vtk_format);
      walls_pvd->add(sys.time(), name);
      summary.files.push_back(name);
    }
    if (meshes_pvd) {
      const std::string name = fmt::format("meshes_{:06d}.vtp", summary.snapshots);
      write_meshes_vtp((dir / name).string(), sys, o.vtk_format);
      meshes_pvd->add(sys.time(), name);
      summary.files.push_back(name);
    }
    if (energy) energy->write_row(sys);
    if (contacts) contacts->write_row(sys);
    if (contact_pairs) contact_pairs->write_row(sys);
    ++summary.snapshots;
  };
  const auto report = [&] {
    if (options.progress)
      options.progress({sys.time(), config.duration, step, total_steps, sys.size(), wall_seconds()});
  };

  const bool any_output = o.vtk || o.energy_csv || o.contacts_csv || o.contact_pairs_csv;
  double last_report = 0.0;
  double particle_steps = 0.0;
  // Rows fall on the step nearest each multiple of the interval (not every round(interval/Δt) steps,
  // which would drift), and on the last step.
  long next_output = 1;
  const auto output_due = [&] { return sys.time() >= next_output * o.interval.value_or(0.0) - 0.5 * dt; };
  MotionSchedule motions(config);
  if (!motions.empty()) motions.apply(sys);  // the state at t = 0 is the schedule's
  if (any_output) write_outputs();
  for (step = 0; step < total_steps;) {
    if (!motions.empty()) motions.apply(sys);
    for (std::size_t k = 0; k < scene.factories.size(); ++k)
      if (step % scene.factory_update_steps[k] == 0) scene.factories[k].update(sys);
    sys.step();
    ++step;
    particle_steps += static_cast<double>(sys.size());
    if (any_output && (output_due() || step == total_steps)) {
      write_outputs();
      while (output_due()) ++next_output;
    }
    if (options.progress) {
      const double now = wall_seconds();
      if (now - last_report >= options.progress_interval) {
        last_report = now;
        report();
      }
    }
  }
  summary.wall_seconds = wall_seconds();
  report();

  summary.particles = sys.size();
  summary.steps = step;
  summary.simulated_time = sys.time();
  summary.particle_steps_per_second = summary.wall_seconds > 0.0 ? particle_steps / summary.wall_seconds : 0.0;
  run["status"] = "finished";
  run["steps"] = summary.steps;
  run["simulated_time"] = summary.simulated_time;
  run["particles"] = summary.particles;
  run["wall_seconds"] = summary.wall_seconds;
  run["snapshots"] = summary.snapshots;
  std::vector<std::size_t> inserted;
  for (const auto& f : scene.factories) inserted.push_back(f.inserted_count());
  run["factory_inserted"] = inserted;
  write_json(dir / "run.json", run);
  return summary;
}

}  // namespace demcal::io
