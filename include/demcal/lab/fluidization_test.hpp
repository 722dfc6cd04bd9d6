// Minimum fluidization velocity of a dense bed of red clover seeds or of coating-powder parcels
// (issue 27): the seed clumps (or the coarse-grained powder parcels, with coarse-grain drag) poured
// into a square column, periodic at its sides (no side walls, so the empty column has no pressure
// drop), on a distributor (a steel plane wall the gas passes through), two-way CFD-DEM
// (dem/cfd_coupling.hpp); the superficial gas velocity U stepped down from a fluidized state to zero
// (defluidization), each step held until the bed's pressure drop settles, then averaged:
//   ΔP(U) = p̄(z₁) − p̄(z₂)  [Pa], p̄ the gas solver's mean pressure over a cell layer, z₁ the centre of
//   the lowest layer of the plenum under the distributor and z₂ that of the top layer (above the bed);
//   W/A = N·m_seed·g / L²  [Pa], the bed's weight over the cross-section (the gas carries no buoyancy);
//   ε_bed = 1 − N·V_seed/(L²·2·z̄)  [-], z̄ the mean height of the seeds' centres above the distributor.
// U_mf is read off the curve (lab/fluidization_curve.hpp) and set beside Wen–Yu's (d = the clump's
// volume-equivalent diameter, or the real powder particle's: coarse-grain drag makes a parcel bed
// carry the real bed's drag) and Ergun's at ε_bed of the fixed bed's highest step with the seed's
// sphericity ψ (1 for powder).
// The steps are fractions of Wen–Yu's U_mf, so a change of density or gas moves them with it.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/dem/drag.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::lab {

enum class FluidizedBed { seeds, powder };

struct FluidizationConfig {
  FluidizedBed bed = FluidizedBed::seeds;
  double column_width = 3 * min_coupled_cell_size;  // side L of the periodic square column [m]: three cells
  int seeds_quick = 200, seeds_paper = 1000;
  int powder_quick = 600, powder_paper = 3000;      // parcels of the powder bed
  double powder_diameter = powder_particle_diameter;  // the real particle [m]; a parcel is coarse_grain × this
  double coarse_grain = 0;                          // 0: the parameter set's scaling_factor
  // U / U_mf(Wen–Yu) of the steps, strictly decreasing; the first must fluidize the bed. Empty: the
  // bed's default (steps() below).
  std::vector<double> velocity_fractions;
  double settle_time = 0.2;                         // the first step: the poured seeds fall and fluidize [s]
  double hold_time_quick = 0.1, hold_time_paper = 0.25;  // every later step [s]
  double average_fraction = 0.5;                    // the last share of each step averaged [-]
  double cell_size = min_coupled_cell_size;    // gas cells [m]: L / round(L / cell_size)
  int plenum_cells = 2;                             // gas layers under the distributor
  int dem_steps_per_coupling = 50;
  // The fixed bed's points have ΔP below this × W/A: nearer W/A a step's bed starts to move (its voidage
  // rises, its ΔP wavers) and bends the line.
  double fixed_bed_fraction = 0.7;
  dem::DragCorrelation drag = dem::DragCorrelation::gidaspow;
  dem::ShapeCorrection seed_shape = dem::ShapeCorrection::haider_levenspiel;
  bool model_b_drag = true;                         // dem::CfdCouplingOptions::model_b_drag
  double gas_density = dem::air_density_20c;        // [kg/m³]
  double gas_viscosity = dem::air_viscosity_20c;    // [Pa·s]
  double max_overlap_fraction = 0.3;                // seeds thrown about by a slugging bed
  bool progress = true;                             // a line on stderr per velocity step

  const std::vector<double>& steps() const;  // velocity_fractions, or the bed's default
};

// The seed bed's U_mf in a narrow column lies above Wen–Yu's (docs/lab-tests.md); 6 × stays at half
// the seed's terminal speed.
inline const std::vector<double> seed_bed_velocity_fractions{6.0, 4.5, 3.5, 2.8, 2.4, 2.1, 1.8, 1.55, 1.3, 1.1, 0.9, 0.7, 0.5, 0.3};
// Parcels poured on a lattice stay a loose stack (ε 0.69) up to 8 × Wen–Yu: the first step blows the
// bed against the screen (40 ×, below the real particle's terminal speed) and it falls back fluidized.
inline const std::vector<double> powder_bed_velocity_fractions{40, 10, 8, 6, 4.5, 3.5, 2.8, 2.2, 1.8, 1.5, 1.25, 1.05, 0.85, 0.65, 0.45, 0.25};

class FluidizationTest : public VirtualTest {
public:
  explicit FluidizationTest(FluidizationConfig c = {});
  std::string name() const override { return "fluidization"; }
  std::vector<std::string> factors() const override;
  std::vector<std::string> responses() const override { return {"minimum_fluidization_velocity", "plateau_over_weight"}; }

protected:
  Responses evaluate(const core::ParameterSet& params, const std::vector<double>& factor_values,
                     const RunOptions& options) const override;

private:
  FluidizationConfig config_;
};

// Keys: bed ("seeds" | "powder"), column_width_mm, seeds_quick, seeds_paper, powder_quick,
// powder_paper, powder_diameter_mm, coarse_grain, velocity_fractions, settle_time, hold_time_quick,
// hold_time_paper, average_fraction, cell_size_mm, plenum_cells, dem_steps_per_coupling,
// fixed_bed_fraction, drag, seed_shape, model_b_drag, gas_density, gas_viscosity, max_overlap_fraction,
// progress. InputError naming "fluidization.<key>" and its range for anything else or out of range.
void from_json(const nlohmann::json& j, FluidizationConfig& c);

}  // namespace demcal::lab
