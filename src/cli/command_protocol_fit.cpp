// demcal protocol-fit <test>: the value of one unstated test setting (a --config key) with which demcal's sweep of a
// parameter reproduces a reference sweep from another DEM code (calib/protocol_fit.hpp has the method).
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "demcal/calib/protocol_fit.hpp"
#include "demcal/core/error.hpp"
#include "demcal/io/plot.hpp"
#include "demcal/stats/distributions.hpp"
#include "demcal/stats/sample_summary.hpp"
#include "output.hpp"

namespace demcal::cli {

namespace {

struct Args {
  std::string test, params, config, parameter, values, reference, reference_sd, protocol, range, response, plots,
      data = std::string(DEMCAL_SOURCE_DIR) + "/data/paper", store = ":memory:";
  std::vector<std::string> overrides;
  lab::RunOptions options;
  bool paper = false, json = false;
  int points = 7, replicates = 4, jobs = 0;
  long max_runs = calib::default_max_protocol_runs;
  calib::ProtocolFitOptions fit;
};

void add_options(CLI::App* cmd, Args& a) {
  cmd->add_option("test", a.test, "virtual test (rebound, incline, rolling, repose, ...)")->required();
  auto* params = cmd->add_option("--params", a.params, "parameter-set JSON");
  auto* paper = cmd->add_flag("--paper-data", a.paper, "use the set derived from the paper's tables");
  params->excludes(paper);
  cmd->add_option("--parameter", a.parameter, "the swept parameter, e.g. seed-powder.restitution")->required();
  cmd->add_option("--values", a.values, "comma-separated values of the swept parameter (x_i)")->required();
  cmd->add_option("--reference", a.reference, "comma-separated responses of the reference sweep, one per value, in "
                                              "display units (mm for lengths, deg for angles)")->required();
  cmd->add_option("--reference-sd", a.reference_sd, "the reference's own sd: one value, or one per value (display units); "
                                                    "needed when demcal's test is deterministic");
  cmd->add_option("--protocol", a.protocol, "the setting to infer: a key of the test's --config (e.g. drop_height) or a "
                                            "JSON pointer (/a/b), in the config's unit")->required();
  cmd->add_option("--range", a.range, "LO,HI: the setting's range, in the config's unit")->required();
  cmd->add_option("--points", a.points, fmt::format("grid values of the setting (K), 3..{}", calib::max_protocol_points))
      ->capture_default_str();
  cmd->add_option("--replicates", a.replicates, "seeds per grid point and value (the same at every one)")->capture_default_str();
  cmd->add_option("--degree", a.fit.degree, "degree of the polynomial in the setting, 1..3")->capture_default_str();
  cmd->add_option("--response", a.response, "the response to match (default: the test's first)");
  cmd->add_option("--max-runs", a.max_runs, "refuse a grid of more runs (points x values x replicates)")->capture_default_str();
  cmd->add_option("--jobs", a.jobs, "replicates run at once, sharing the cores; 0: one per core")->capture_default_str()->check(CLI::Range(0, 1024));
  cmd->add_option("--store", a.store, "run-store file: finished runs survive a kill and are reused");
  cmd->add_option("--set", a.overrides, "NAME=VALUE: override another parameter (repeatable)");
  cmd->add_option("--config", a.config, "JSON file with the test's other settings");
  cmd->add_option("--seed", a.options.seed, "first seed of the replicates")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--profile", a.options.profile, "quick | paper")->capture_default_str();
  cmd->add_option("--max-particle-steps", a.options.max_particle_steps, "refuse a run whose estimated steps x particles exceed this")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e18));
  cmd->add_flag("--json", a.json, "print the result as JSON (SI units)");
  cmd->add_option("--plots", a.plots, "directory for the figure (reference, demcal's curve at the best value and the grid's ends)");
}

