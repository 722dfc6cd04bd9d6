// demcal calibrate config.json: the whole calibration campaign, durable (SQLite run store) and parallel
// (--jobs, or MPI ranks under mpirun), writing the calibrated parameter set, a Markdown/JSON report and plots to one directory.
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <unistd.h>

#include "commands.hpp"
#include "output.hpp"
#include "demcal/calib/campaign.hpp"
#include "demcal/calib/executor.hpp"
#include "demcal/calib/run_messages.hpp"
#include "demcal/calib/run_store.hpp"
#include "demcal/core/build_id.hpp"
#include "demcal/core/error.hpp"
#include "demcal/io/campaign_figures.hpp"
#include "demcal/io/plot.hpp"
#include "demcal/io/report_html.hpp"
#include "demcal/io/report_output.hpp"
#include "demcal/mpi/session.hpp"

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

struct CalibrateArgs {
  std::string config, out, store;
  int jobs = 0;
  bool quiet = false, no_plots = false;
};

// What exists before the first run: the config read, the output directory made and the store opened.
struct Campaign {
  calib::CampaignConfig config;
  std::filesystem::path out;
  std::string store_path;
  std::unique_ptr<calib::RunStore> store;
};

Campaign open_campaign(const CalibrateArgs& a) {
  Campaign c;
  c.config = calib::read_campaign(a.config);
  c.out = a.out.empty() ? std::filesystem::path("out") / c.config.name : std::filesystem::path(a.out);
  std::filesystem::create_directories(c.out);
  c.store_path = a.store.empty() ? (c.out / "runs.db").string() : a.store;
  c.store = std::make_unique<calib::RunStore>(c.store_path);
  return c;
}

// Where the runs of this invocation executed, for summary.json ("execution") and the report.
struct Execution {
  nlohmann::json summary;
  std::string description;  // "with 2 job(s)", "on 2 MPI ranks (...)"
};

// The verification runs' snapshot files (side views, VTK), as links relative to the output folder.
std::vector<io::ReportLink> snapshot_links(const nlohmann::json& summary, const std::filesystem::path& out) {
  std::vector<io::ReportLink> links;
  auto add = [&](const nlohmann::json& v) {
    for (const auto& run : v.value("snapshots", nlohmann::json::array()))
      for (const auto& f : run["files"]) {
        const std::string name = std::filesystem::path(f.get<std::string>()).filename().string();
        const std::string what = name.ends_with(".png")          ? "heap side view (PNG)"
                                 : name.ends_with("_meshes.vtp") ? "the scene's meshes (VTK, for ParaView)"
                                 : name.ends_with(".vtp")        ? "3-D particles (VTK, for ParaView)"
                                                                 : name;
        links.push_back({fmt::format("{}, verification run with seed {}: {}", v["test"].get<std::string>(), run["seed"].get<std::uint64_t>(), what),
                         std::filesystem::relative(f.get<std::string>(), out).generic_string()});
      }
  };
  if (summary.contains("verification")) add(summary["verification"]);
  for (const auto& v : summary.value("verification_other", nlohmann::json::array())) add(v);
  return links;
}

