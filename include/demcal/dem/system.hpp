// A DEM system of spheres, rigid multi-sphere clumps and plane walls integrated with velocity Verlet:
// v(t+Δt/2) = v(t) + Δt/2·a(t), x(t+Δt) = x(t) + Δt·v(t+Δt/2), v(t+Δt) = v(t+Δt/2) + Δt/2·a(t+Δt),
// a = F/m + g [m/s²], dω/dt = T/I [rad/s²] (spheres: isotropic I = 2/5·m·R²).
// Clumps: F = Σ f_k, T = Σ t_k + (x_k − X)×f_k over member spheres k; the angular momentum L [kg·m²/s]
// takes the half kicks, ω = R·I⁻¹·Rᵀ·L, and the orientation quaternion turns by |ω|Δt about ω̂ with ω
// evaluated at the half-turned orientation (a midpoint rotation).
// Contacts come from a Verlet neighbour list built on a cell grid whose cells are at least the
// largest interaction range (2R_max + JKR release gap + skin); the list is rebuilt when a
// particle has moved half the skin. Forces are computed per pair in parallel into per-pair slots
// and then summed per particle in a fixed order, so 1 and N threads give identical results.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "demcal/core/spin_barrier.hpp"
#include "demcal/core/team_sizer.hpp"
#include "demcal/core/stealing_shares.hpp"
#include "demcal/dem/clump.hpp"
#include "demcal/dem/contact_law.hpp"
#include "demcal/dem/drag.hpp"
#include "demcal/dem/material.hpp"
#include "demcal/dem/scaling.hpp"
#include "demcal/dem/triangle_mesh.hpp"

namespace demcal::dem {

// Thrown when the run becomes unphysical (NaN, overlap beyond the safe fraction of a radius);
// the message says what happened, to which particles, where and when.
class InstabilityError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

struct SphereSpec {
  Vec3 position = Vec3::Zero();          // [m]
  Vec3 velocity = Vec3::Zero();          // [m/s]
  Vec3 angular_velocity = Vec3::Zero();  // [rad/s]
  double radius = 0.0;                   // [m]
  std::size_t material = 0;
  // Kinematic: moves with its given velocity (or its kinematic group's motion), ignores forces
  // (displacement control; a glued particle bed, see add_kinematic_group).
  bool fixed = false;
  // Rotation locked (infinite inertia): models a body that cannot roll.
  bool rotation_locked = false;
};

// Plane wall: particles live on the side the unit normal points to. The plane may translate and
// rotate about an axis through `pivot` (a tilting plate); the wall's velocity at a contact point c is
// velocity + angular_velocity × (c − pivot). With radius > 0 it is a disc of that radius about
// `point`: a particle whose centre projects outside the disc does not touch it (it falls off the
// rim; rim contacts are not modelled).
struct PlaneWall {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  std::size_t material = 0;
  Vec3 velocity = Vec3::Zero();          // translation of the plane (and its pivot) [m/s]
  Vec3 angular_velocity = Vec3::Zero();  // rotation about the axis through pivot [rad/s]
  Vec3 pivot = Vec3::Zero();             // a point of the rotation axis [m]
  double radius = 0.0;                   // > 0: disc radius [m]; 0: unbounded
};

// Triangle-mesh wall (a funnel, a cylinder, a shaped plate), moving rigidly like a PlaneWall. Each
// physical contact (face, shared edge or vertex) is one contact; its history (tangential spring,
// JKR state) is kept per (mesh, triangle) and follows the contact onto the next triangle when the
// normal turns by less than mesh_smooth_angle in a step (the contact slid across, not a new one).
// A mesh contact whose normal turned by less than this in one step onto another triangle is the
// same contact [rad]: a contact rolling across a flat edge turns by 0, one across a 64-gon's edge by
// at most 0.1 over many steps, while a new contact elsewhere on the mesh faces another way.
inline constexpr double mesh_smooth_angle = 0.1;

struct MeshWall {
  TriangleMesh mesh;
  std::size_t material = 0;
  Vec3 velocity = Vec3::Zero();          // [m/s]
  Vec3 angular_velocity = Vec3::Zero();  // about the axis through pivot [rad/s]
  Vec3 pivot = Vec3::Zero();             // [m]
};

// A rigid clump placed in the system: the template's spheres, turned by `orientation` (template
// frame → world), with the centre of mass at `position`. Mass and inertia scale from the template's
// density to the material's.
struct ClumpSpec {
  Vec3 position = Vec3::Zero();                                  // centre of mass [m]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Vec3 velocity = Vec3::Zero();                                  // [m/s]
  Vec3 angular_velocity = Vec3::Zero();                          // world frame [rad/s]
  std::size_t material = 0;
  bool rotation_locked = false;  // infinite inertia: a body that cannot roll or tumble
};

struct SystemOptions {
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);   // [m/s²]
  double skin_fraction = 0.1;             // Verlet skin as a fraction of the largest radius
  double max_overlap_fraction = 0.1;      // δ/R_min beyond this is an instability
  double max_time_step_fraction = 1.0;    // Δt above this × Rayleigh time is refused
  int threads = 0;                        // 0: OpenMP default
  // Run a step on one thread instead of the full team while that is measured to be faster (another
  // process holds a core); see core::TeamSizer. Off: always the full team.
  bool adapt_threads = true;
  // Every reorder_interval-th neighbour build (the first included) renumbers the particles' storage
  // in cell order, clumps kept whole, so that neighbours in space are neighbours in memory; particle
  // indices seen from outside never change. 0: never. Below reorder_min_particles everything fits
  // in cache and the order does not matter.
  int reorder_interval = 20;
  std::size_t reorder_min_particles = 2048;
  // Drag of the surrounding air on every free sphere and clump (off by default: the lab tests
  // model the paper's EDEM runs, which have no air; closing the loop can switch it on).
  AirDrag air;
};

