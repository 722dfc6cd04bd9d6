// Two-way CFD-DEM coupling of a dem::System with a GasFlow through drag (the paper's Eq. 12:
// S = Σ F_D / V per cell), once every coupling interval Δt_c = N·Δt_DEM [s]:
//   ε_c = 1 − Σ_p w_pc·V_p / V_cell                    voidage by cloud-in-cell deposit [-]
//   K_p = law.coefficient(|u(x_p) − v_p|, d_p, ε(x_p), h) / ε(x_p)  per particle [kg/s]: the law's
//         model-A coefficient made model B's for a gas that feels −∇p (model_b_drag, the default)
//   K_c = Σ_p w_pc·K_p / V_cell [kg/(m³·s)],  (K ū_p)_c = Σ_p w_pc·K_p·v_p / V_cell [N/m³]
//   the gas advances Δt_c with S = K_c·(u − ū_p) implicit in u;
//   F_p = K_p·(ũ(x_p) − v_p) [N], held on particle p for the N DEM steps that follow,
// w_pc the trilinear weights of x_p on the cell centres (GasFlow::stencil, the same for deposit and
// interpolation), V_p = π d³/6 the volume of a free sphere or of a clump's volume-equivalent sphere
// at its centre of mass (clump members are not deposited one by one), ũ the cell-centre gas velocity
// averaged over the gas advance. Because the gas feels K_f·(u_f − ū_p,f) on its faces with K_f the
// half-sums of the adjacent cells' K_c, Σ_f V·K_f·u_f = Σ_c V·K_c·u_c, so the momentum the gas loses
// over the interval equals Σ_p F_p·Δt_c, the momentum the particles gain (Newton's third law, to
// round-off). The particle velocity v_p and position in K_p and the deposit are those at the start
// of the interval; the gas step goes first so the particles feel the velocity the gas ends up with.
//
// The cloud-in-cell deposit spreads a particle over the 8 cells around it, so voidage changes
// smoothly as it crosses a face; the cells must be at least as large as the largest particle
// (checked). Particles outside the gas box (a non-periodic axis) feel no gas and leave no voidage.
// The particle side is explicit: Δt_c must stay below every particle's drag relaxation time m_p/K_p
// (checked, the error names the particle).
#pragma once
#include <cstddef>
#include <vector>

#include "demcal/dem/drag.hpp"
#include "demcal/dem/gas_flow.hpp"
#include "demcal/dem/system.hpp"

namespace demcal::dem {

struct CfdCouplingOptions {
  int dem_steps_per_coupling = 10;  // N
  DragLaw drag;
  // A drag law per material (a seed's shape correction, the powder's sphere); empty: `drag` for all.
  std::vector<DragLaw> drag_by_material;
  // Coarse-grain factor h per material (a parcel of diameter d stands for h³ particles of d/h);
  // empty: System::scaling().factor for every particle.
  std::vector<double> coarse_grain_by_material;
  // Divide every K_p by the local voidage ε_g. The gas here feels −∇p (model B), so the particles
  // must take the bed's whole pressure drop by drag; the correlations (Gidaspow's Ergun and Wen–Yu)
  // give the model-A coefficient, whose gas feels −ε_g∇p, and β_B = β_A/ε_g (Zhou et al., JFM 661,
  // 2010). Off, a fixed bed's pressure drop is ε_g times Ergun's (lab/fluidization_test.hpp).
  bool model_b_drag = true;
};

class CfdCoupling {
public:
  // Sets the gas voidage from the particles present. Throws core::InputError naming the field for
  // bad options or cells smaller than a particle. Both objects must outlive the coupler.
  CfdCoupling(System& dem, GasFlow& gas, CfdCouplingOptions options = {});

  // One coupling interval: voidage and drag from the current particles, gas advance, N DEM steps.
  void step();
  void run(long intervals) {
    for (long k = 0; k < intervals; ++k) step();
  }

  // N·Δt_DEM [s].
  double interval() const;
  long steps() const { return steps_; }
  const CfdCouplingOptions& options() const { return options_; }

  // Coupled units: free spheres and clumps, in that order (free spheres by ascending index).
  std::size_t unit_count() const { return units_.size(); }
  // Drag force set on free sphere i / clump b at the last step [N] (zero before the first step).
  Vec3 particle_drag(std::size_t i) const;
  Vec3 body_drag(std::size_t b) const;
  // Local voidage ε(x_p) at the last step [-].
  double particle_voidage(std::size_t i) const;
  // Σ ρ ε u V of the gas + Σ m v of the particles [kg·m/s].
  Vec3 total_momentum() const { return gas_.momentum() + dem_.momentum(); }

private:
  struct Unit {
    bool body = false;
    std::size_t index = 0;  // particle or body
    Vec3 position = Vec3::Zero(), velocity = Vec3::Zero();
    std::size_t material = 0;
    double diameter = 0.0, volume = 0.0, mass = 0.0, coarse_grain = 1.0;
    double coefficient = 0.0, voidage = 1.0;
    Vec3 force = Vec3::Zero();
    CellStencil stencil;
  };
  void gather_units();
  void deposit_voidage();
  const Unit* find(bool body, std::size_t index) const;

  System& dem_;
  GasFlow& gas_;
  CfdCouplingOptions options_;
  std::vector<Unit> units_;
  std::vector<long> unit_of_particle_, unit_of_body_;
  std::vector<double> solid_volume_, coefficient_, voidage_;
  std::vector<Vec3> coefficient_velocity_;
  long steps_ = 0;
};

}  // namespace demcal::dem
