#include <doctest/doctest.h>

#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <iterator>

#include "demcal/calib/campaign.hpp"
#include "demcal/io/campaign_figures.hpp"
#include "demcal/io/paper_figures.hpp"
#include "demcal/io/plot.hpp"

TEST_CASE("paper figures are written as PNG and SVG") {
  REQUIRE_MESSAGE(demcal::io::gnuplot_available(), "gnuplot is missing: scripts/setup.sh installs gnuplot-nox");
  const std::string out = std::filesystem::temp_directory_path() / "demcal_test_figures";
  std::filesystem::remove_all(out);
  const auto files = demcal::io::paper_figures(std::string(DEMCAL_SOURCE_DIR) + "/data/paper", out);
  CHECK(files.size() == 7);
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    char sig[8] = {};
    in.read(sig, 8);
    CHECK(std::string(sig + 1, 3) == "PNG");
    CHECK(std::filesystem::file_size(f) > 5000);
    CHECK(std::filesystem::exists(f.substr(0, f.size() - 4) + ".svg"));
  }
}

TEST_CASE("campaign figures: response surfaces, residuals and links from the summary") {
  REQUIRE_MESSAGE(demcal::io::gnuplot_available(), "gnuplot is missing: scripts/setup.sh installs gnuplot-nox");
  const std::string out = std::filesystem::temp_directory_path() / "demcal_test_campaign_figures";
  std::filesystem::remove_all(out);
  for (const char* name : {"identity", "joint_identity"}) {
    const auto config = demcal::calib::read_campaign(std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/" + name + ".json");
    const auto result = demcal::calib::run_campaign(config, [&](const std::vector<demcal::calib::RunRequest>& r) {
      return demcal::calib::run_plainly(r, demcal::calib::campaign_test_factory(config));
    });
    const auto figures = demcal::io::campaign_figures(result.summary, out + "/" + name);
    // identity: sweep, Pareto, 3 factor pairs + 2 residual plots, verification; joint: 3 responses × 5, 3 pair overlays, verification.
    CHECK(figures.size() == (std::string(name) == "identity" ? 8u : 19u));
    for (const auto& f : figures) {
      CHECK(std::filesystem::file_size(f.path) > 5000);
      CHECK(std::filesystem::exists(f.path.substr(0, f.path.size() - 4) + ".svg"));
    }
    const std::string md = demcal::io::figure_links(figures, out);
    const bool linked = md.find(std::string("(") + name + (std::string(name) == "identity" ? "/surface_x1x2.png)" : "/joint_y1_x1x2.png)")) != std::string::npos;
    CHECK(linked);
    CHECK(md.find(".svg)") != std::string::npos);
  }
  CHECK(std::filesystem::exists(out + "/joint_identity/joint_y2_x1x3.png"));
  CHECK(std::filesystem::exists(out + "/joint_identity/joint_x2x3.svg"));
  CHECK(std::filesystem::exists(out + "/identity/surface_normal_probability.png"));
}

TEST_CASE("campaign figures of the adaptive stage: its runs in order and its interval per round, labelled as written") {
  REQUIRE_MESSAGE(demcal::io::gnuplot_available(), "gnuplot is missing: scripts/setup.sh installs gnuplot-nox");
  const std::string out = std::filesystem::temp_directory_path() / "demcal_test_adaptive_figures";
  std::filesystem::remove_all(out);
  const auto config = demcal::calib::read_campaign(std::string(DEMCAL_SOURCE_DIR) + "/experiments/adaptive-vs-chain/adaptive-identity.json");
  const auto result = demcal::calib::run_campaign(config, [&](const std::vector<demcal::calib::RunRequest>& r) {
    return demcal::calib::run_plainly(r, demcal::calib::campaign_test_factory(config));
  });
  const auto figures = demcal::io::campaign_figures(result.summary, out);
  REQUIRE(figures.size() == 3u);  // runs, widths, verification
  CHECK(figures[0].path == out + "/adaptive_runs.png");
  CHECK(figures[1].path == out + "/adaptive_width.png");
  std::ifstream svg(out + "/adaptive_width.svg");
  const std::string text{std::istreambuf_iterator<char>(svg), {}};
  CHECK(text.find("widest 95 % interval (fraction of the range)") != std::string::npos);
  CHECK(text.find("stopping width") != std::string::npos);
  std::ifstream runs_svg(out + "/adaptive_runs.svg");
  const std::string runs_text{std::istreambuf_iterator<char>(runs_svg), {}};
  CHECK(runs_text.find("initial design (Latin hypercube and centre runs)") != std::string::npos);
  CHECK(runs_text.find("adaptive runs") != std::string::npos);
}

TEST_CASE("Pareto chart: bars sorted by size with the largest on top, signs and significance in the labels, limits as lines") {
  const auto b = demcal::io::pareto_chart("t", "repose angle (deg)", {"A", "B", "C"}, {-3.0, 1.0, 2.0}, {true, false, false},
                                          {{"Lenth ME", 2.5}});
  // BarPlot draws the first bar at the bottom: ascending |effect| puts the largest on top.
  CHECK(b.labels == std::vector<std::string>{"B (+)", "C (+)", "A (-) *"});
  CHECK(b.values == std::vector<double>{1.0, 2.0, -3.0});
  CHECK(b.xlabel == "|effect| on repose angle (deg)");
  REQUIRE(b.reference_lines.size() == 1);
  CHECK(b.reference_lines[0].second == 2.5);
}

TEST_CASE("campaign Pareto chart: the response's name and unit on the axis, the t and Lenth limits drawn") {
  REQUIRE_MESSAGE(demcal::io::gnuplot_available(), "gnuplot is missing: scripts/setup.sh installs gnuplot-nox");
  const std::string out = std::filesystem::temp_directory_path() / "demcal_test_campaign_pareto";
  std::filesystem::remove_all(out);
  const auto config = demcal::calib::read_campaign(std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/identity.json");
  const auto result = demcal::calib::run_campaign(config, [&](const std::vector<demcal::calib::RunRequest>& r) {
    return demcal::calib::run_plainly(r, demcal::calib::campaign_test_factory(config));
  });
  const auto& sc = result.summary["screening"];
  REQUIRE(sc["t_limit"].is_number());
  REQUIRE(sc["lenth_me"].is_number());
  demcal::io::campaign_figures(result.summary, out);
  std::ifstream gp(out + "/screening_pareto.gp");
  const std::string script((std::istreambuf_iterator<char>(gp)), std::istreambuf_iterator<char>());
  CHECK(script.find(fmt::format("|effect| on {} ({})", sc["response"].get<std::string>(), sc["unit"].get<std::string>())) != std::string::npos);
  CHECK(script.find("response units") == std::string::npos);
  CHECK(script.find("Lenth ME") != std::string::npos);
  CHECK(script.find("t limit (alpha") != std::string::npos);
  std::filesystem::remove_all(out);
}
