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
#include "demcal/calib/campaign.hpp"
#include "demcal/calib/executor.hpp"
#include "demcal/calib/run_store.hpp"
#include "demcal/core/error.hpp"
#include "demcal/io/campaign_figures.hpp"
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

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw core::InputError("--out", "cannot write " + path.string());
  out << text;
}

// Every report table as CSV too (tables/<section>-<k>.csv), for spreadsheets and scripts.
std::vector<std::string> write_tables(const core::Report& report, const std::filesystem::path& dir) {
  std::vector<std::string> written;
  std::filesystem::create_directories(dir / "tables");
  auto slug = [](const std::string& t) {
    std::string s;
    for (char c : t) s += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '-';
    while (s.find("--") != std::string::npos) s.erase(s.find("--"), 1);
    while (!s.empty() && s.back() == '-') s.pop_back();
    return s;
  };
  auto cell = [](const std::string& v) {
    return v.find_first_of(",\"") == std::string::npos ? v : "\"" + std::regex_replace(v, std::regex("\""), "\"\"") + "\"";
  };
  for (const auto& sec : report.sections)
    for (std::size_t k = 0; k < sec.tables.size(); ++k) {
      const auto path = dir / "tables" / fmt::format("{}-{}.csv", slug(sec.title), k + 1);
      std::ofstream out(path);
      if (!out) throw core::InputError("--out", "cannot write " + path.string());
      out << "# " << sec.tables[k].title << "\n";
      for (std::size_t c = 0; c < sec.tables[k].header.size(); ++c) out << (c ? "," : "") << cell(sec.tables[k].header[c]);
      out << "\n";
      for (const auto& row : sec.tables[k].rows) {
        for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << cell(row[c]);
        out << "\n";
      }
      written.push_back(path.string());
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
    std::vector<io::Figure> figures;
    if (!a->no_plots && io::gnuplot_available()) figures = io::campaign_figures(result.summary, (out / "figures").string());
    std::ostringstream md;
    io::write_markdown(result.report, md);
    const std::string figure_md = figures.empty() ? (a->no_plots ? "" : "\n## Figures\n\nNone: gnuplot is not installed.\n")
                                                  : "\n## Figures\n\n" + io::figure_links(figures, out.string());
    write_text(out / "report.md", md.str() + figure_md + fmt::format("\nWall time {:.1f} s with {} job(s); {} runs in the store {}.\n", wall,
                                                                     eo.jobs, store.count(), a->store.empty() ? (out / "runs.db").string() : a->store));
    write_text(out / "report.json", io::to_json(result.report).dump(2) + "\n");
    write_text(out / "summary.json", result.summary.dump(2) + "\n");
    const auto tables = write_tables(result.report, out);
    std::cout << fmt::format("calibrated parameter set: {}\nreport: {}\n", (out / "parameters.json").string(), (out / "report.md").string());
    std::cout << fmt::format("tables: {} CSV files in {}\n", tables.size(), (out / "tables").string());
    for (const auto& f : figures) std::cout << "figure: " << f.path << "\n";
    std::cout << fmt::format("verification: {:.5g} +- {:.3g}, relative error {:.2f} %; wall time {:.1f} s\n", result.verification_mean,
                             result.verification_sd, 100 * result.verification_error, wall);
  });
}

}  // namespace demcal::cli
