// demcal loop config.json measurements.json: fit the declared model to measured records, find the
// structure in its residuals and the missing physical effect; demcal synth truth.json: measured
// records from a truth model with an effect the calibration does not declare.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fmt/format.h>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "demcal/calib/executor.hpp"
#include "demcal/calib/loop.hpp"
#include "demcal/calib/run_store.hpp"
#include "demcal/calib/synth.hpp"
#include "demcal/io/plot.hpp"
#include "demcal/lab/registry.hpp"
#include "demcal/io/report_output.hpp"
#include "output.hpp"

namespace demcal::cli {

namespace {

// Residuals against each condition, before (declared model) and after (final model), per test.
std::vector<std::string> residual_plots(const nlohmann::json& summary, const std::filesystem::path& dir) {
  std::vector<std::string> written;
  if (!io::gnuplot_available()) return written;
  std::filesystem::create_directories(dir / "figures");
  const auto& before = summary["before"]["records"];
  const auto& after = summary["after"]["records"];
  std::map<std::string, std::vector<std::string>> conditions;
  for (const auto& r : before) {
    auto& names = conditions[r["test"].get<std::string>()];
    if (!names.empty()) continue;
    for (const auto& [name, v] : r["conditions"].items()) names.push_back(name);
    names.push_back("prediction");
  }
  for (const auto& [test, names] : conditions)
    for (const auto& name : names) {
      io::LinePlot p;
      p.title = fmt::format("{}: standardized residuals against {}", test, name);
      // Axis labels carry the measurement file's display units where it gives them.
      auto unit_of = [&](const std::string& key) {
        return summary.contains("units") && summary["units"].contains(key) ? " (" + summary["units"][key].get<std::string>() + ")" : std::string();
      };
      std::string response;
      for (const auto& r : before)
        if (r["test"] == test) {
          response = r.value("response", "");
          break;
        }
      p.xlabel = name == "prediction" ? "predicted " + response + unit_of(response) : name + unit_of(name);
      p.ylabel = "(measured - predicted) / uncertainty";
      io::Series b{"declared model", {}, {}, io::Series::Style::points}, a{"final model", {}, {}, io::Series::Style::points};
      for (std::size_t i = 0; i < before.size(); ++i) {
        if (before[i]["test"] != test) continue;
        b.x.push_back(name == "prediction" ? before[i]["predicted"].get<double>() : before[i]["conditions"][name].get<double>());
        b.y.push_back(before[i]["residual"]);
        a.x.push_back(name == "prediction" ? after[i]["predicted"].get<double>() : after[i]["conditions"][name].get<double>());
        a.y.push_back(after[i]["residual"]);
      }
      // One distinct x (a test at one condition) makes no plot against it; the report lists its residuals.
      if (b.x.empty()) continue;
      const auto same = [x0 = b.x.front()](double x) { return x == x0; };
      if (std::all_of(b.x.begin(), b.x.end(), same) && std::all_of(a.x.begin(), a.x.end(), same)) continue;
      p.series = {b, a};
      p.horizontal_lines = {-2, 0, 2};
      p.horizontal_label = "0 and +-2";
      written.push_back(io::plot(p, (dir / "figures" / fmt::format("residuals_{}_{}", test, name)).string()));
    }
  return written;
}

struct RunnerOptions {
  std::string store;
  int jobs = 1;
  bool no_store = false;
};

// A durable runner (SQLite store, resumable) or, with --no-store, a plain one.
struct Runner {
  std::unique_ptr<calib::RunStore> store;
  calib::ExecutorOptions options;
  calib::BatchRunner batch;
  Runner(const RunnerOptions& o, const std::filesystem::path& default_store) {
    options.jobs = o.jobs;
    if (!o.no_store) store = std::make_unique<calib::RunStore>(o.store.empty() ? default_store.string() : o.store);
    batch = [this](const std::vector<calib::RunRequest>& r) {
      if (store) return calib::run_all(r, *store, options);
      return calib::run_plainly(r, [](const std::string& t, const nlohmann::json& c) { return lab::make_virtual_test(t, c); });
    };
  }
};

}  // namespace

void add_loop_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("loop", "close the loop: residuals against measured data, the missing effect (README: closing the loop)");
  struct Args {
    std::string config, measurements, out;
    RunnerOptions runner;
    bool quiet = false, no_plots = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("config", a->config, "loop config JSON (schema demcal.loop/1)")->required();
  cmd->add_option("measurements", a->measurements, "measured records: JSON (demcal.measurements/1) or CSV")->required();
  cmd->add_option("--out,-o", a->out, "output directory (default: out/<loop name>)");
  cmd->add_option("--store", a->runner.store, "SQLite run store (default: <out>/runs.db); reused to resume");
  cmd->add_flag("--no-store", a->runner.no_store, "keep no run store (nothing to resume from)");
  cmd->add_option("--jobs,-j", a->runner.jobs, "concurrent runs")->check(CLI::Range(1, 256));
  cmd->add_flag("--quiet,-q", a->quiet, "no progress output");
  cmd->add_flag("--no-plots", a->no_plots, "skip the gnuplot figures");
  cmd->callback([a] {
    const calib::LoopConfig config = calib::read_loop_config(a->config);
    const calib::MeasurementData data = calib::read_measurements(a->measurements);
    const std::filesystem::path out = a->out.empty() ? std::filesystem::path("out") / config.name : std::filesystem::path(a->out);
    std::filesystem::create_directories(out);
    RunnerOptions ro = a->runner;
    if (ro.jobs <= 1) ro.jobs = config.jobs;
    Runner runner(ro, out / "runs.db");
    const auto start = std::chrono::steady_clock::now();
    const bool quiet = a->quiet;
    const calib::LoopResult r = calib::run_loop(config, data, runner.batch, [&](const std::string& m) {
      if (!quiet) {
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::cerr << fmt::format("demcal: [loop {:.0f} s] {}\n", t, m);
      }
    });
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    core::write_parameter_set(r.parameters, (out / "parameters.json").string());
    std::ostringstream md;
    io::write_markdown(r.report, md);
    write_text(out / "report.md", md.str() + fmt::format("\nWall time {:.1f} s, {} model evaluations: {} DEM runs made, {} reused; {} job(s).\n", wall,
                                                         r.summary["model_evaluations"].get<int>(), r.summary["runs_made"].get<int>(),
                                                         r.summary["runs_reused"].get<int>(), ro.jobs));
    write_text(out / "report.json", io::to_json(r.report).dump(2) + "\n");
    write_text(out / "summary.json", r.summary.dump(2) + "\n");
    write_tables(r.report, out);
    std::vector<std::string> figures;
    if (!a->no_plots) figures = residual_plots(r.summary, out);
    const auto& mb = r.summary["metrics"]["before"];
    const auto& ma = r.summary["metrics"]["after"];
    std::cout << fmt::format("effects adopted: {}\nended because: {}\n", r.final_model.effects.empty() ? "none" : fmt::format("{}", fmt::join(r.final_model.effects, ", ")),
                             r.ended_because);
    std::cout << fmt::format("chi2/dof {:.3g} -> {:.3g}; held-out chi2/n {:.3g} -> {:.3g}; max relative error {:.3g} -> {:.3g}\n",
                             mb["chi2_dof"].get<double>(), ma["chi2_dof"].get<double>(), mb["heldout_chi2_n"].get<double>(),
                             ma["heldout_chi2_n"].get<double>(), mb["max_relative"].get<double>(), ma["max_relative"].get<double>());
    std::cout << fmt::format("parameter set: {}\nreport: {}\n", (out / "parameters.json").string(), (out / "report.md").string());
    for (const auto& f : figures) std::cout << "figure: " << f << "\n";
    std::cout << fmt::format("wall time {:.1f} s\n", wall);
  });

  auto* syn = app.add_subcommand("synth", "measured records from a truth model (README: closing the loop)");
  struct SynthArgs {
    std::string truth, out;
  };
  auto s = std::make_shared<SynthArgs>();
  syn->add_option("truth", s->truth, "truth JSON (schema demcal.truth/1)")->required();
  syn->add_option("--out,-o", s->out, "measurements JSON to write (default: standard output)");
  syn->callback([s] {
    const calib::TruthConfig truth = calib::read_truth_config(s->truth);
    const calib::BatchRunner plain = [](const std::vector<calib::RunRequest>& r) {
      return calib::run_plainly(r, [](const std::string& t, const nlohmann::json& c) { return lab::make_virtual_test(t, c); });
    };
    calib::MeasurementData d = calib::synthesize(truth, plain);
    d.source = s->truth;
    const std::string text = calib::to_json(d).dump(2) + "\n";
    if (s->out.empty()) std::cout << text;
    else {
      write_text(s->out, text);
      std::cout << fmt::format("{} records written to {}\n", d.records.size(), s->out);
    }
  });
}

}  // namespace demcal::cli