// One contact at the last force evaluation, as System::for_each_contact lists it. Forces are those
// that evaluation applied to particle i; the other body received the opposite.
struct ContactRecord {
  enum class With { particle, wall, mesh };
  std::size_t i = 0;            // particle index
  With with = With::particle;
  std::size_t other = 0;        // particle index, wall index or mesh index
  int triangle = -1;            // a mesh contact: the triangle the contact search found it on
  Vec3 normal = Vec3::Zero();   // unit, from the other body to i
  double overlap = 0.0;         // δ [m]; negative within a JKR release gap
  Vec3 normal_force = Vec3::Zero(), tangential_force = Vec3::Zero();  // on i [N]
  double contact_radius = 0.0;  // a [m]: Hertz √(R*·δ), or the JKR contact radius
};

struct FlatKickArrays;  // system_forces.cpp: the flat (vectorised) half-kicks' view of the particle arrays

class System {
public:
  explicit System(InteractionTable table, SystemOptions options = {});

  // Validates radius, material and finiteness. Returns the particle index (stable).
  std::size_t add_sphere(const SphereSpec& s);
  // Adds the member spheres as particles (contiguous indices) and returns the body index. Members of
  // one clump never interact with each other. With periodic axes a clump is wrapped by its centre of
  // mass, whole (its members may lie outside the box by up to its size).
  std::size_t add_clump(const ClumpTemplate& clump, const ClumpSpec& spec);
  std::size_t add_wall(const PlaneWall& w);
  std::size_t add_mesh(MeshWall m);
  void set_mesh_motion(std::size_t k, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot);
  std::size_t mesh_count() const { return meshes_.size(); }
  const MeshWall& mesh(std::size_t k) const { return meshes_[k]; }
  // Force exerted by the particles on mesh k at the last force evaluation [N].
  Vec3 mesh_force(std::size_t k) const;
  // Changes the motion of wall k from now on (the tilting plate starts and stops this way).
  void set_wall_motion(std::size_t k, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot);
  // Groups fixed spheres that move rigidly together (a bed of powder glued to a tilting plate).
  // Returns the group index; every member must be a fixed sphere in no other group. Group members
  // touch only particles outside every group (never each other, another group, or a wall or mesh)
  // and do not enter the Rayleigh time: a bed has no dynamics of its own, and a large one then
  // costs nothing per step away from the moving bodies.
  std::size_t add_kinematic_group(const std::vector<std::size_t>& fixed_spheres);
  // From now on group k turns about the axis through `pivot` at angular_velocity and translates at
  // velocity (the pivot with it), exactly as a PlaneWall: each member's position is turned by
  // |ω|Δt per step (not integrated from its velocity), its velocity is v + ω×(x − pivot) and its
  // spin ω, which its contacts see.
  void set_group_motion(std::size_t k, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot);
  // Periodic along axis (0 x, 1 y, 2 z) over [lo, hi); the period must hold ≥ 3 grid cells.
  void set_periodic(int axis, double lo, double hi);

