// DEM scene files (JSON schema "demcal.scene/1"): materials, pair interactions, spheres, clump
// templates and clumps, factories, plane walls, STL triangle meshes, periodic axes, time step and
// outputs, parsed strictly and built into a dem::System.
// No equation; the time step may be given as a fraction f of the Rayleigh time: Δt = f·T_R.
//
// Three separate steps, so tests and lab code can make a SceneConfig in code and reuse the builder:
//   parse_scene (JSON → SceneConfig: keys, types, names) → validate (ranges, every field named by its
//   JSON path, e.g. "materials[1].poisson_ratio") → build_scene (SceneConfig → System + factories).
// The format is documented key by key in data/scenes/README.md.
#pragma once
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "demcal/dem/clump.hpp"
#include "demcal/dem/factory.hpp"
#include "demcal/dem/material.hpp"
#include "demcal/dem/scaling.hpp"
#include "demcal/dem/system.hpp"
#include "demcal/io/vtk_output.hpp"

namespace demcal::io {

inline constexpr const char* scene_schema = "demcal.scene/1";

// One "interactions" entry; the pair is named by material names, in either order.
struct SceneInteraction {
  std::string material_a, material_b;
  dem::PairParams params;
};

struct SceneFactory {
  dem::FactoryConfig config;  // material is an index into SceneConfig::materials
  long update_steps = 50;     // the factory inserts due mass every this many steps
};

// A named rigid multi-sphere template: either a built-in one or explicit spheres. Its density is
// not part of the template: a clump gets the density of the material it is placed with.
struct SceneTemplate {
  std::string name;
  std::string builtin;                    // "red_clover_seed", or "" when `spheres` is given
  std::vector<dem::ClumpSphere> spheres;  // physical size [m], in the template's own frame
};

// One clump: the template turned by `orientation` (from the frame its spheres are written in to
// the world) with its centre of mass at `position`.
struct SceneClump {
  std::size_t template_index = 0;  // into SceneConfig::templates
  std::size_t material = 0;        // into SceneConfig::materials
  dem::Vec3 position = dem::Vec3::Zero();  // centre of mass [m]
  // [w, x, y, z]; any non-zero length (normalised when built). "axis_angle_deg" is read into it.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  dem::Vec3 velocity = dem::Vec3::Zero();          // [m/s]
  dem::Vec3 angular_velocity = dem::Vec3::Zero();  // world frame [rad/s]
  bool rotation_locked = false;
};

// A triangle-mesh wall read from an STL file, scaled, translated once and then moving rigidly.
struct SceneMesh {
  std::string stl;     // as written; a relative path is taken from SceneConfig::base_directory
  double scale = 1.0;  // STL units → m
  std::size_t material = 0;
  dem::Vec3 translate = dem::Vec3::Zero();         // [m], applied after scaling, once
  dem::Vec3 velocity = dem::Vec3::Zero();          // [m/s]
  dem::Vec3 angular_velocity = dem::Vec3::Zero();  // about the axis through pivot [rad/s]
  // [m], world; unset: the centre of the mesh's bounding box after scaling and translation.
  std::optional<dem::Vec3> pivot;
};

struct ScenePeriodic {
  int axis = 0;  // 0 x, 1 y, 2 z
  double lo = 0.0, hi = 0.0;  // [m]
};

// Exactly one of the two is set.
struct SceneTimeStep {
  std::optional<double> seconds;            // Δt [s]
  std::optional<double> rayleigh_fraction;  // Δt = f·T_R, T_R the smallest Rayleigh time [-]
};

// A start with two bodies overlapping, allowed explicitly (a resting contact at its static overlap):
// the bodies as "particles[i]", "clumps[k]", "walls[k]" or "meshes[k]", and the largest overlap meant [m].
struct SceneInitialOverlap {
  std::array<std::string, 2> between;
  double up_to = 0.0;
};

// A piecewise-constant motion of a wall, a mesh or a fixed sphere (approach, hold, separate):
// segment k holds from the previous segment's `until` to its own [s]; the last may hold for ever.
// A change takes effect at the first step that starts at or after its time.
struct MotionSegment {
  double until = std::numeric_limits<double>::infinity();
  dem::Vec3 velocity = dem::Vec3::Zero();          // [m/s]
  dem::Vec3 angular_velocity = dem::Vec3::Zero();  // [rad/s], about the wall's or mesh's pivot
};
struct SceneMotion {
  std::string body;  // "walls[k]", "meshes[k]" or "particles[i]" of a fixed sphere
  std::vector<MotionSegment> segments;
};
// Gravity from time `at` on [s], [m/s²].
struct GravityChange {
  double at = 0.0;
  dem::Vec3 gravity = dem::Vec3::Zero();
};

struct SceneOutputs {
  std::string directory = "simulate-out";
  std::optional<double> interval;  // [s] between snapshots / CSV rows; required by any output
  bool vtk = false;                // particles_NNNNNN.vtp + particles.pvd
  VtkFormat vtk_format = VtkFormat::binary;  // "ascii" or "binary" (appended raw data)
  bool energy_csv = false;         // energy.csv: energies, contacts, tracked particles
  bool contacts_csv = false;       // contacts.csv: contact count and force on every wall
  bool contact_pairs_csv = false;  // contact_pairs.csv: a row per contact (pair, overlap, forces, radius)
  std::vector<std::size_t> tracked_particles;  // indices of explicit particles, in energy.csv
  std::vector<std::size_t> tracked_clumps;     // indices into SceneConfig::clumps, in energy.csv
  std::optional<double> wall_quad_size;  // [m]: also write walls as square quads of this side
};

// A scene as written: physical (unscaled) radii, material parameters and surface energies; the
// builder applies `scaling` (radii × h, E and γ per the rule). Positions, walls and regions are
// lab coordinates and are not scaled. Material indices refer to `materials`.
struct SceneConfig {
  std::string name, description;
  std::vector<dem::Material> materials;
  std::vector<SceneInteraction> interactions;
  std::vector<dem::SphereSpec> particles;
  std::vector<SceneTemplate> templates;
  std::vector<SceneClump> clumps;
  std::vector<SceneFactory> factories;
  std::vector<dem::PlaneWall> walls;
  std::vector<SceneMesh> meshes;
  std::vector<ScenePeriodic> periodic;
  std::vector<SceneInitialOverlap> initial_overlaps;
  std::vector<SceneMotion> motions;
  std::vector<GravityChange> gravity_changes;  // in time order
  dem::Vec3 gravity = dem::Vec3(0.0, 0.0, -9.81);  // [m/s²]
  SceneTimeStep time_step;
  double duration = 0.0;  // simulated time [s]
  int threads = 0;        // 0: OpenMP default
  dem::ParticleScaling scaling;
  // Root of every random choice; a factory without its own seed gets one derived from it.
  std::uint64_t seed = 1;
  SceneOutputs outputs;
  // Where relative STL paths start (read_scene: the scene file's directory; "": the working
  // directory). Not part of the canonical JSON: the scene means the same wherever it is stored.
  std::string base_directory;
};

// Throws core::InputError naming the field (JSON path) for unknown keys, wrong types, unknown template or
// material names and out-of-range values.
// `base_directory` is stored in the config (where relative STL paths start).
SceneConfig parse_scene(const nlohmann::json& j, const std::string& base_directory = "");
// Reads and parses a file (relative STL paths are taken from the file's directory); a missing file
// or malformed JSON is an InputError naming the path.
SceneConfig read_scene(const std::string& path);
// Range checks of every field, by JSON path (parse_scene calls it; build_scene calls it again so
// configs made in code get the same checks).
void validate(const SceneConfig& scene);
// The canonical JSON of a scene (every key written, factory seeds resolved): parse_scene of it
// gives the same config.
nlohmann::json to_json(const SceneConfig& scene);
// "fnv1a64:..." of the canonical JSON: the same scene hashes the same whatever its formatting.
std::string scene_hash(const SceneConfig& scene);
// The file an STL path of the scene refers to: absolute paths as they are, relative ones from
// scene.base_directory.
std::string resolve_scene_file(const SceneConfig& scene, const std::string& file);

// A built scene: the system at t = 0 (time step set, no initial overlaps) and its factories.
// Particle indices: explicit particles first, then the clumps' member spheres (clump k is body k),
// then the factories' spheres as they are inserted; mesh k is SceneConfig::meshes[k].
struct Scene {
  dem::System system;
  std::vector<dem::ParticleFactory> factories;
  std::vector<long> factory_update_steps;
  // Smallest Rayleigh time of the explicit particles, the clump members and the factories'
  // smallest spheres [s].
  double rayleigh_time = 0.0;
  std::vector<std::string> mesh_files;  // the STL files read, resolved, in mesh order
};

// Validates, then builds. Clump templates are scaled as a whole (sphere centres and radii × h);
// meshes, like walls, are lab geometry and are not. The System refuses a time step above its stability bound
// (InputError "time_step"); the same bound is checked for the spheres the factories will insert.
// Overlapping initial particles are an InputError naming the particle.
Scene build_scene(const SceneConfig& scene);

}  // namespace demcal::io
