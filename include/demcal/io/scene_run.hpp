// Runs a built scene for its duration in N = ⌈duration/Δt⌉ steps, feeding its factories and writing
// the requested outputs (VTK snapshots of particles, walls and meshes, energy.csv, contacts.csv) at t = 0, at the step nearest each
// multiple of the interval and after the last step, plus run.json (scene hash, seeds, demcal version, time step, what was written).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "demcal/io/scene.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::io {

struct SceneProgress {
  double simulated_time = 0.0;  // [s]
  double duration = 0.0;        // [s]
  long steps = 0, total_steps = 0;
  std::size_t particles = 0;
  double wall_seconds = 0.0;
};

struct SceneRunOptions {
  std::string output_directory;  // non-empty: overrides the scene's outputs.directory
  std::string scene_file;        // recorded in run.json (empty when the scene was made in code)
  // Called at most every progress_interval wall seconds, and once at the end.
  std::function<void(const SceneProgress&)> progress;
  double progress_interval = 1.0;  // [s] wall time
  // The run is refused before it starts when (duration / Δt) × (the particles it starts with plus
  // the most its factories can insert, in their smallest spheres) exceeds this [particle-steps].
  double max_particle_steps = lab::default_max_particle_steps;
};

struct SceneRunSummary {
  std::size_t particles = 0;
  long steps = 0;
  double time_step = 0.0;      // [s]
  double rayleigh_time = 0.0;  // [s], the smallest of the scene's spheres
  double simulated_time = 0.0; // [s]
  double wall_seconds = 0.0;
  double particle_steps_per_second = 0.0;
  std::size_t snapshots = 0;
  std::string output_directory;
  std::vector<std::string> files;  // every file written, relative to output_directory
};

// Builds the scene (build_scene), creates the output directory and runs it. InputError for bad
// input (including an output directory that cannot be created); dem::InstabilityError if the run
// becomes unphysical (the files written so far stay).
SceneRunSummary run_scene(const SceneConfig& scene, const SceneRunOptions& options = {});

}  // namespace demcal::io