// Runs the campaign with `eo` (local jobs and any remote workers) and writes every output.
void run_and_write(const CalibrateArgs& a, Campaign& c, calib::ExecutorOptions eo, ProgressLine& progress,
                   const std::function<Execution()>& execution) {
  eo.progress = [&progress](const calib::RunProgress& p) { progress.runs(p); };
  c.config.verification.snapshot_dir = (c.out / "verification").string();
  const auto start = std::chrono::steady_clock::now();
  const calib::BatchRunner runner = [&](const std::vector<calib::RunRequest>& r) { return calib::run_all(r, *c.store, eo); };
  calib::CampaignResult result =
      calib::run_campaign(c.config, runner, [&progress](const std::string& s, const std::string& m) { progress.stage(s, m); });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Execution ex = execution();
  result.summary["execution"] = ex.summary;
  result.summary["execution"]["build"] = core::build_id();
  result.report.sections.push_back({"Execution", {}, {}, {fmt::format("demcal build {}; runs {}.", core::build_id(), ex.description)}});

  const std::filesystem::path& out = c.out;
  core::write_parameter_set(result.parameters, (out / "parameters.json").string());
  std::ostringstream md;
  io::write_markdown(result.report, md);
  std::vector<io::Figure> figures;
  if (!a.no_plots && io::gnuplot_available()) figures = io::campaign_figures(result.summary, (out / "figures").string());
  const std::string figure_md = figures.empty() ? (a.no_plots ? "" : "\n## Figures\n\nNone: gnuplot is not installed.\n")
                                                : "\n## Figures\n\n" + io::figure_links(figures, out.string());
  const std::vector<io::ReportLink> links = snapshot_links(result.summary, out);
  std::string links_md = links.empty() ? "" : "\n## Verification runs' snapshots\n\n";
  for (const auto& l : links) links_md += fmt::format("- [{}]({})\n", l.caption, l.path);
  const std::string footer = fmt::format("Wall time {:.1f} s {}; {} runs in the store {}.", wall, ex.description, c.store->count(), c.store_path);
  write_text(out / "report.md", md.str() + figure_md + links_md + "\n" + footer + "\n");
  std::ostringstream html;
  io::write_html(result.report, figures, links, footer, html);
  write_text(out / "report.html", html.str());
  write_text(out / "report.json", io::to_json(result.report).dump(2) + "\n");
  write_text(out / "summary.json", result.summary.dump(2) + "\n");
  const auto tables = write_tables(result.report, out);
  std::cout << fmt::format("calibrated parameter set: {}\nreport: {} (and report.html)\n", (out / "parameters.json").string(),
                           (out / "report.md").string());
  std::cout << fmt::format("tables: {} CSV files in {}\n", tables.size(), (out / "tables").string());
  for (const auto& f : figures) std::cout << "figure: " << f.path << "\n";
  std::cout << fmt::format("verification: {:.5g} +- {:.3g}, relative error {:.2f} %; wall time {:.1f} s\n", result.verification_mean,
                           result.verification_sd, 100 * result.verification_error, wall);
}

// Without MPI (or with one rank): local worker threads, --jobs at once.
void calibrate_locally(const CalibrateArgs& a) {
  Campaign c = open_campaign(a);
  ProgressLine progress(a.quiet);
  calib::ExecutorOptions eo;
  eo.jobs = a.jobs > 0 ? a.jobs : c.config.jobs;
  eo.factory = calib::campaign_test_factory(c.config);
  const int jobs = eo.jobs;
  run_and_write(a, c, eo, progress, [jobs] {
    return Execution{{{"mpi_ranks", 1}, {"jobs", jobs}}, fmt::format("with {} job(s)", jobs)};
  });
}

// Rank 0 under MPI: the campaign with one local run at a time and every other rank as a remote worker.
void coordinate(const CalibrateArgs& a, mpi::Session& session, const std::vector<mpi::RankInfo>& ranks, Campaign& campaign) {
  ProgressLine progress(a.quiet);
  calib::ExecutorOptions eo;
  eo.jobs = 1;  // one run per rank at a time; its OpenMP threads use the rank's share of the node
  eo.threads_total = session.threads_per_rank();
  eo.local_name = mpi::rank_name(0, session.host());
  const calib::TestFactory factory = calib::campaign_test_factory(campaign.config);
  // Counted here, not by the store: the store may hold runs of earlier invocations.
  std::vector<std::atomic<std::size_t>> executed(static_cast<std::size_t>(session.size()));
  eo.factory = [&factory, &executed](const std::string& test, const nlohmann::json& config) {
    ++executed[0];
    return factory(test, config);
  };
  eo.remote = session.remote_workers(ranks);
  for (std::size_t r = 1; r < executed.size(); ++r)
    eo.remote[r - 1].run = [run = eo.remote[r - 1].run, &executed, r](const calib::RunRequest& request) {
      calib::RunOutcome out = run(request);
      ++executed[r];
      return out;
    };
  progress.stage("mpi", fmt::format("{} ranks, one run per rank at a time, {} OpenMP thread(s) per run{}", session.size(),
                                    session.threads_per_rank(),
                                    a.jobs > 1 || campaign.config.jobs > 1 ? " (jobs applies without MPI only)" : ""));
  run_and_write(a, campaign, eo, progress, [&] {
    nlohmann::json by_rank = nlohmann::json::array();
    std::vector<std::string> parts;
    for (const auto& r : ranks) {
      const std::size_t n = executed[static_cast<std::size_t>(r.rank)].load();
      by_rank.push_back({{"rank", r.rank}, {"host", r.host}, {"runs_executed", n}});
      parts.push_back(fmt::format("{}: {}", mpi::rank_name(r.rank, r.host), n));
    }
    return Execution{{{"mpi_ranks", session.size()}, {"threads_per_rank", session.threads_per_rank()}, {"ranks", by_rank}},
                     fmt::format("on {} MPI ranks with {} OpenMP thread(s) each (runs executed by {})", session.size(),
                                 session.threads_per_rank(), fmt::join(parts, ", "))};
  });
}

