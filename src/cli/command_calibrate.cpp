// demcal calibrate config.json: the whole calibration campaign, durable (SQLite run store) and parallel
// (--jobs), writing the calibrated parameter set, a Markdown/JSON report and plots to one directory.
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <iostream>
#include <mutex>
#include <regex>
#include <sstream>
#include <unistd.h>

#include "commands.hpp"
#include "output.hpp"
#include "demcal/calib/campaign.hpp"
#include "demcal/calib/executor.hpp"
#include "demcal/calib/run_store.hpp"
#include "demcal/core/error.hpp"
#include "demcal/io/plot.hpp"
#include "demcal/io/report_output.hpp"

namespace demcal::cli {

namespace {

// One line per update on a terminal (overwritten in place, with an ETA), plain log lines otherwise.
class ProgressLine {
public:
  explicit ProgressLine(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
  void stage(const std::string& stage, const std::string& message) {
    if (quiet_) return;
    std::lock_guard lock(mutex_);
    if (tty_ && open_) std::cerr << "\n";
    open_ = false;
    std::cerr << fmt::format("demcal: [{}] {}\n", stage, message);
    stage_ = stage;
  }
  void runs(const calib::RunProgress& p) {
    if (quiet_ || p.total == 0) return;
    std::lock_guard lock(mutex_);
    const std::size_t ran = p.done - p.cached;
    const double per_run = ran > 0 ? p.elapsed / static_cast<double>(ran) : 0;
    const double eta = per_run * static_cast<double>(p.total - p.done);
    const int width = 30, filled = static_cast<int>(width * p.done / p.total);
    const std::string text = fmt::format("[{}{}] {}/{} runs ({} from the store), {:.0f} s, ETA {:.0f} s",
                                         std::string(filled, '#'), std::string(width - filled, '.'), p.done, p.total,
                                         p.cached, p.elapsed, eta);
    if (tty_) {
      std::cerr << "\r" << text << std::flush;
      open_ = p.done < p.total;
      if (!open_) std::cerr << "\n";
    } else if (p.done == p.total || p.done % std::max<std::size_t>(1, p.total / 10) == 0) {
      std::cerr << fmt::format("demcal: [{}] {}\n", stage_, text);
    }
  }

private:
  bool quiet_, tty_, open_ = false;
  std::string stage_;
  std::mutex mutex_;
};

// Plots of the stages; skipped (with a note) when gnuplot is missing.
std::vector<std::string> write_plots(const nlohmann::json& summary, const std::filesystem::path& dir) {
  std::vector<std::string> written;
  if (!io::gnuplot_available()) return written;
  std::filesystem::create_directories(dir / "figures");
  if (summary.contains("single_factor"))
    for (const auto& st : summary["single_factor"]) {
      io::LinePlot p;
      p.title = fmt::format("{}: {} against {}", st["test"].get<std::string>(), st["response"].get<std::string>(),
                            st["parameter"].get<std::string>());
      p.xlabel = st["parameter"];
      p.ylabel = fmt::format("{} ({})", st["response"].get<std::string>(), st["unit"].get<std::string>());
      io::Series runs{"virtual test", {}, {}, io::Series::Style::points}, fit{st["fit"], {}, {}, io::Series::Style::lines};
      for (const auto& r : st["runs"]) {
        runs.x.push_back(r["x"]);
        runs.y.push_back(r["y"]);
      }
      const std::vector<double> c = st["coefficients"];
      const double lo = runs.x.front(), hi = runs.x.back();
      for (int k = 0; k <= 50; ++k) {
        const double x = lo + (hi - lo) * k / 50.0;
        // Polynomial forms only (the campaign's default); other forms are shown by their points.
        if (st["form"] == "linear" || st["form"] == "quadratic" || st["form"] == "cubic") {
          double y = 0, xp = 1;
          for (double ck : c) {
            y += ck * xp;
            xp *= x;
          }
          fit.x.push_back(x);
          fit.y.push_back(y);
        }
      }
      p.series = {runs};
      if (!fit.x.empty()) p.series.push_back(fit);
      p.horizontal_lines = {st["measured"]};
      p.horizontal_label = "measured";
      written.push_back(io::plot(p, (dir / "figures" / ("sweep_" + st["test"].get<std::string>())).string()));
    }
  if (summary.contains("screening")) {
    io::BarPlot b;
    b.title = "Plackett-Burman screening: effects";
    b.xlabel = "effect (response units)";
    for (const auto& e : summary["screening"]["effects"]) {
      b.labels.push_back(e["factor"].get<std::string>() + (e["significant"].get<bool>() ? " *" : ""));
      b.values.push_back(std::abs(e["effect"].get<double>()));
    }
    written.push_back(io::plot(b, (dir / "figures" / "screening_pareto").string()));
  }
  if (summary.contains("verification")) {
    io::LinePlot p;
    p.title = "Verification runs at the calibrated point";
    p.xlabel = "run";
    p.ylabel = "response";
    io::Series s{"runs", {}, {}, io::Series::Style::points};
    const std::vector<double> y = summary["verification"]["y"];
    for (std::size_t k = 0; k < y.size(); ++k) {
      s.x.push_back(static_cast<double>(k + 1));
      s.y.push_back(y[k]);
    }
    p.series = {s};
    p.horizontal_lines = {summary["verification"]["measured"]};
    p.horizontal_label = "measured";
    written.push_back(io::plot(p, (dir / "figures" / "verification").string()));
  }
  return written;
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate", "run a calibration campaign from a config (README: campaign config)");
  struct Args {
    std::string config, out, store;
    int jobs = 0;
    bool quiet = false, no_plots = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("config", a->config, "campaign config JSON (schema demcal.campaign/1)")->required();
  cmd->add_option("--out,-o", a->out, "output directory (default: out/<campaign name>)");
  cmd->add_option("--store", a->store, "SQLite run store (default: <out>/runs.db); reused to resume");
  cmd->add_option("--jobs,-j", a->jobs, "concurrent runs (default: the config's jobs)");
  cmd->add_flag("--quiet,-q", a->quiet, "no progress output");
  cmd->add_flag("--no-plots", a->no_plots, "skip the gnuplot figures");
  cmd->callback([a] {
    const calib::CampaignConfig config = calib::read_campaign(a->config);
    const std::filesystem::path out = a->out.empty() ? std::filesystem::path("out") / config.name : std::filesystem::path(a->out);
    std::filesystem::create_directories(out);
    calib::RunStore store(a->store.empty() ? (out / "runs.db").string() : a->store);
    ProgressLine progress(a->quiet);
    calib::ExecutorOptions eo;
    eo.jobs = a->jobs > 0 ? a->jobs : config.jobs;
    eo.factory = calib::campaign_test_factory(config);
    eo.progress = [&progress](const calib::RunProgress& p) { progress.runs(p); };
    const auto start = std::chrono::steady_clock::now();
    const calib::BatchRunner runner = [&](const std::vector<calib::RunRequest>& r) { return calib::run_all(r, store, eo); };
    const calib::CampaignResult result =
        calib::run_campaign(config, runner, [&progress](const std::string& s, const std::string& m) { progress.stage(s, m); });
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    core::write_parameter_set(result.parameters, (out / "parameters.json").string());
    std::ostringstream md;
    io::write_markdown(result.report, md);
    write_text(out / "report.md", md.str() + fmt::format("\nWall time {:.1f} s with {} job(s); {} runs in the store {}.\n", wall,
                                                         eo.jobs, store.count(), a->store.empty() ? (out / "runs.db").string() : a->store));
    write_text(out / "report.json", io::to_json(result.report).dump(2) + "\n");
    write_text(out / "summary.json", result.summary.dump(2) + "\n");
    const auto tables = write_tables(result.report, out);
    std::vector<std::string> figures;
    if (!a->no_plots) figures = write_plots(result.summary, out);
    std::cout << fmt::format("calibrated parameter set: {}\nreport: {}\n", (out / "parameters.json").string(), (out / "report.md").string());
    std::cout << fmt::format("tables: {} CSV files in {}\n", tables.size(), (out / "tables").string());
    for (const auto& f : figures) std::cout << "figure: " << f << "\n";
    std::cout << fmt::format("verification: {:.5g} +- {:.3g}, relative error {:.2f} %; wall time {:.1f} s\n", result.verification_mean,
                             result.verification_sd, 100 * result.verification_error, wall);
  });
}

}  // namespace demcal::cli
