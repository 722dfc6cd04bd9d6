// Volume-averaged incompressible gas flow on a uniform Cartesian grid, for two-way CFD-DEM coupling:
//   ∂ε/∂t + ∇·(ε u) = 0                                                       (continuity, ρ const)
//   ∂(ερu)/∂t + ∇·(ερ u u) = −∇p + ∇·(ε μ_eff ∇u) + f − S,  S = K (u − ū_p)   (momentum) [N/m³]
// ε voidage [-], ρ gas density [kg/m³], u gas velocity [m/s], p pressure [Pa], μ_eff = μ + μ_t [Pa·s],
// f a uniform body force [N/m³] (a driving mean pressure gradient), K the momentum-exchange
// coefficient of the particles in a cell [kg/(m³·s)] and K·ū_p its particle-velocity-weighted part.
//
// The paper (Eq. 10–11) prints both left sides as ∂(φρ)/∂t + ∇(φρu); the momentum equation's left
// side is the one above, and ∇ stands for the divergence ∇·. It also writes ∇(ηφ∇u) for the viscous
// term (the divergence, kept here in that form: the transpose part ∇·(εμ(∇u)ᵀ) is dropped as Eq. 11
// does) and −φρg for gravity, right only with g the magnitude and z up; as a vector equation the
// term is +ερg with g the gravity vector (pointing down).
// Gravity on the gas is left out: in an incompressible gas it only adds the hydrostatic head
// ρ_g·g·Δz to p (≈ 4 Pa over a 0.3 m pot), which moves nothing; the pressure printed here is the
// dynamic pressure. Pressure enters as −∇p (the paper's form, "model B"): particles feel drag only,
// no −V_p∇p buoyancy; the neglected buoyancy is ρ_g/ρ_s ≈ 10⁻³ of their weight.
//
// Turbulence: laminar (molecular μ plus an optional constant eddy viscosity), or the paper's standard
// k–ε model with wall functions (k_epsilon.hpp): μ_t = ρC_μk²/ε per cell, and at a wall the momentum
// equation sees the wall-function viscosity instead of μ. The dispersion of particles by the gas's
// fluctuations (a random walk on k) is not modelled: particles feel the mean gas velocity.
//
// Scheme: staggered (MAC) grid, p and ε at cell centres, each velocity component on the cell faces
// normal to it; fractional-step projection per time step Δt:
//   predictor  (ε^{n+1}ρ + ΔtK) u* = ε^nρ u^n + Δt[−∇·(ερuu) + ∇·(εμ_eff∇u) + f + Kū_p]
//              (first-order upwind advection in flux form, explicit central viscous term, drag
//              point-implicit so a large K is stable);
//   pressure   ∇·(ε Δt/(ερ + ΔtK) ∇p) = ∇·(ε u*) + (ε^{n+1} − ε^n)/Δt,
//   corrector  u^{n+1} = u* − Δt/(ερ + ΔtK) ∇p,
// so the drag acts on u^{n+1} and a steady state satisfies the momentum equation exactly. All fluxes
// are face fluxes, so without walls, inlets and outlets Σ ερuV changes only by f and S (periodic box).
// The pressure equation is symmetric positive definite and solved by conjugate gradient with an
// incomplete-Cholesky preconditioner reused across steps (pressure_solver.hpp); with no outlet one
// cell's pressure is pinned at 0.
// k and ε are cell-centred, advected upwind with the projected face fluxes, diffused explicitly, and
// their destruction terms are point-implicit, so they stay positive.
// Stable step: Δt·(Σ_a max|u_a|/Δ + 6ν_eff/(ε_min Δ²)) ≤ CFL (upwind advection + explicit diffusion),
// ν_eff the largest of (μ + μ_t)/ρ and the wall-function viscosity over /ρ over the cells.
#pragma once
#include <array>
#include <cstddef>
#include <functional>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "demcal/dem/contact_law.hpp"
#include "demcal/dem/drag.hpp"
#include "demcal/dem/k_epsilon.hpp"
#include "demcal/dem/pressure_solver.hpp"