  // Smallest Rayleigh time over the particles in no kinematic group (all, if there are none) [s].
  double rayleigh_time() const;
  // Refuses Δt ≤ 0 or Δt above max_time_step_fraction × rayleigh_time().
  void set_time_step(double dt);
  void set_time_step_fraction(double fraction) { set_time_step(fraction * rayleigh_time()); }
  double time_step() const { return dt_; }
  void set_gravity(const Vec3& g) { options_.gravity = g; }
  const Vec3& gravity() const { return options_.gravity; }  // [m/s²]
  void set_threads(int n) { options_.threads = n; }
  void set_adapt_threads(bool on) { options_.adapt_threads = on; }
  // The coarse-graining factor the particles were built with, recorded for every result.
  void set_scaling(const ParticleScaling& s);
  const ParticleScaling& scaling() const { return scaling_; }

  // A body of the initial-overlap check: a particle outside clumps (by index), a clump, a plane
  // wall or a mesh (by their indices).
  struct BodyRef {
    enum class Kind { particle, clump, wall, mesh } kind;
    std::size_t index;
    bool operator==(const BodyRef&) const = default;
  };
  // Whether a start with bodies a and b overlapping by δ [m] is meant (a resting contact at its static overlap).
  using OverlapAllowance = std::function<bool(const BodyRef& a, const BodyRef& b, double overlap)>;
  // Throws InputError naming the pair if any two particles (or a particle and a wall or mesh)
  // overlap, unless `allowed` accepts that pair at that overlap.
  void check_no_overlaps(const OverlapAllowance& allowed = {}) const;

  void step();
  // Steps made so far on the parallel path, and of those by the full team (the rest by one thread).
  std::uint64_t timed_team_steps() const { return team_sizer_.steps(); }
  std::uint64_t full_team_steps() const { return team_sizer_.full_team_steps(); }
  void run(long steps) {
    for (long k = 0; k < steps; ++k) step();
  }

  double time() const { return time_; }
  std::size_t size() const { return x_.size(); }
  const InteractionTable& interactions() const { return table_; }
  // Particle i is the i-th added (add_sphere's return value), wherever its storage slot now is.
  const Vec3& position(std::size_t i) const {
    const std::uint32_t s = slot_of_[i];
    if (groups_stale_) place_if_stale(s);
    return x_[s];
  }
  const Vec3& velocity(std::size_t i) const {
    const std::uint32_t s = slot_of_[i];
    if (groups_stale_) place_if_stale(s);
    return v_[s];
  }
  const Vec3& angular_velocity(std::size_t i) const { return w_[slot_of_[i]]; }
  double radius(std::size_t i) const { return radius_[slot_of_[i]]; }
  double mass(std::size_t i) const { return mass_[slot_of_[i]]; }
  std::size_t material(std::size_t i) const { return material_[slot_of_[i]]; }
  // Contact force / torque on particle i from the last force evaluation [N], [N·m].
  const Vec3& force(std::size_t i) const { return f_[slot_of_[i]]; }
  const Vec3& torque(std::size_t i) const { return t_[slot_of_[i]]; }
  // A fixed sphere's velocity decides whether it is integrated at all, so changing one rebuilds the
  // step's lists.
  void set_velocity(std::size_t i, const Vec3& v) {
    const std::uint32_t s = slot_of_[i];
    v_[s] = v;
    if (fixed_[s]) list_valid_ = false;
  }
  void set_angular_velocity(std::size_t i, const Vec3& w) { w_[slot_of_[i]] = w; }
  bool is_fixed(std::size_t i) const { return fixed_[slot_of_[i]] != 0; }
  const PlaneWall& wall(std::size_t k) const { return walls_[k]; }
  std::size_t wall_count() const { return walls_.size(); }
  // Force exerted by the particles on wall k [N].
  Vec3 wall_force(std::size_t k) const;

