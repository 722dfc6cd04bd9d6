// Seed–powder mixing in the fluidized coating pot (the paper's section 4, Figure 8): seeds and powder
// parcels loaded in two layers (seeds below) in the pot of lab/coating_pot.hpp, fluidized by air
// entering the distributor at each inlet speed u_in, two-way coupled CFD-DEM (dem/cfd_coupling.hpp);
// every sample interval the powder's coefficient of variation C_v and the Lacey index M of the
// positions on bins five mean diameters wide (lab/mixing_index.hpp, Eq. 18–19).
// Responses: the inlet speed with the largest M averaged over the last `final_fraction` of the run,
// and that M and C_v. The layered start makes M begin near 0, so the time series show mixing develop.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/dem/drag.hpp"
#include "demcal/lab/coating_pot.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/pot_gas.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::lab {

struct MixingConfig {
  CoatingPot pot;                                           // from data/geometry/coating_pot.json
  std::vector<double> inlet_velocities{2.0, 3.5, 5.0, 8.0};  // [m/s], the paper's Figure 8 (and 8 m/s of Figure 7)
  int seeds_quick = 100, seeds_paper = 500;
  int powder_quick = 1000, powder_paper = 5000;  // parcels
  double simulated_time_quick = 0.3, simulated_time_paper = 1.0;  // [s]
  double bin_diameters = 5;          // bin edge in mean particle diameters (the paper: 5)
  double sample_interval = 0.01;     // [s]
  double final_fraction = 0.4;       // the share of the run, at its end, averaged for the responses
  int dem_steps_per_coupling = 50;  // Δt_c = 50·Δt_DEM ≈ 0.15 ms, far below the parcels' drag relaxation m/K ≈ 0.1 s
  dem::DragCorrelation drag = dem::DragCorrelation::gidaspow;
  dem::ShapeCorrection seed_shape = dem::ShapeCorrection::haider_levenspiel;  // ψ of Table 1's ellipsoid
  double powder_diameter = powder_particle_diameter;  // real particle [m]; the parcel is coarse_grain × this
  double coarse_grain = 0;            // 0: the parameter set's scaling_factor
  // Overlap limit of the instability check: parcels blown into the screen at the jet's speed and seeds
  // thrown at 8 m/s overlap more than a settled bed; Hertz stays valid well beyond 10 % of R.
  double max_overlap_fraction = 0.3;
  PotGasSettings gas;                 // grid, turbulence, air
  bool progress = true;               // a line on stderr every tenth of each run
};

class MixingTest : public VirtualTest {
public:
  explicit MixingTest(MixingConfig c);
  std::string name() const override { return "mixing"; }
  std::vector<std::string> factors() const override;
  std::vector<std::string> responses() const override { return {"best_inlet_velocity", "lacey_index", "powder_cv"}; }

protected:
  Responses evaluate(const core::ParameterSet& params, const std::vector<double>& factor_values,
                     const RunOptions& options) const override;

private:
  MixingConfig config_;
};

// Keys: geometry (path or object, required), inlet_velocities [m/s], seeds_quick, seeds_paper,
// powder_quick, powder_paper, simulated_time_quick, simulated_time_paper, cell_size, bin_diameters,
// sample_interval, final_fraction, dem_steps_per_coupling, drag, seed_shape, powder_diameter_mm,
// coarse_grain, max_overlap_fraction, progress, and the gas keys of lab/pot_gas.hpp. The quick profile caps G at lab's quick_shear_modulus.
void from_json(const nlohmann::json& j, MixingConfig& c);

}  // namespace demcal::lab
