// demcal lab <test>: one virtual lab test on a parameter set; demcal sweep <test>: a single-factor sweep of it
// (the paper's Table 4 workflow: run, fit y = f(x), invert to the measured value).
#include <algorithm>
#include <Eigen/Dense>
#include <cmath>
#include <fmt/format.h>
#include <optional>
#include <tuple>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "output.hpp"
#include "demcal/calib/replicates.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/parameter_set.hpp"
#include "demcal/io/airflow_figures.hpp"
#include "demcal/io/plot.hpp"
#include "demcal/lab/seed_tests.hpp"
#include "demcal/lab/registry.hpp"
#include "demcal/stats/curve_fit.hpp"
#include "demcal/stats/sample_summary.hpp"
#include "demcal/stats/trend_test.hpp"

namespace demcal::cli {

namespace {

std::string format_value(const lab::Response& r) {
  const DisplayUnit u = display_unit(r.unit);
  if (u.name == r.unit) return fmt::format("{:.6g} {}", r.value, r.unit);
  return fmt::format("{:.6g} {} = {:.4g} {}", r.value, r.unit, r.value * u.per_si, u.name);
}

// The replicates as a person reads them: display units, the summary, then every value with its seed.
std::string replicates_markdown(const calib::ReplicateSet& set) {
  const double cost = set.cpu_per_replicate();
  std::string out = fmt::format("# {} replicates ({} profile, seeds {}..{}, {} at once)\n\n", set.test, set.profile,
                                set.seeds.front(), set.seeds.back(), set.jobs);
  out += "| response | n | mean | sd | se | 95 % interval | min | max | se in one CPU-minute |\n";
  out += "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : set.responses) {
    const DisplayUnit u = display_unit(r.unit);
    const auto& s = r.summary;
    const double se_minute = stats::standard_error_in_budget(s.sd, cost);
    out += fmt::format("| {} ({}) | {} | {:.4g} | {:.3g} | {:.3g} | {:.4g} .. {:.4g} | {:.4g} | {:.4g} | {} |\n", r.name,
                       u.name, s.n, s.mean * u.per_si, s.sd * u.per_si, s.se * u.per_si, s.ci_low * u.per_si,
                       s.ci_high * u.per_si, s.min * u.per_si, s.max * u.per_si,
                       std::isfinite(se_minute) ? fmt::format("{:.3g}", se_minute * u.per_si) : "n/a (all from the store)");
  }
  out += fmt::format("\nCPU {:.3g} s per replicate (process CPU time over {} replicates run here, {} from the store); "
                     "wall {:.1f} s in all\n\n",
                     cost, set.seeds.size() - set.cached, set.cached, set.wall_seconds);
  out += "| seed | wall (s) |";
  for (const auto& r : set.responses) out += fmt::format(" {} ({}) |", r.name, display_unit(r.unit).name);
  out += "\n|---|---|";
  for (std::size_t k = 0; k < set.responses.size(); ++k) out += "---|";
  out += "\n";
  for (std::size_t k = 0; k < set.seeds.size(); ++k) {
    out += fmt::format("| {} | {} |", set.seeds[k], k < set.wall_times.size() ? fmt::format("{:.2f}", set.wall_times[k]) : "");
    for (const auto& r : set.responses) out += fmt::format(" {:.6g} |", r.values[k] * display_unit(r.unit).per_si);
    out += "\n";
  }
  return out;
}

// Whether a sweep's replicated values may be inverted, and why, in words. A calibration curve is monotone:
// only a straight-line trend that stands out of the noise is inverted. Levels that differ without one (a
// chaotic response: with common seeds each value is its own draw) are reported, not inverted.
std::pair<bool, std::string> judge_trend(const stats::TrendTest& t, double alpha, const std::string& parameter,
                                         const std::string& unit) {
  if (!(t.pure_error_sd > 0)) {
    const bool moves = t.slope != 0;
    return {moves, fmt::format("The replicates do not vary at any value (pure-error sd 0 {}): there is no noise to test a "
                               "trend against{}.", unit, moves ? "" : ", and the response does not change with " + parameter +
                                                                          ": not inverted")};
  }
  const bool trend = t.p_slope < alpha;
  std::string text = fmt::format(
      "Against the replicates' noise (pure-error sd {:.3g} {}, {} df): straight-line slope {:.4g} ± {:.3g} {} per unit, "
      "p = {:.3g}; the values differ with F = {:.3g}, p = {:.3g}; the line's lack of fit F = {:.3g}, p = {:.3g}.\n",
      t.pure_error_sd, unit, t.df_within, t.slope, t.slope_se, unit, t.p_slope, t.f_levels, t.p_levels, t.f_lack_of_fit,
      t.p_lack_of_fit);
  if (!trend)
    text += fmt::format("No trend is significant at alpha {}: the sweep cannot resolve {} here, and it is not inverted.", alpha,
                        parameter);
  else if (t.p_lack_of_fit < alpha)
    text += fmt::format("The trend is significant at alpha {}, but the means stray from it beyond the noise: the inversion "
                        "below is not smooth in {}.", alpha, parameter);
  else
    text += fmt::format("The trend is significant at alpha {}.", alpha);
  return {trend, text};
}

}  // namespace

