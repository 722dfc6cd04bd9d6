#include "demcal/lab/registry.hpp"

#include "demcal/core/error.hpp"
#include "demcal/lab/repose_test.hpp"
#include "demcal/lab/seed_tests.hpp"
#include "demcal/lab/suspension_test.hpp"
#include "demcal/lab/mixing_test.hpp"
#include "demcal/lab/fluidization_test.hpp"
#include "demcal/lab/pot_flow_test.hpp"

namespace demcal::lab {

const std::vector<std::string>& virtual_test_names() {
  static const std::vector<std::string> names{"rebound", "incline", "rolling", "repose", "suspension", "mixing", "fluidization", "pot-flow"};
  return names;
}

std::unique_ptr<VirtualTest> make_virtual_test(const std::string& name, const nlohmann::json& config) {
  if (name == "rebound") return std::make_unique<ReboundTest>(config.get<ReboundConfig>());
  if (name == "incline") return std::make_unique<InclineTest>(config.get<InclineConfig>());
  if (name == "rolling") return std::make_unique<RollingTest>(config.get<RollingConfig>());
  if (name == "suspension") return std::make_unique<SuspensionTest>(config.get<SuspensionConfig>());
  if (name == "fluidization") return std::make_unique<FluidizationTest>(config.get<FluidizationConfig>());
  if (name == "mixing") {
    if (!config.contains("geometry"))
      throw core::InputError("mixing.geometry", "is required: a coating-pot file (data/geometry/coating_pot.json) or its object");
    return std::make_unique<MixingTest>(config.get<MixingConfig>());
  }
  if (name == "pot-flow") {
    if (!config.contains("geometry"))
      throw core::InputError("pot-flow.geometry", "is required: a coating-pot file (data/geometry/coating_pot.json) or its object");
    return std::make_unique<PotFlowTest>(config.get<PotFlowConfig>());
  }
  if (name == "repose") {
    if (!config.contains("geometry"))
      throw core::InputError("repose.geometry", "is required: a repose-geometry file (data/geometry/ft104b_repose.json) or its object");
    return std::make_unique<ReposeTest>(config.get<ReposeTestConfig>());
  }
  std::string known;
  for (const auto& n : virtual_test_names()) known += (known.empty() ? "" : ", ") + n;
  throw core::InputError("test", "'" + name + "' is not a virtual test; allowed: " + known);
}

}  // namespace demcal::lab