  // Rigid clumps.
  std::size_t body_count() const { return bodies_.size(); }
  const InteractionTable& table() const { return table_; }
  const Vec3& body_position(std::size_t b) const { return bodies_[b].x; }  // centre of mass [m]
  const Vec3& body_velocity(std::size_t b) const { return bodies_[b].v; }
  Vec3 body_angular_velocity(std::size_t b) const;                          // world frame [rad/s]
  const Eigen::Quaterniond& body_orientation(std::size_t b) const { return bodies_[b].q; }
  double body_mass(std::size_t b) const { return bodies_[b].mass; }
  const Vec3& body_principal_inertia(std::size_t b) const { return bodies_[b].inertia; }
  std::size_t body_first_member(std::size_t b) const { return bodies_[b].first_id; }
  std::size_t body_member_count(std::size_t b) const { return bodies_[b].count; }
  // Total contact force on body b from the last force evaluation [N] (gravity excluded).
  Vec3 body_force(std::size_t b) const;
  // −1 for a free sphere, else the body the particle belongs to.
  long body_of(std::size_t i) const { return body_of_[slot_of_[i]]; }
  void set_body_velocity(std::size_t b, const Vec3& v, const Vec3& angular_velocity);
  // Volume-equivalent diameter of clump b, (6V/π)^(1/3) [m] (what gas drag acts on).
  double body_equivalent_diameter(std::size_t b) const { return bodies_[b].drag_diameter; }

  // Forces from outside the contact model (gas–particle coupling), applied at both half-kicks and
  // held until changed [N]. Free spheres by particle index; clumps as a whole, at the centre of mass.
  void set_external_force(std::size_t i, const Vec3& f);
  void set_body_external_force(std::size_t b, const Vec3& f);
  const Vec3& external_force(std::size_t i) const { return external_f_[slot_of_[i]]; }
  const Vec3& body_external_force(std::size_t b) const { return bodies_[b].external_force; }
  void clear_external_forces();

  // Active contacts (particle–particle + particle–wall) at the last force evaluation.
  std::size_t contact_count() const { return contact_count_; }
  // Calls visit once for each of those contacts (contact_count() of them; none before the first
  // step): particle pairs, then plane-wall and mesh contacts, in storage order. Read-only: it reads
  // the forces the kernel stored for the step, and evaluates no contact law (system_contacts.cpp).
  void for_each_contact(const std::function<void(const ContactRecord&)>& visit) const;
  std::size_t neighbour_rebuilds() const { return rebuilds_; }
  // Particle pairs in the neighbour list (within 2R_max + JKR gap + skin at the last rebuild); each
  // is evaluated every step, touching or not.
  std::size_t neighbour_pair_count() const { return pair_j_.size(); }
  // Times the storage was renumbered in cell order (SystemOptions::reorder_interval).
  std::size_t reorders() const { return reorders_; }

  // Energies [J]. elastic_energy sums the Hertz normal springs (8/15·E*·√R*·δ^(5/2)) only.
  double kinetic_energy() const;
  double rotational_energy() const;
  double gravitational_energy() const;  // −Σ m·g·x
  double elastic_energy() const;
  Vec3 momentum() const;
  Vec3 angular_momentum() const;  // about the origin, orbital + spin

private:
  // Types of the state below, and the scratch of single calls (defined in the source that uses it).
  struct PairSlot {  // what pair p does to its second particle j
    Vec3 force_j, torque_j;
    double roll_moment_j;
  };
  struct Body {
    Vec3 x, v, L;                  // centre of mass, velocity, world angular momentum
    Eigen::Quaterniond q;          // body (principal) frame → world
    Vec3 inertia;                  // principal moments [kg·m²]
    double mass = 0.0;
    std::uint32_t first = 0, count = 0;  // member slots first .. first + count
    std::uint32_t first_id = 0;          // the first member's particle index (its members' are contiguous too)
    bool rotation_locked = false;
    double drag_diameter = 0.0;    // volume-equivalent diameter [m], for air drag
    Vec3 external_force = Vec3::Zero();
  };
  // A group's pose: member k sits at origin + turned·r_k, r_k its offset from the group's centroid at
  // creation (group_ref_). Only the members with a pair (near) are placed at every step; the others
  // when something asks for them (sync_groups), since a glued bed of thousands of spheres under one
  // seed would otherwise cost thousands of placements a step for a handful of contacts.
  struct KinematicGroup {
    std::vector<std::uint32_t> members, near;
    Vec3 velocity = Vec3::Zero(), angular_velocity = Vec3::Zero(), pivot = Vec3::Zero();
    Vec3 origin = Vec3::Zero(), origin_built = Vec3::Zero();
    Eigen::Matrix3d turned = Eigen::Matrix3d::Identity(), turned_built = Eigen::Matrix3d::Identity();
    double extent = 0.0;  // largest |r_k| [m]
    bool stale = false;   // members outside `near` lag behind the pose
  };
  struct CellList {  // particles by grid cell: cell c holds list[start[c] .. start[c + 1])
    std::vector<std::uint32_t> start, list;
  };
  struct NeighbourBuild;  // rebuild_neighbours' cell grid and per-particle scratch (system_neighbours.cpp)
  struct PairRows;        // the new pairs of one thread's share of rows, or the joined list (same file)
  using RowCandidates = std::vector<std::pair<std::uint32_t, std::uint8_t>>;  // a row's (j, image code)
  struct ForcePass;       // what one call of compute_forces hands to its passes (system_forces.cpp)