namespace demcal::dem {

struct GasGrid {
  Vec3 origin = Vec3::Zero();     // low corner of the box [m]
  double cell_size = 0.0;               // Δ, cubic cells [m]
  std::array<int, 3> cells{0, 0, 0};    // nx, ny, nz
};

enum class GasBoundaryKind { wall, inlet, outlet, periodic };

// Box faces: 2·axis + (0 low, 1 high).
enum class BoxFace { x_low = 0, x_high = 1, y_low = 2, y_high = 3, z_low = 4, z_high = 5 };

struct GasBoundary {
  GasBoundaryKind kind = GasBoundaryKind::wall;
  Vec3 velocity = Vec3::Zero();  // inlet: gas velocity entering [m/s]
  // inlet: the inlet covers the fluid face cells whose face centre satisfies this (a circular inlet);
  // empty: the whole face. Face cells outside it are walls.
  std::function<bool(const Vec3&)> region;
};

struct GasFlowOptions {
  double density = air_density_20c;      // ρ [kg/m³]
  double viscosity = air_viscosity_20c;  // μ [Pa·s]
  double eddy_viscosity = 0.0;           // μ_t, constant [Pa·s]
  double min_voidage = 0.35;             // ε is clipped to [min_voidage, 1]
  double cfl = 0.5;                      // stability number of the step limit (≤ 1)
  double max_time_step = 1e-2;           // cap on a sub-step [s]
  double pressure_tolerance = 1e-10;     // relative residual of the pressure solve
  int pressure_max_iterations = 5000;
  Vec3 body_force = Vec3::Zero();  // f [N/m³]
  TurbulenceOptions turbulence;
};

// (cell, weight) of the trilinear stencil on cell centres, restricted to fluid cells, Σ weight = 1.
struct CellWeight {
  std::size_t cell = 0;
  double weight = 0.0;
};
struct CellStencil {
  std::array<CellWeight, 8> entries{};
  int count = 0;  // 0: the point is outside the domain or has no fluid cell around it
};

class GasFlow {
public:
  // Throws core::InputError naming the field for a bad grid or options.
  explicit GasFlow(const GasGrid& grid, GasFlowOptions options = {});

  // Boundaries (all walls by default). Periodic applies to both faces of the axis.
  void set_boundary(BoxFace face, GasBoundary boundary);
  void set_periodic(int axis);
  // Marks solid every cell whose centre satisfies inside (walls of a cylinder, cone... in the box).
  void mark_solid(const std::function<bool(const Vec3&)>& inside);
  void set_body_force(const Vec3& f);

  // Grid.
  const GasGrid& grid() const { return grid_; }
  const GasFlowOptions& options() const { return options_; }
  std::size_t cell_count() const { return voidage_.size(); }
  std::size_t cell_index(int i, int j, int k) const;
  std::array<int, 3> cell_coordinates(std::size_t c) const;
  Vec3 cell_centre(std::size_t c) const;
  double cell_volume() const { return grid_.cell_size * grid_.cell_size * grid_.cell_size; }
  // The cell holding x (periodic axes wrap), or −1 outside the box.
  long cell_of(const Vec3& x) const;
  bool is_fluid(std::size_t c) const { return !solid_[c]; }
  bool is_periodic(int axis) const { return periodic_[axis]; }
  CellStencil stencil(const Vec3& x) const;

  // Fields set by the caller. Voidage per cell, clipped to [min_voidage, 1] (one value per cell);
  // before the first step it is also the initial state, so it drives no ∂ε/∂t.
  void set_voidage(std::span<const double> voidage);
  // K [kg/(m³·s)] and K·ū_p [N/m³] per cell, held until changed.
  void set_momentum_exchange(std::span<const double> coefficient, std::span<const Vec3> coefficient_times_particle_velocity);
  // Sets u on every open face from a field of the face centre, then projects it divergence-free.
  void set_velocity(const std::function<Vec3(const Vec3&)>& velocity);
  // k–ε: uniform initial k [m²/s²] and ε [m²/s³]. Without it the first step starts from the first
  // inlet's values, and a box without an inlet is an InputError.
  void set_turbulence(double k, double epsilon);

  // Time stepping.
  double stable_time_step() const;
  // One step; throws core::InputError ("gas.time_step") if dt exceeds stable_time_step().
  void step(double dt);
  // Sub-steps of at most stable_time_step() covering dt_total exactly.
  void advance(double dt_total);
  double time() const { return time_; }
  long steps() const { return steps_; }

  // Field accessors.
  double voidage(std::size_t c) const { return voidage_[c]; }
  // k [m²/s²], ε [m²/s³] (0 when laminar) and μ + μ_t [Pa·s] of a cell.
  double turbulent_kinetic_energy(std::size_t c) const { return k_.empty() ? 0.0 : k_[c]; }
  double turbulent_dissipation(std::size_t c) const { return dissipation_.empty() ? 0.0 : dissipation_[c]; }
  double effective_viscosity(std::size_t c) const { return mu_eff_[c]; }
  double pressure(std::size_t c) const { return pressure_[c]; }
  Vec3 cell_velocity(std::size_t c) const;   // face average at the centre [m/s]
  Vec3 velocity_at(const Vec3& x) const;  // trilinear in cell-centre velocities
  // Cell-centre velocity averaged over the last advance() (the velocity the implicit drag acted on).
  Vec3 mean_cell_velocity_of_last_advance(std::size_t c) const;
  // Velocity on face `index` (lexicographic over (n_axis+1)·n·n) normal to axis [m/s].
  double face_velocity(int axis, std::size_t index) const { return u_[axis][index]; }