// One rank of `mpirun -np N demcal calibrate`: rank 0 checks every rank's start and coordinates; the others
// serve runs until rank 0 is done.
void calibrate_on_ranks(const CalibrateArgs& a, mpi::Session& session) {
  // Every rank reads the config (each needs the campaign's test factory); only rank 0 writes anything.
  std::exception_ptr startup_error;
  std::optional<Campaign> campaign;
  std::optional<calib::CampaignConfig> config;
  try {
    if (session.rank() == 0) campaign = open_campaign(a);
    else config = calib::read_campaign(a.config);
  } catch (...) {
    startup_error = std::current_exception();
  }
  const std::vector<mpi::RankInfo> ranks = session.gather(startup_error);
  if (session.rank() != 0) {
    // A failure here is rank 0's to report (it has every rank's); this rank only waits for its word.
    if (session.broadcast_go(false)) session.serve(calib::campaign_test_factory(*config));
    return;
  }

  std::exception_ptr refusal = startup_error;  // rank 0's own error first: it is what a serial run says
  for (const auto& r : ranks) {
    if (refusal) break;
    try {
      if (!r.startup_error.is_null()) calib::throw_error_json(r.startup_error);
      if (r.build != core::build_id())
        throw std::runtime_error(fmt::format("runs demcal build {}, rank 0 runs {}: every rank must run the same build",
                                             r.build, core::build_id()));
    } catch (const core::InputError& e) {
      refusal = std::make_exception_ptr(
          core::InputError(e.field(), fmt::format("{} (on {})", e.problem(), mpi::rank_name(r.rank, r.host))));
    } catch (const std::exception& e) {
      refusal = std::make_exception_ptr(std::runtime_error(fmt::format("MPI {}: {}", mpi::rank_name(r.rank, r.host), e.what())));
    }
  }
  if (!session.broadcast_go(!refusal)) std::rethrow_exception(refusal);

  // From here on every other rank is serving: whatever happens on rank 0, they must be told to stop.
  try {
    coordinate(a, session, ranks, *campaign);
  } catch (...) {
    session.stop_workers();  // run_all has waited for every remote run, so each worker is waiting for a word
    throw;
  }
  session.stop_workers();
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate", "run a calibration campaign from a config (README: campaign config); "
                                              "under mpirun, over the MPI ranks");
  auto a = std::make_shared<CalibrateArgs>();
  cmd->add_option("config", a->config, "campaign config JSON (schema demcal.campaign/1)")->required();
  cmd->add_option("--out,-o", a->out, "output directory (default: out/<campaign name>)");
  cmd->add_option("--store", a->store, "SQLite run store (default: <out>/runs.db); reused to resume");
  cmd->add_option("--jobs,-j", a->jobs, "concurrent runs without MPI (default: the config's jobs)")->check(CLI::Range(1, 256));
  cmd->add_flag("--quiet,-q", a->quiet, "no progress output");
  cmd->add_flag("--no-plots", a->no_plots, "skip the gnuplot figures");
  cmd->callback([a] {
    // MPI is initialized only here and only under a launcher: other commands and plain runs never touch it.
    if (!mpi::launched_by_mpi()) return calibrate_locally(*a);
    mpi::Session session;
    if (session.size() == 1) return calibrate_locally(*a);
    calibrate_on_ranks(*a, session);
  });
}

}  // namespace demcal::cli