void add_lab_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("lab", "run one virtual lab test (DEM) on a parameter set");
  struct Args {
    std::string test, params, config, plots, complete_from, data = std::string(DEMCAL_SOURCE_DIR) + "/data/paper";
    std::vector<std::string> overrides;
    lab::RunOptions options;
    bool paper = false, json = false;
    int replicates = 0, jobs = 0;
    std::string store = ":memory:";
  };
  auto a = std::make_shared<Args>();
  std::string names;
  for (const auto& n : lab::virtual_test_names()) names += (names.empty() ? "" : "|") + n;
  cmd->add_option("test", a->test, names)->required();
  auto* params = cmd->add_option("--params", a->params, "parameter-set JSON (demcal export writes one)");
  auto* paper = cmd->add_flag("--paper-data", a->paper, "use the set derived from the paper's tables (demcal export --paper-data)");
  params->excludes(paper);
  cmd->add_option("--set", a->overrides, "NAME=VALUE: override one parameter (repeatable)");
  cmd->add_option("--complete-from", a->complete_from,
                  "parameter-set JSON whose parameters fill in those the set lacks (e.g. pairs a campaign did not calibrate)");
  cmd->add_option("--config", a->config, "JSON file with the test's settings (keys: see README)");
  cmd->add_option("--seed", a->options.seed, "seed of every random choice of the run")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--profile", a->options.profile, "quick | paper")->capture_default_str();
  cmd->add_option("--max-particle-steps", a->options.max_particle_steps, "refuse a run whose estimated steps x particles exceed this")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e18));
  cmd->add_option("--vtk", a->options.vtk_dir, "directory for snapshots / images where the test writes them");
  cmd->add_flag("--json", a->json, "print the result as JSON");
  cmd->add_option("--plots", a->plots, "directory for the figures of tests that draw them (mixing, suspension)");
  cmd->add_option("--replicates", a->replicates,
                  fmt::format("run N seeds (--seed, --seed+1, ...) and report mean, sd, se, 95 % interval and CPU s per "
                              "replicate; 2..{}", calib::max_replicates));
  cmd->add_option("--jobs", a->jobs, "replicates run at once, sharing the cores; 0: one per core")->capture_default_str()->check(CLI::Range(0, 1024));
  cmd->add_option("--store", a->store, "run-store file for --replicates: finished replicates survive a kill and are reused");
  cmd->callback([a] {
    core::ParameterSet s = load_parameters(a->params, a->paper, a->data);
    if (!a->complete_from.empty())
      for (core::Parameter p : core::read_parameter_set(a->complete_from).parameters) {
        const bool present = std::any_of(s.parameters.begin(), s.parameters.end(), [&](const auto& q) { return q.name == p.name; });
        if (present) continue;
        p.stage = "completed from " + a->complete_from + (p.stage.empty() ? "" : " (" + p.stage + ")");
        s.parameters.push_back(p);
      }
    for (const auto& o : a->overrides) apply_override(s, o);
    const nlohmann::json config = load_config(a->config);
    if (a->replicates != 0) {
      calib::ReplicateOptions ro;
      ro.replicates = a->replicates;
      ro.jobs = jobs_or_cores(a->jobs);
      ro.store_path = a->store;
      ro.progress = [](const calib::RunProgress& p) {
        std::cerr << fmt::format("demcal: {}/{} replicates done ({} from the store), {:.1f} s\n", p.done, p.total,
                                 p.cached, p.elapsed);
      };
      const calib::ReplicateSet set =
          calib::run_replicates({a->test, with_default_geometry(a->test, config), s, a->options}, ro);
      std::cout << (a->json ? to_json(set).dump(2) + "\n" : replicates_markdown(set));
      return;
    }
    const auto test = lab::make_virtual_test(a->test, with_default_geometry(a->test, config));
    const lab::Responses r = test->run(s, a->options);
    std::vector<io::Figure> figures;
    if (!a->plots.empty() && (a->test == "mixing" || a->test == "suspension")) {
      if (!io::gnuplot_available()) throw core::InputError("--plots", "gnuplot is not installed (scripts/setup.sh installs it)");
      figures = a->test == "mixing" ? io::mixing_figures(r.diagnostics, a->plots) : io::suspension_figures(r.diagnostics, a->plots);
    }
    if (a->json) {
      std::cout << nlohmann::json{{"test", a->test}, {"result", r}}.dump(2) << "\n";
      return;
    }
    std::cout << fmt::format("{} ({} profile, seed {})\n", a->test, a->options.profile, a->options.seed);
    for (const auto& v : r.values) std::cout << fmt::format("  {} = {}\n", v.name, format_value(v));
    for (const auto& [k, v] : r.diagnostics.items()) {
      if (k == "runs" || k == "speeds" || k == "curve") continue;
      // A time series (the repose test's settle_angles_deg) is summarised here; --json has every value.
      if (v.is_array() && v.size() > 8)
        std::cout << fmt::format("  {}: {} values, {} .. {} (--json for all)\n", k, v.size(), v.front().dump(), v.back().dump());
      else
        std::cout << fmt::format("  {}: {}\n", k, v.dump());
    }
    if (r.diagnostics.contains("speeds"))  // the mixing test: its time series go to --plots and --json
      for (const auto& speed : r.diagnostics["speeds"]) {
        nlohmann::json scalars = nlohmann::json::object();
        for (const auto& [k, v] : speed.items())
          if (!v.is_array()) scalars[k] = v;
        std::cout << "    speed: " << scalars.dump() << "\n";
      }
    if (r.diagnostics.contains("curve"))  // the fluidization test: ΔP(U), one step a line
      for (const auto& point : r.diagnostics["curve"]) std::cout << "    point: " << point.dump() << "\n";
    if (r.diagnostics.contains("runs"))
      for (const auto& run : r.diagnostics["runs"]) std::cout << "    run: " << run.dump() << "\n";
    for (const auto& f : figures) std::cout << "figure: " << f.path << "\n";
  });
}

