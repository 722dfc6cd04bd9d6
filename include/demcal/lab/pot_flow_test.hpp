// The empty coating pot's gas field (no particles): the pot of lab/coating_pot.hpp with the gas of
// lab/pot_gas.hpp at one inlet speed u_in [m/s], run for `flow_through_times` × H/u_in (H the pot's
// height [m]) and averaged over the last `average_fraction` of it, for the cross-check against
// OpenFOAM (experiments/airflow-validation/openfoam/).
// Responses: the static-pressure drop Δp = p̄(2.5 mm above the distributor) − p̄(2.5 mm below the
// screen) [Pa] (plane means over the fluid cells) and the centre-line axial speed u_z(r = 0) at 60, 140 and 180 mm [m/s]. Diagnostics:
// the centre line every 2.5 mm and radial lines at those heights every 1 mm (u_z, u_r, k, averaged
// over the four rays ±x, ±y).
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/lab/coating_pot.hpp"
#include "demcal/lab/pot_gas.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::lab {

struct PotFlowConfig {
  CoatingPot pot;
  double inlet_velocity = 3.5;    // [m/s]
  double flow_through_times = 8;  // the run lasts this many H/u_in
  double average_fraction = 0.5;  // the share of the run, at its end, the fields are averaged over
  PotGasSettings gas;
  bool progress = true;
};

class PotFlowTest : public VirtualTest {
public:
  explicit PotFlowTest(PotFlowConfig c);
  std::string name() const override { return "pot-flow"; }
  std::vector<std::string> factors() const override { return {}; }
  std::vector<std::string> responses() const override {
    return {"pressure_drop", "centre_velocity_z060", "centre_velocity_z140", "centre_velocity_z180"};
  }

protected:
  Responses evaluate(const core::ParameterSet& params, const std::vector<double>& factor_values,
                     const RunOptions& options) const override;

private:
  PotFlowConfig config_;
};

// Keys: geometry (path or object, required), inlet_velocity [m/s], flow_through_times,
// average_fraction, progress, and the gas keys of lab/pot_gas.hpp.
void from_json(const nlohmann::json& j, PotFlowConfig& c);

}  // namespace demcal::lab
