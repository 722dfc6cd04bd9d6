// demcal export: writes a calibrated parameter set as JSON (schema demcal.parameter-set/1).
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "demcal/calib/paper_calibration.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/parameter_set.hpp"

namespace demcal::cli {

void add_export_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("export", "write a calibrated parameter set as JSON");
  struct Args { std::string from, out, data = std::string(DEMCAL_SOURCE_DIR) + "/data/paper"; bool paper = false; std::uint64_t seed = 1; };
  auto a = std::make_shared<Args>();
  auto* from = cmd->add_option("--from", a->from, "an existing parameter-set JSON: validated and written again");
  auto* paper = cmd->add_flag("--paper-data", a->paper, "derive the set from the paper's tabulated data (no DEM runs)");
  from->excludes(paper);
  cmd->add_option("--data", a->data, "folder with the paper's tables")->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the inversion's solution-set sampling")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--out,-o", a->out, "output file (default: standard output)");
  cmd->callback([a] {
    if (a->from.empty() && !a->paper) throw core::InputError("export", "give --from FILE or --paper-data");
    const core::ParameterSet s = a->paper ? calib::calibrate_from_paper_data({a->data, a->seed})
                                          : core::read_parameter_set(a->from);
    if (a->out.empty()) std::cout << nlohmann::json(s).dump(2) << "\n";
    else {
      core::write_parameter_set(s, a->out);
      std::cerr << "demcal: wrote " << s.parameters.size() << " parameters to " << a->out << "\n";
    }
  });
}

}  // namespace demcal::cli