void add_sweep_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("sweep", "single-factor sweep of a virtual test: run, fit y = f(x), invert to a target");
  struct Args {
    std::string test, params, config, parameter, values, reference, form = "quadratic", csv,
        data = std::string(DEMCAL_SOURCE_DIR) + "/data/paper";
    std::vector<std::string> overrides;
    std::optional<double> target;
    lab::RunOptions options;
    bool paper = false;
    int replicates = 0, jobs = 0;
    double alpha = 0.05;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("test", a->test, "virtual test")->required();
  cmd->add_option("--replicates", a->replicates,
                  "seeds per value (the same seeds at every value: common random numbers); the table gives mean and "
                  "95 % interval, and a trend not significant against the replicates' noise is not inverted");
  cmd->add_option("--jobs", a->jobs, "replicates run at once, sharing the cores; 0: one per core")->capture_default_str()->check(CLI::Range(0, 1024));
  cmd->add_option("--alpha", a->alpha, "significance level of the trend test (with --replicates)")->capture_default_str();
  auto* params = cmd->add_option("--params", a->params, "parameter-set JSON");
  auto* paper = cmd->add_flag("--paper-data", a->paper, "use the set derived from the paper's tables");
  params->excludes(paper);
  cmd->add_option("--parameter", a->parameter, "the swept parameter, e.g. seed-powder.restitution")->required();
  cmd->add_option("--values", a->values, "comma-separated values of the parameter")->required();
  cmd->add_option("--set", a->overrides, "NAME=VALUE: override another parameter (repeatable)");
  cmd->add_option("--config", a->config, "JSON file with the test's settings");
  cmd->add_option("--target", a->target, "measured response to invert to, in display units (mm, deg)");
  cmd->add_option("--reference", a->reference, "comma-separated reference responses (e.g. the paper's), display units");
  cmd->add_option("--form", a->form, "curve form: linear, quadratic, cubic, exponential, power, logarithmic")->capture_default_str();
  cmd->add_option("--csv", a->csv, "also write the runs as CSV (x, y in display units)");
  cmd->add_option("--seed", a->options.seed, "seed of every run")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--profile", a->options.profile, "quick | paper")->capture_default_str();
  cmd->add_option("--max-particle-steps", a->options.max_particle_steps, "refuse a run whose estimated steps x particles exceed this")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e18));
  cmd->callback([a] {
    core::ParameterSet base = load_parameters(a->params, a->paper, a->data);
    for (const auto& o : a->overrides) apply_override(base, o);
    const nlohmann::json config = with_default_geometry(a->test, load_config(a->config));
    const auto test = lab::make_virtual_test(a->test, config);
    const std::vector<double> xs = parse_list(a->values, "--values");
    const std::vector<double> ref = a->reference.empty() ? std::vector<double>{} : parse_list(a->reference, "--reference");
    if (!ref.empty() && ref.size() != xs.size())
      throw core::InputError("--reference", fmt::format("has {} values; needs one per --values entry ({})", ref.size(), xs.size()));
    const stats::CurveForm form = stats::parse_curve_form(a->form, "--form");
    stats::require_fittable_x(xs, form, "--values");
    const std::string response = test->responses().front();
    Eigen::VectorXd x(static_cast<Eigen::Index>(xs.size())), y(x.size());
    DisplayUnit unit{"", 1};
    std::cout << fmt::format("# {} sweep of {} ({} profile, seed {})\n\n", a->test, a->parameter, a->options.profile,
                             a->options.seed);
    std::string header = fmt::format("| {} | {} |", a->parameter, response);
    std::vector<std::vector<double>> replicates;  // display units, one vector per value
    const std::string noise_columns = a->replicates ? " sd | 95 % interval |" : "";
    for (std::size_t k = 0; k < xs.size(); ++k) {
      core::ParameterSet s = base;
      apply_override(s, fmt::format("{}={}", a->parameter, xs[k]));
      double value = 0, wall = 0;
      std::string noise;
      if (a->replicates) {
        calib::ReplicateOptions ro;
        ro.replicates = a->replicates;
        ro.jobs = jobs_or_cores(a->jobs);
        const auto set = calib::run_replicates({a->test, config, s, a->options}, ro);
        const auto& rr = set.responses.front();
        unit = display_unit(rr.unit);
        value = rr.summary.mean * unit.per_si;
        noise = fmt::format(" {:.3g} | {:.4g} .. {:.4g} |", rr.summary.sd * unit.per_si, rr.summary.ci_low * unit.per_si,
                            rr.summary.ci_high * unit.per_si);
        replicates.emplace_back();
        for (double v : rr.values) replicates.back().push_back(v * unit.per_si);
        wall = set.wall_seconds;
      } else {
        const lab::Responses r = test->run(s, a->options);
        const lab::Response& v = r.get(response);
        unit = display_unit(v.unit);
        value = v.value * unit.per_si;
        wall = r.diagnostics.value("wall_time_s", r.diagnostics.value("wall_time", 0.0));
      }
      x[static_cast<Eigen::Index>(k)] = xs[k];
      y[static_cast<Eigen::Index>(k)] = value;
      if (k == 0) {
        std::cout << header.substr(0, header.size() - 2)
                  << fmt::format(" ({}{}) |{}{}\n", a->replicates ? "mean, " : "", unit.name, noise_columns,
                                 ref.empty() ? "" : " reference | difference |");
        std::cout << "|---|---|" << (a->replicates ? "---|---|" : "") << (ref.empty() ? "\n" : "---|---|\n");
      }
      std::cout << fmt::format("| {:g} | {:.4g} |{}", xs[k], value, noise);
      if (!ref.empty()) std::cout << fmt::format(" {:.4g} | {:+.4g} |", ref[k], value - ref[k]);
      std::cout << std::endl;
      std::cerr << fmt::format("demcal: value {}/{} done ({:.1f} s wall)\n", k + 1, xs.size(), wall);
    }
    if (!a->csv.empty()) {
      std::ofstream out(a->csv);
      if (!out) throw core::InputError("--csv", "cannot write " + a->csv);
      out << fmt::format("# demcal sweep {} --parameter {} --profile {} --seed {}\n", a->test, a->parameter,
                         a->options.profile, a->options.seed);
      out << fmt::format("{},{}_{}{}\n", a->parameter, response, unit.name, ref.empty() ? "" : ",reference");
      for (Eigen::Index k = 0; k < x.size(); ++k)
        out << fmt::format("{:g},{:.6g}", x[k], y[k]) << (ref.empty() ? "" : fmt::format(",{:g}", ref[static_cast<std::size_t>(k)])) << "\n";
    }
    if (!ref.empty() && xs.size() > 2) {
      const Eigen::Map<const Eigen::VectorXd> rv(ref.data(), static_cast<Eigen::Index>(ref.size()));
      const Eigen::VectorXd dy = y.array() - y.mean(), dr = rv.array() - rv.mean();
      std::cout << fmt::format("\nPearson correlation with the reference: {:.3f}\n", dy.dot(dr) / std::sqrt(dy.squaredNorm() * dr.squaredNorm()));
    }
    bool trend = true;
    if (a->replicates && xs.size() >= 3) {
      std::string verdict;
      std::tie(trend, verdict) = judge_trend(stats::test_trend(xs, replicates), a->alpha, a->parameter, unit.name);
      std::cout << "\n" << verdict << "\n";
    }
    const stats::CurveFit fit = stats::fit_curve(x, y, form);
    std::cout << fmt::format("\nFit ({}{}): {}, R^2 = {:.4f}\n", stats::to_string(form), a->replicates ? ", to the means" : "",
                             fit.equation(), fit.r2);
    if (a->target && trend) {
      const auto roots = stats::invert_curve(fit, *a->target);
      if (roots.empty())
        std::cout << fmt::format("Target {} {} is not reached inside [{:g}, {:g}]\n", *a->target, unit.name, fit.x_min, fit.x_max);
      for (double r : roots) std::cout << fmt::format("Target {} {} -> {} = {:.4f}\n", *a->target, unit.name, a->parameter, r);
    }
  });
}

}  // namespace demcal::cli