std::string grid_markdown(const calib::ProtocolGrid& grid, const DisplayUnit& u) {
  const auto& s = grid.sweep;
  std::string out = fmt::format("## demcal's grid: {} (mean ± se, {}; columns: {})\n\n| {} |", s.response, u.name, s.parameter,
                                s.protocol);
  for (double x : s.values) out += fmt::format(" {:g} |", x);
  out += "\n|---|";
  for (std::size_t i = 0; i < s.values.size(); ++i) out += "---|";
  out += "\n";
  for (std::size_t k = 0; k < grid.protocol_values.size(); ++k) {
    out += fmt::format("| {:.4g} |", grid.protocol_values[k]);
    for (const auto& values : grid.runs[k]) {
      const auto summary = stats::summarize_sample(values);
      out += fmt::format(" {:.4g} ± {:.2g} |", summary.mean * u.per_si, summary.se * u.per_si);
    }
    out += "\n";
  }
  return out;
}

std::string fit_markdown(const calib::ProtocolGrid& grid, const calib::ProtocolFit& fit, const DisplayUnit& u) {
  const auto& s = grid.sweep;
  std::string out = fmt::format(
      "\n## Fit\n\nBest {} = {:.4g}, {:g} % interval {:.4g}{} … {:.4g}{} (χ² ≤ χ²_min + {:.3g}); χ² = {:.3g} on {} df, "
      "p = {:.3g}.\n\n",
      s.protocol, fit.best, fit.level * 100, fit.low, fit.open_low ? " (open: the range's end)" : "", fit.high,
      fit.open_high ? " (open: the range's end)" : "", stats::chi2_quantile(fit.level, 1), fit.chi2_min, fit.df, fit.p_value);
  out += fmt::format("| {} | reference ({}) | demcal at {} = {:.4g} ({}) | miss ({}) | polynomial's misfit sd ({}) | lack of fit p |\n",
                     s.parameter, u.name, s.protocol, fit.best, u.name, u.name, u.name);
  out += "|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < fit.curve.size(); ++i) {
    const auto& c = fit.curve[i];
    const auto& sm = fit.smoothing[i];
    out += fmt::format("| {:g} | {:.4g}{} | {:.4g} ± {:.2g} | {:+.3g} | {:.2g} | {} |\n", c.x, c.reference * u.per_si,
                       c.reference_sd > 0 ? fmt::format(" ± {:.2g}", c.reference_sd * u.per_si) : "", c.model * u.per_si,
                       c.model_sd * u.per_si, c.miss() * u.per_si, sm.misfit_sd * u.per_si,
                       std::isnan(sm.lack_of_fit_p) ? "n/a" : fmt::format("{:.3g}", sm.lack_of_fit_p));
  }
  return out + "\n" + calib::protocol_verdict(grid, fit, u.per_si, u.name) + "\n";
}

// x across, the response up: the reference, demcal's curve at the best value with its 95 % band, and the grid's ends.
std::string protocol_figure(const calib::ProtocolGrid& grid, const calib::ProtocolFit& fit, const DisplayUnit& u,
                            const std::string& dir) {
  const auto& s = grid.sweep;
  io::LinePlot p;
  p.title = fmt::format("{}: {} at the fitted {} = {:.4g} (range {:g} .. {:g})", s.base.test, s.response, s.protocol, fit.best,
                        s.low, s.high);
  p.xlabel = s.parameter;
  p.ylabel = fmt::format("{} ({})", s.response, u.name);
  // Short key entries: the plot title names the setting and its values, and a long key would cover the x label.
  const std::string blue = "lc rgb '#1f77b4'", grey = "lc rgb '#999999' dt 3";
  io::Series reference{fit.reference_exact ? "reference" : "reference ± 1.96 sd", s.values, {}, io::Series::Style::points,
                       "lc rgb 'black'", {}, {}};
  io::Series best{"demcal at the fitted value", s.values, {}, io::Series::Style::lines, blue, {}, {}};
  io::Series band_low{"its 95 % band", s.values, {}, io::Series::Style::lines, blue + " dt 2", {}, {}};
  io::Series band_high{"", s.values, {}, io::Series::Style::lines, blue + " dt 2", {}, {}};
  for (const auto& c : fit.curve) {
    reference.y.push_back(c.reference * u.per_si);
    if (!fit.reference_exact) {
      reference.y_low.push_back((c.reference - stats::z_975 * c.reference_sd) * u.per_si);
      reference.y_high.push_back((c.reference + stats::z_975 * c.reference_sd) * u.per_si);
    }
    best.y.push_back(c.model * u.per_si);
    band_low.y.push_back((c.model - stats::z_975 * c.model_sd) * u.per_si);
    band_high.y.push_back((c.model + stats::z_975 * c.model_sd) * u.per_si);
  }
  p.series = {best, band_low, band_high};
  for (double end : {s.low, s.high}) {
    io::Series at_end{end == s.low ? "demcal at the range's ends" : "", s.values, {}, io::Series::Style::lines, grey, {}, {}};
    for (const auto& c : fit.curve_at(end)) at_end.y.push_back(c.model * u.per_si);
    p.series.push_back(at_end);
  }
  p.series.push_back(reference);
  return io::plot(p, (std::filesystem::path(dir) / "protocol-fit").string());
}