  // Set-up (system.cpp).
  template <class Wall>
  void set_motion(Wall& w, const std::string& field, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot);
  void prepare_meshes();
  void validate_time_step() const;
  // The step's body (step() times it for the team sizer), and the threads its parallel loops use.
  void advance();
  int team_size() const;

  // The neighbour list (system_neighbours.cpp; image_shift and pair_vector inline in system_internal.hpp).
  Vec3 image_shift(std::uint8_t code) const;
  Vec3 pair_vector(std::size_t p) const;  // x_i − image of x_j
  // Whether the neighbour list still holds after every particle has moved at most √max_disp2 [m]
  // from where it was built: no pair can then have closed by more than the skin (both its spheres
  // moved half of it).
  bool list_holds_after(double max_disp2) const { return max_disp2 < 0.25 * skin_ * skin_; }
  void rebuild_neighbours();
  // The stages of rebuild_neighbours, in the order it runs them.
  void wrap_into_periodic_box(NeighbourBuild& nb);
  void lay_out_cell_grid(NeighbourBuild& nb);
  void order_cell_axes(NeighbourBuild& nb) const;
  void assign_cells(NeighbourBuild& nb) const;
  void renumber_in_cell_order(NeighbourBuild& nb);
  void bin_into_cells(const NeighbourBuild& nb, CellList& c, bool free_only) const;
  void mark_cells_near_free(const NeighbourBuild& nb);
  void build_pair_list(const NeighbourBuild& nb);
  // Which particles a static mesh can reach before the next build: within R + range + skin of one of
  // its triangles (a particle drifts less than half the skin between builds), into mesh_near_.
  void mark_particles_near_meshes();
  void search_pair_share(const NeighbourBuild& nb, std::size_t share, std::size_t n_shares, PairRows& b,
                         std::vector<std::uint32_t>& row_lengths) const;
  void collect_row_candidates(const NeighbourBuild& nb, std::size_t i, RowCandidates& row) const;
  void append_row_pairs(std::size_t i, const RowCandidates& row, std::size_t n_old, PairRows& b) const;
  static void join_pair_share(std::size_t n, std::size_t share, std::size_t n_shares, const PairRows& b,
                              const std::vector<std::uint32_t>& row_start, PairRows& list);
  void build_transpose();
  void choose_moving_and_force_rows();
  // Moves the particle in slot order[k] to slot k for every k (clump members contiguous), with
  // every per-particle array and the old pair list's rows and histories, which the build that
  // follows (its only caller) carries over.
  void renumber_slots(const std::vector<std::uint32_t>& order);
  // Sets cross_lines_ and tr_line_ for the force passes' shares force_share_ (n_shares of them).
  void place_cross_lines(std::size_t n_shares);

