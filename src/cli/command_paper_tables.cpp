// demcal paper-tables: the paper's statistical tables regenerated from data/paper/.
#include <iostream>

#include "commands.hpp"
#include "demcal/calib/paper_tables.hpp"
#include "demcal/io/paper_figures.hpp"
#include "demcal/io/report_output.hpp"

namespace demcal::cli {

void add_paper_tables_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("paper-tables", "regenerate the paper's Tables 4, 7, 10, Eq. 17 and its optimum "
                                                 "from its own data, each beside the printed value");
  struct Args { std::string data = std::string(DEMCAL_SOURCE_DIR) + "/data/paper"; bool json = false; std::uint64_t seed = 1; std::string plots; };
  auto args = std::make_shared<Args>();
  cmd->add_option("--data", args->data, "folder with the paper's tables as CSV")->capture_default_str();
  cmd->add_flag("--json", args->json, "print JSON instead of Markdown");
  cmd->add_option("--plots", args->plots, "also draw Fig. 3, a Pareto chart and Fig. 5 (PNG and SVG) into this folder");
  cmd->add_option("--seed", args->seed, "seed for sampling the inversion's solution set")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->callback([args] {
    const auto report = calib::paper_tables({args->data, args->seed, 300});
    if (args->json) std::cout << io::to_json(report).dump(2) << "\n";
    else io::write_markdown(report, std::cout);
    if (!args->plots.empty())
      for (const auto& f : io::paper_figures(args->data, args->plots)) std::cerr << "demcal: wrote " << f << "\n";
  });
}

}  // namespace demcal::cli
