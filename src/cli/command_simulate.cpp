// demcal simulate scene.json: runs a DEM scene (schema demcal.scene/1) and writes its VTK / CSV outputs.
#include <fmt/format.h>
#include <iostream>

#include "commands.hpp"
#include "demcal/io/scene.hpp"
#include "demcal/io/scene_run.hpp"

namespace demcal::cli {

namespace {

// "particles.pvd + 21 x particles_*.vtp": snapshot series are summarised, other files listed.
std::string describe_files(const std::vector<std::string>& files) {
  std::size_t particle_snapshots = 0, wall_snapshots = 0, mesh_snapshots = 0;
  std::string listed;
  for (const auto& f : files) {
    if (f.starts_with("particles_")) ++particle_snapshots;
    else if (f.starts_with("walls_")) ++wall_snapshots;
    else if (f.starts_with("meshes_")) ++mesh_snapshots;
    else listed += (listed.empty() ? "" : ", ") + f;
  }
  if (particle_snapshots) listed += fmt::format(", {} x particles_*.vtp", particle_snapshots);
  if (wall_snapshots) listed += fmt::format(", {} x walls_*.vtp", wall_snapshots);
  if (mesh_snapshots) listed += fmt::format(", {} x meshes_*.vtp", mesh_snapshots);
  return listed;
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "run a DEM scene file (schema demcal.scene/1; see data/scenes/README.md) "
                                             "and write its VTK and CSV outputs");
  struct Args {
    std::string scene, out;
    bool quiet = false;
    double max_particle_steps = lab::default_max_particle_steps;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("scene", a->scene, "scene JSON file")->required();
  cmd->add_option("--out,-o", a->out, "output directory (default: the scene's outputs.directory)");
  cmd->add_flag("--quiet,-q", a->quiet, "no progress lines on stderr (the summary is still printed)");
  cmd->add_option("--max-particle-steps", a->max_particle_steps, "refuse a run whose estimated steps x particles exceed this")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e18));
  cmd->callback([a] {
    const io::SceneConfig scene = io::read_scene(a->scene);
    io::SceneRunOptions options;
    options.output_directory = a->out;
    options.scene_file = a->scene;
    options.max_particle_steps = a->max_particle_steps;
    if (!a->quiet)
      options.progress = [](const io::SceneProgress& p) {
        std::cerr << fmt::format("demcal: t = {:.4g} / {:.4g} s ({:.0f} %), step {} / {}, {} particles, {:.1f} s wall\n",
                                 p.simulated_time, p.duration, 100.0 * p.steps / std::max(1L, p.total_steps), p.steps,
                                 p.total_steps, p.particles, p.wall_seconds);
      };
    const io::SceneRunSummary s = io::run_scene(scene, options);
    std::cout << fmt::format(
        "scene        {}\n"
        "particles    {}\n"
        "steps        {}\n"
        "time step    {:.4g} s = {:.3g} x the Rayleigh time {:.4g} s\n"
        "simulated    {:.6g} s\n"
        "wall time    {:.2f} s\n"
        "throughput   {:.3g} particle-steps/s\n"
        "output       {}: {}\n",
        scene.name.empty() ? a->scene : scene.name, s.particles, s.steps, s.time_step, s.time_step / s.rayleigh_time,
        s.rayleigh_time, s.simulated_time, s.wall_seconds, s.particle_steps_per_second, s.output_directory,
        describe_files(s.files));
  });
}

}  // namespace demcal::cli
