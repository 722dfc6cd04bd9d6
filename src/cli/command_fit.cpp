// demcal fit data.csv: least-squares response model with ANOVA, lack of fit and coefficients.
#include <iostream>

#include "commands.hpp"
#include "demcal/calib/inversion.hpp"
#include "demcal/core/csv.hpp"
#include "demcal/core/error.hpp"
#include "demcal/doe/serialize.hpp"
#include "demcal/io/fit_output.hpp"

namespace demcal::cli {

void add_fit_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("fit", "fit a response model to a CSV of runs and print its ANOVA");
  struct Args {
    std::string csv, response, model = "quadratic", units = "coded";
    std::vector<std::string> factors, coding;
    bool json = false, curvature = false, allow_aliased = false;
    std::optional<double> target;
    double tolerance = 1e-3;
    std::uint64_t seed = 1;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("data", a->csv, "CSV with one row per run ('#' lines are comments)")->required();
  cmd->add_option("--model", a->model, "linear | interaction | quadratic")->capture_default_str();
  cmd->add_option("--response,-y", a->response, "response column (default: the last column)");
  cmd->add_option("--factors", a->factors, "factor columns, comma-separated (default: all but the response and "
                                           "no/run/std_order)")->delimiter(',');
  cmd->add_option("--coding", a->coding, "NAME=LOW:HIGH per factor: natural-unit coefficients (repeatable)");
  cmd->add_option("--units", a->units, "units of the factor columns: coded | natural (natural needs --coding)")
      ->check(CLI::IsMember({"coded", "natural"}))->capture_default_str();
  cmd->add_flag("--curvature", a->curvature, "add a centre-point curvature term (two-level designs with centre points)");
  cmd->add_flag("--allow-aliased", a->allow_aliased, "fit the estimable terms of a singular design instead of failing");
  cmd->add_flag("--json", a->json, "print JSON instead of Markdown");
  cmd->add_option("--target", a->target, "invert the fitted model to this response value inside the design cube");
  cmd->add_option("--tolerance", a->tolerance, "|prediction - target| that counts as reached")->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed for sampling the solution set")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->callback([a] {
    const auto order = stats::parse_model_order(a->model, "--model");
    const auto table = core::CsvTable::read(a->csv);
    std::string response = a->response.empty() ? table.header().back() : a->response;
    table.column_index(response);
    std::vector<std::string> factors = a->factors;
    if (factors.empty())
      for (const auto& h : table.header())
        if (h != response && h != "no" && h != "run" && h != "std_order") factors.push_back(h);
    if (factors.empty()) throw core::InputError(a->csv, "no factor columns besides the response");
    std::optional<doe::Coding> coding;
    if (!a->coding.empty()) {
      std::vector<doe::Factor> fs;
      for (const auto& name : factors) {
        bool found = false;
        for (const auto& spec : a->coding) {
          auto f = doe::parse_factor_spec(spec, "--coding " + spec);
          if (f.name == name) fs.push_back(f), found = true;
        }
        if (!found) throw core::InputError("--coding", "no coding given for factor " + name);
      }
      coding = doe::Coding(fs);
    }
    Eigen::MatrixXd x = table.numeric_columns(factors);
    if (a->units == "natural") {
      if (!coding) throw core::InputError("--units", "natural units need --coding NAME=LOW:HIGH for every factor");
      x = coding->to_coded(x);
    }
    const Eigen::VectorXd y = table.numeric_column(response);
    auto terms = stats::ResponseModel::of_order(factors, order).terms();
    if (a->curvature) terms.push_back(stats::Term{{}, true});
    const stats::ResponseModel model(factors, terms);
    auto report = io::make_fit_report(response, stats::fit(model, x, y, {a->allow_aliased}), coding);
    if (a->target) {
      calib::InversionOptions o;
      o.tolerance = a->tolerance;
      o.seed = a->seed;
      report.inversion = calib::invert({calib::model_target(response, report.model, *a->target)},
                                       model.factor_count(), o);
      report.target = *a->target;
    }
    if (a->json) std::cout << io::to_json(report).dump(2) << "\n";
    else io::write_markdown(report, std::cout);
  });
}

}  // namespace demcal::cli