  // Forces (system_forces.cpp; wall_overlap inline in system_internal.hpp).
  // Forces and torques on every particle. With closing_kick (only when every particle is a free
  // sphere under F/m + g alone, the flat kicks' case), each chunk of particles then gets its
  // closing half-kick right after its sums, without waiting for the other threads (one barrier
  // and one parallel region fewer per step), and non_finite_ tells whether any x, v or ω is then
  // not finite. With opening_kick as well (the flat kicks' step), the same parallel region first
  // gives each thread's share of particles its opening half-kick and drift, x += Δt·v; if a
  // particle has then moved a quarter of the skin from where the list was built, it returns false
  // with no force computed (the caller rebuilds the list, then calls it with closing_kick alone).
  bool compute_forces(bool closing_kick = false, bool opening_kick = false);
  // The stages of compute_forces; the passes run inside its parallel region, every thread calling
  // run_force_passes once.
  void prepare_wall_and_mesh_contacts();
  void split_force_rows(std::size_t n_shares);
  void reset_force_chunks(std::size_t n_shares);
  bool drift_within_skin(std::size_t n_shares) const;
  void run_force_passes(const ForcePass& c, double& worst, std::size_t& count, double& probe);
  void plain_kernel_pass(const ForcePass& c, std::size_t me, double& worst, std::size_t& count);
  void plain_row_pass(const ForcePass& c, std::size_t me, double& worst, std::size_t& count, double& probe);
  void sum_plain_row(const ForcePass& c, std::size_t r, double& worst, std::size_t& count);
  void general_row_pass(const ForcePass& c, std::size_t me, double& worst, std::size_t& count);
  void add_general_pairs(const ForcePass& c, std::size_t i, Vec3& f, Vec3& t, double& moment, double& worst,
                         std::size_t& count);
  void j_side_pass(const ForcePass& c, std::size_t me, double& probe);
  // The flat kicks' view of the arrays; made anew for each kick, since a rebuild may renumber, and
  // so reallocate, them.
  FlatKickArrays flat_kick_arrays();
  // Overlap of particle i with wall k (−∞ if outside a disc wall's radius).
  double wall_overlap(std::size_t i, const PlaneWall& w) const;
  // The contact of particle i with a kinematic wall (plane or mesh) whose surface moves at v_wall
  // at the contact.
  ContactInput wall_contact_input(std::size_t i, const Vec3& normal, double overlap, const Vec3& v_wall,
                                  double jkr_length) const;
  // Particle i's contacts with the plane walls, added to its force f [N] and torque t [N·m] (each
  // wall's in turn), with their histories, slots and activity. Not inlined: inlined into the plain
  // kernel's row loop, its general-law body left that loop short of registers (the row's sums went
  // through the stack); the row loops call it only for rows near_a_plane_wall.
  [[gnu::noinline]] void add_plane_walls(std::size_t i, Vec3& f, Vec3& t, double& moment, double& worst, std::size_t& count);
  // Whether add_plane_walls would change anything for particle i: a wall within its reach, or a
  // contact of the step before to end (an inactive wall's slot is zero and its history reset).
  bool near_a_plane_wall(std::size_t i) const;
  // Whether add_mesh_contacts has anything to do for particle i: some mesh near it at the last build
  // (mark_particles_near_meshes), or a mesh moved since, when every particle is asked.
  bool near_a_mesh(std::size_t i) const;
  // The same for the meshes (each mesh's in turn; a contact per face, edge or vertex touched).
  [[gnu::noinline]] void add_mesh_contacts(std::size_t i, Vec3& f, Vec3& t, double& moment, double& worst,
                                         std::size_t& count);

  // The time step (system_step.cpp): velocity Verlet, clumps, kinematic groups, moving walls.
  // Moves the plane walls and meshes that move (translation, rotation about a pivot) by one step dt [s].
  void move_walls(double dt);
  [[noreturn]] void report_instability() const;
  Vec3 body_omega(const Body& b, const Eigen::Quaterniond& q) const;
  Vec3 body_torque(const Body& b) const;  // about the centre of mass, from the members' f_ and t_
  void place_members(const Body& b, const Vec3& omega);
  void kick_bodies(double half);
  void slow_body_spin(Body& b, double moment, double h) const;
  // step's stages: the clumps' drift, and the free particles' kicks (orphaned omp for loops).
  void drift_bodies(double dt, double half);
  void kick_and_drift_particles(std::size_t n_moving, double dt, double half, const Vec3& g, double& max_disp2);
  void close_kick_particles(std::size_t n_moving, double half, const Vec3& g, bool& bad);
  // v += Δt/2·(F/m + g), ω += Δt/2·T/I for free sphere i (both half-kicks of velocity Verlet).
  void half_kick(std::size_t i, double half, const Vec3& g);
  // Moves the groups rigidly by one step; returns a bound on the largest squared displacement of a
  // member since the last neighbour build, |Δorigin| + ‖Δturned‖_F·extent.
  double move_groups(double dt);
  void place_group_member(const KinematicGroup& g, std::uint32_t i) const;
  // Places every member that lags behind its group's pose (const: the positions asked for are the
  // ones the pose already defines).
  void sync_groups() const;
  void sync_if_stale() const {
    if (groups_stale_) sync_groups();
  }
  // One member of a lagging group, when asked for (a placement is idempotent under a pose).
  void place_if_stale(std::uint32_t s) const {
    const std::int32_t g = group_of_[s];
    if (g >= 0 && groups_[g].stale) place_group_member(groups_[g], s);
  }