  // Σ ρ ε u V over the velocity control volumes (half volumes on inlet/outlet faces) [kg·m/s].
  Vec3 momentum() const;
  // Mass flow out of the box through a face [kg/s] (negative: inflow).
  double mass_outflow(BoxFace face) const;
  // Largest |(ε^{n+1} − ε^n)/Δt + ∇·(εu)| over fluid cells after the last step, in units of
  // max|u|/Δ (a relative divergence).
  double max_divergence() const;
  // Mean pressure over the fluid cells of the plane axis = coordinate, linear between cell layers.
  double mean_pressure(int axis, double coordinate) const;
  double pressure_drop(int axis, double from, double to) const { return mean_pressure(axis, from) - mean_pressure(axis, to); }
  int last_pressure_iterations() const { return last_iterations_; }
  // Incomplete-Cholesky factorizations and pressure solves so far (pressure_solver.hpp says when a
  // factor is reused).
  long pressure_factorizations() const { return pressure_solver_.factorizations(); }
  long pressure_solves() const { return pressure_solver_.solves(); }

private:
  enum class FaceType : unsigned char { closed, wall, inlet, outlet, free, image };
  void require_classified();
  void classify_faces();
  std::size_t face_index(int axis, const std::array<int, 3>& idx) const;
  // Calls fn(idx, f) for every face normal to `axis`, idx its (i, j, k) and f its index, in index order.
  template <class Fn>
  void for_each_face(int axis, Fn&& fn) const {
    std::array<int, 3> dims{grid_.cells[0], grid_.cells[1], grid_.cells[2]};
    dims[axis] += 1;
    for (int k = 0; k < dims[2]; ++k)
      for (int j = 0; j < dims[1]; ++j)
        for (int i = 0; i < dims[0]; ++i) {
          const std::array<int, 3> idx{i, j, k};
          fn(idx, face_index(axis, idx));
        }
  }
  long neighbour_cell(std::size_t c, int axis, int side) const;  // −1 outside (non-periodic)
  std::size_t cell_face(std::size_t c, int axis, int side) const;  // canonical (periodic image → 0)
  double face_voidage(int axis, std::size_t f) const;
  double face_exchange(int axis, std::size_t f, const std::vector<double>& per_cell) const;
  void predict(double dt);
  void project(double dt, bool initial);
  void solve_pressure(double dt, bool initial);
  // The velocity u_a one cell beyond face idx along b (ghost values at boundaries); *wall is set when
  // a no-slip wall lies half a cell away.
  double tangential_value(int a, const std::array<int, 3>& idx, int b, int side, bool* wall = nullptr) const;
  bool turbulent() const { return options_.turbulence.model == GasTurbulence::k_epsilon; }
  // gas_turbulence.cpp: k–ε.
  void initialise_turbulence();
  void refresh_viscosity();
  void update_turbulence(double dt);
  double ghost_cell_velocity(std::size_t c, int a, int b, int side) const;  // u_a of c's neighbour along b
  double production(std::size_t c) const;                                    // G_k of an interior cell [W/m³]
  double wall_cell_production(std::size_t c) const;                          // G_k of the wall functions [W/m³]
  double max_abs_velocity(int axis) const;

  GasGrid grid_;
  GasFlowOptions options_;
  std::array<bool, 3> periodic_{false, false, false};
  std::array<GasBoundary, 6> boundary_{};
  std::vector<char> solid_;
  std::vector<double> voidage_, previous_voidage_, pressure_;
  std::vector<double> exchange_k_;
  std::array<std::vector<double>, 3> exchange_ku_;
  std::array<std::vector<double>, 3> u_, u_star_, face_a_;   // per axis: faces
  std::array<std::vector<FaceType>, 3> face_type_;
  std::array<std::vector<double>, 3> u_mean_;                 // time-integrated over the last advance
  std::vector<double> k_, dissipation_;                       // per cell, k–ε only
  std::vector<double> mu_eff_, mu_wall_;                      // per cell: μ + μ_t, and the viscosity a wall sees
  std::vector<unsigned char> wall_sides_;                     // per cell: bit 2a + (side > 0) set for a wall face
  std::array<double, 6> inlet_k_{}, inlet_dissipation_{};     // per box face
  double max_mu_eff_ = 0.0;
  bool turbulence_set_ = false;
  double mean_span_ = 0.0;
  bool classified_ = false;
  bool has_outlet_ = false;
  double time_ = 0.0;
  long steps_ = 0;
  double last_dt_ = 0.0;
  int last_iterations_ = 0;
  PressureSolver pressure_solver_;
  double max_divergence_ = 0.0;
};

const char* keyword(GasBoundaryKind kind);

}  // namespace demcal::dem
