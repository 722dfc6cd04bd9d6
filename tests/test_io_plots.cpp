#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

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