  // The state.
  InteractionTable table_;
  SystemOptions options_;
  ParticleScaling scaling_;
  double dt_ = 0.0;
  double time_ = 0.0;
  bool forces_valid_ = false;
  bool list_valid_ = false;

  // Particles (structure of arrays), indexed by storage slot; slot_of_[particle index] and
  // id_of_[slot] translate (the identity until the first reordering).
  std::vector<std::uint32_t> slot_of_, id_of_;
  // x_ and v_ are mutable for sync_groups only (kinematic-group members placed on demand).
  mutable std::vector<Vec3> x_, v_;
  std::vector<Vec3> w_, f_, t_, x_build_, external_f_;
  std::vector<Vec3> group_ref_;  // a group member's offset r_k in its group's frame; zero otherwise
  bool any_external_force_ = false;  // external_f_ is all zero until set_external_force: the kicks skip it
  std::vector<double> radius_, mass_, inv_mass_, inv_inertia_;
  std::vector<double> roll_moment_;  // Σ of the particle's type A moments μr·|F|·r at the last force evaluation [N·m]
  std::vector<std::uint32_t> material_;
  std::vector<char> fixed_;
  mutable std::vector<KinematicGroup> groups_;
  mutable bool groups_stale_ = false;
  std::vector<std::int32_t> group_of_;  // −1: in no group
  // Built with the neighbour list, so that a large glued bed costs nothing per step where no moving
  // body is near it: moving_ are the particles integrated by velocity (free spheres, clump members,
  // fixed spheres with a velocity and no group); force_rows_ those whose force passes do work (every
  // particle outside groups, and group members with a pair). The rest keep F = T = 0.
  std::vector<std::uint32_t> moving_, force_rows_;
  // Shares of force_rows_ of equal work, one per thread of the force passes (rows force_share_[t] ..
  // force_share_[t + 1]); made by compute_forces, cleared with every new list.
  std::vector<std::size_t> force_share_;
  CellList all_cells_, free_cells_;  // scratch of rebuild_neighbours, kept for its capacity
  std::vector<char> near_free_;      // per cell: a particle outside every group in or next to it

  // Clumps: member offsets in the body frame; body_of_ is −1 for free spheres.
  std::vector<Body> bodies_;
  std::vector<long> body_of_;
  std::vector<Vec3> body_offset_;

  // Meshes, their bounding boxes grown by the reach (a cheap first test), and per-particle contact
  // histories keyed by (mesh, triangle); the force on mesh k from particle i at i·n_meshes + k.
  struct MeshContactState {
    std::uint32_t mesh, triangle;
    ContactHistory history;
    Vec3 normal = Vec3::Zero();  // at the last step, to recognise the contact on the next triangle
    // The last step's overlap [m] and force on the particle [N], for for_each_contact (the mesh
    // slots hold only each mesh's sum).
    double overlap = 0.0;
    Vec3 force = Vec3::Zero();
  };
  static ContactHistory carried_mesh_history(const std::vector<MeshContactState>& hist, const MeshContactState& now,
                                             const std::vector<MeshContact>& contacts);
  std::vector<MeshWall> meshes_;
  std::vector<std::pair<Vec3, Vec3>> mesh_box_;
  std::vector<std::vector<MeshContactState>> mesh_hist_;
  std::vector<Vec3> mesh_slot_;
  double mesh_reach_ = -1.0;
  double mesh_grid_skin_ = 0.0;    // the skin the meshes' grid cells were widened by [m]
  std::vector<char> mesh_near_;    // per (particle, mesh), i·n_meshes + k: within reach at the last build
  bool mesh_near_valid_ = false;   // no mesh has moved and no particle been added since that build

  // Walls and their per-(particle, wall) state, index i·n_walls + k.
  std::vector<PlaneWall> walls_;
  std::vector<ContactHistory> wall_hist_;
  std::vector<Vec3> wall_slot_;
  std::vector<char> wall_active_;
  std::vector<double> wall_jkr_len_;  // s_δ per (particle, wall)
  std::vector<double> mesh_jkr_len_;  // s_δ per (particle, mesh)