void run(const Args& a) {
  const std::vector<double> range = parse_list(a.range, "--range");
  if (range.size() != 2) throw core::InputError("--range", fmt::format("give LO,HI (two numbers), not {} values", range.size()));
  if (!a.plots.empty() && !io::gnuplot_available())
    throw core::InputError("--plots", "gnuplot is not installed (scripts/setup.sh installs it)");
  calib::ProtocolSweep sweep;
  sweep.base = {a.test, with_default_geometry(a.test, load_config(a.config)), load_parameters(a.params, a.paper, a.data), a.options};
  for (const auto& o : a.overrides) apply_override(sweep.base.params, o);
  sweep.parameter = a.parameter;
  sweep.values = parse_list(a.values, "--values");
  sweep.response = a.response;
  sweep.protocol = a.protocol;
  sweep.low = range[0];
  sweep.high = range[1];
  sweep.points = a.points;
  calib::ProtocolReference reference{parse_list(a.reference, "--reference"),
                                     a.reference_sd.empty() ? std::vector<double>{} : parse_list(a.reference_sd, "--reference-sd")};
  calib::check_reference(reference, sweep.values.size());
  calib::check_fit_options(a.fit, a.points);
  calib::ProtocolGridOptions go;
  go.replicates = a.replicates;
  go.jobs = jobs_or_cores(a.jobs);
  go.store_path = a.store;
  go.max_runs = a.max_runs;
  go.progress = [&](const calib::ProtocolGridProgress& p) {
    std::cerr << fmt::format("demcal: grid point {}/{} ({} = {:g}) done, {:.1f} s\n", p.done, p.total, a.protocol, p.protocol_value,
                             p.elapsed);
  };
  const calib::ProtocolGrid grid = calib::run_protocol_grid(sweep, go);
  const DisplayUnit u = display_unit(grid.unit);
  for (double& y : reference.y) y /= u.per_si;
  for (double& sd : reference.sd) sd /= u.per_si;
  const calib::ProtocolFit fit = calib::fit_protocol(grid, reference, a.fit);
  const std::string figure = a.plots.empty() ? "" : protocol_figure(grid, fit, u, a.plots);
  if (a.json) {
    nlohmann::json j = calib::to_json(grid, fit);
    j["verdict"] = calib::protocol_verdict(grid, fit, 1.0, grid.unit);
    if (!figure.empty()) j["figure"] = figure;
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << fmt::format("# protocol-fit: {} of the {} test ({} profile, seeds {}..{})\n\n", a.protocol, a.test,
                           a.options.profile, grid.seeds.front(), grid.seeds.back());
  std::cout << fmt::format("{} swept over {} values at {} values of {} in [{:g}, {:g}], {} seeds each (the same everywhere): "
                           "{} runs, {:.1f} s wall.\n\n",
                           a.parameter, sweep.values.size(), grid.protocol_values.size(), a.protocol, sweep.low, sweep.high,
                           grid.seeds.size(), grid.protocol_values.size() * sweep.values.size() * grid.seeds.size(),
                           grid.wall_seconds);
  std::cout << grid_markdown(grid, u) << fit_markdown(grid, fit, u);
  if (!figure.empty()) std::cout << "\nfigure: " << figure << "\n";
}

}  // namespace

void add_protocol_fit_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("protocol-fit", "infer an unstated test setting (e.g. drop_height) from a reference sweep: "
                                                 "grid, smooth, chi-square fit with its 95 % interval and goodness of fit");
  auto a = std::make_shared<Args>();
  add_options(cmd, *a);
  cmd->callback([a] { run(*a); });
}

}  // namespace demcal::cli