  // Periodicity.
  std::array<bool, 3> periodic_{false, false, false};
  Vec3 box_lo_ = Vec3::Zero(), box_hi_ = Vec3::Zero();

  // Half neighbour list in CSR form (j > i within row i, sorted by j), and its transpose.
  std::vector<std::uint32_t> row_start_, pair_i_, pair_j_;
  // Image code per pair (image_code); 32 bits wide, since one narrow array in the plain kernel's loop
  // makes GCC vectorise it 64 pairs at a time, spilling most of its registers.
  std::vector<std::uint32_t> pair_shift_;
  // Per-pair constants and histories of the general law; the plain kernel (plain_pairs_) keeps only
  // the tangential spring δ_t, in pair_spring_, so that its pair loop streams 24 bytes of history, not 72.
  std::vector<double> pair_cut2_;     // (R_i + R_j + JKR release gap)²
  std::vector<double> pair_jkr_len_;  // s_δ per pair
  std::vector<ContactHistory> pair_hist_;
  std::vector<Vec3> pair_spring_, pair_spring_next_;  // δ_t, and the plain kernel's output buffer
  // The plain kernel's result per pair, one cache line, so that the row sums read one line per pair
  // (an array per field would make the transposed sums read one line per field).
  struct alignas(64) PlainPairResult {
    double force[3];   // on i [N]
    double overlap;    // δ [m]
    double moment[3];  // n × F_t [N]: the torque on i is −(R_i − δ/2)·this, on j −(R_j − δ/2)·this
    double unused;
  };
  std::vector<PlainPairResult> pair_out_;
  // With two or more thread shares, the plain kernel's j sides that a share's rows read from pairs
  // of another share's rows (the cross pairs, along the faces between shares; always read by the
  // later share, since a pair's row is its lower index). Every such line was written by the other
  // core, and a line moving between cores is slow (experiments/core-latency); read in transpose
  // order they were scattered over the other share's lines. So the kernel
  // copies each cross pair's line, right after computing it, to pair_out_[copy] (past the n_pairs
  // lines, in the order the reading share takes them), and the reading share streams them:
  // tr_line_[q] is the line transpose entry q reads, tr_pair_[q] itself or its copy. Same values,
  // so the same bits.
  struct CrossLine {
    std::uint32_t pair, copy;
  };
  std::vector<CrossLine> cross_lines_;  // sorted by pair
  std::vector<std::uint32_t> tr_line_;
  std::vector<double> radius_inv_mass_;  // (R, 1/m) per particle for the plain kernel's pair blocks, set at each rebuild
  std::vector<PairSlot> pair_slot_;  // general law only (empty for the plain kernel), as pair_active_
  std::vector<char> pair_active_;
  std::vector<std::uint32_t> tr_start_, tr_pair_;

  double skin_ = 0.0;
  // No pair uses JKR, e(v) or rolling: the force loop's plain Hertz–Mindlin kernel applies (the
  // table is fixed at construction, so this is decided once).
  bool plain_pairs_ = true;
  bool implicit_rolling_ = false;  // some pair has implicit type A: the kicks apply roll_moment_
  std::size_t contact_count_ = 0;
  std::size_t rebuilds_ = 0;
  std::size_t reorders_ = 0;
  std::size_t next_reorder_rebuild_ = 1;
  // The work-stealing shares of the force loops (plain kernel, row sums, pass 2), reset at every
  // step and kept so that a step allocates nothing.
  core::StealingShares kernel_chunks_, row_chunks_, j_side_chunks_;
  // The barrier between the force region's passes, and each thread's largest |x − x_build|² [m²]
  // after the fused opening kick (a line each, as every thread writes its own).
  core::SpinBarrier pass_barrier_;
  // The team of the step being made (team_size()), chosen by team_sizer_ when options_.adapt_threads.
  core::TeamSizer team_sizer_;
  struct alignas(64) DriftSlot {
    double max_disp2 = 0.0;
  };
  std::vector<DriftSlot> drift_slots_;
  // Instability found during a parallel loop, reported afterwards.
  double worst_overlap_ratio_ = 0.0;
  bool non_finite_ = false;
};

}  // namespace demcal::dem
