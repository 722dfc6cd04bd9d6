// The demcal executable end to end: bad input gives a clear error and exit code 2, never a crash.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

#include "support.hpp"

namespace {
using Result = test_support::CliResult;
Result run(const std::string& args) { return test_support::run_cli(args); }
std::string data(const std::string& f) { return std::string(DEMCAL_SOURCE_DIR) + "/tests/data/" + f; }
std::string paper(const std::string& f) { return std::string(DEMCAL_SOURCE_DIR) + "/data/paper/" + f; }
}  // namespace

TEST_CASE("fit: bad CSVs are clear errors") {
  auto r = run("fit " + data("missing_column.csv") + " --factors B,C,G --response y");
  CHECK(r.code == 2);
  CHECK(r.output.find("missing column 'G'") != std::string::npos);
  r = run("fit " + data("non_numeric.csv") + " --model linear");
  CHECK(r.code == 2);
  CHECK(r.output.find("row 4 column 'y'") != std::string::npos);
  CHECK(r.output.find("'five' is not a finite number") != std::string::npos);
  r = run("fit " + data("too_few_runs.csv") + " --model quadratic");
  CHECK(r.code == 2);
  CHECK(r.output.find("too few runs") != std::string::npos);
  r = run("fit " + data("singular.csv") + " --model linear");
  CHECK(r.code == 2);
  CHECK(r.output.find("singular") != std::string::npos);
  CHECK(r.output.find("aliased") != std::string::npos);
  r = run("fit " + data("singular.csv") + " --model linear --allow-aliased");
  CHECK(r.code == 0);
  CHECK(r.output.find("Aliased terms") != std::string::npos);
  r = run("fit /nonexistent.csv");
  CHECK(r.code == 2);
  r = run("fit " + paper("table9_box_behnken.csv") + " --model cubic");
  CHECK(r.code != 0);
}

TEST_CASE("fit --json reproduces Table 10's model row") {
  const auto r = run("fit " + paper("table9_box_behnken.csv") + " --model quadratic --json");
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.output);
  CHECK(j["anova"][0]["source"] == "Model");
  CHECK(j["anova"][0]["ss"].get<double>() == doctest::Approx(169.61).epsilon(1e-4));
  CHECK(j["anova"][0]["df"] == 9);
  // The stationary point's place, as the Markdown states it.
  REQUIRE(j["canonical"]["inside_design_region"].is_boolean());
  const auto md = run("fit " + paper("table9_box_behnken.csv") + " --model quadratic");
  CHECK(j["canonical"]["inside_design_region"].get<bool>() == (md.output.find("outside the design cube") == std::string::npos));
}

TEST_CASE("fit --json gives Lenth's PSE, ME, SME and the effects of a screening design") {
  const auto r = run("fit " + paper("table6_plackett_burman.csv") + " --factors A,B,C,D,E,F,G --response repose_angle_deg --model linear --json");
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.output);
  const auto& l = j["lenth"];
  REQUIRE(l["effects"].size() == 7);
  // Independently from the coded coefficients: effects 2b, s0 = 1.5 median|c|, PSE = 1.5 median{|c| < 2.5 s0}.
  std::vector<double> c;
  for (const auto& t : j["coefficients_coded"])
    if (t["term"] != "Intercept") c.push_back(std::abs(2 * t["estimate"].get<double>()));
  REQUIRE(c.size() == 7);
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  const double s0 = 1.5 * median(c);
  std::vector<double> kept;
  for (double x : c)
    if (x < 2.5 * s0) kept.push_back(x);
  CHECK(l["pse"].get<double>() == doctest::Approx(1.5 * median(kept)));
  CHECK(l["me"].get<double>() > l["pse"].get<double>());
  CHECK(l["sme"].get<double>() > l["me"].get<double>());
  for (const auto& e : l["effects"]) CHECK(e["above_me"].get<bool>() == (std::abs(e["effect"].get<double>()) > l["me"].get<double>()));
}

TEST_CASE("doe: designs print, bad arguments name themselves") {
  auto r = run("doe box-behnken -f B=0.82:0.9 -f C=0.25:0.33 -f G=0.1:0.18 --center 5");
  REQUIRE(r.code == 0);
  int lines = 0;
  for (char c : r.output) lines += c == '\n';
  CHECK(lines == 18);  // header + 17 runs (Table 9)
  r = run("doe plackett-burman --runs 10 -f A=0:1 -f B=0:1");
  CHECK(r.code == 2);
  CHECK(r.output.find("runs") != std::string::npos);
  r = run("doe factorial -f A=1:0");
  CHECK(r.code == 2);
  r = run("doe sweep -f x1=0.1:0.35 --levels 6 --format json");
  REQUIRE(r.code == 0);
  CHECK(nlohmann::json::parse(r.output)["runs"].size() == 6);
}

TEST_CASE("paper-tables --json agrees with Tables 7 and 10 and flags the rest") {
  const auto r = run("paper-tables --json");
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.output);
  int table7 = 0, table10_differ = 0;
  for (const auto& s : j["sections"]) {
    const std::string title = s["title"];
    for (const auto& c : s["comparisons"]) {
      if (title.rfind("Table 7", 0) == 0) {
        CHECK(c["agreement"] == "agrees");
        ++table7;
      }
      if (title.rfind("Eq. 17 and Table 10", 0) == 0 && c["agreement"] == "DIFFERS") {
        CHECK(c["quantity"] == "Eq. 17 coefficient BC");
        ++table10_differ;
      }
    }
  }
  CHECK(table7 == 21);
  CHECK(table10_differ == 1);
}

TEST_CASE("export round-trips a parameter set through a file") {
  const std::string out = "/tmp/demcal_test_export.json", again = "/tmp/demcal_test_export2.json";
  REQUIRE(run("export --paper-data --out " + out).code == 0);
  REQUIRE(run("export --from " + out + " --out " + again).code == 0);
  const auto a = run("export --from " + out), b = run("export --from " + again);
  CHECK(a.output == b.output);
  CHECK(run("export").code == 2);
}

TEST_CASE("fit --target inverts the model and reports an unreachable target") {
  auto r = run("fit " + paper("table9_box_behnken.csv") + " --coding B=0.82:0.9 --coding C=0.25:0.33 "
               "--coding G=0.1:0.18 --target 41.69 --json");
  REQUIRE(r.code == 0);
  auto j = nlohmann::json::parse(r.output);
  CHECK(j["inversion"]["reached"] == true);
  CHECK(j["inversion"]["predicted"].get<double>() == doctest::Approx(41.69).epsilon(1e-4));
  CHECK(j["inversion"]["chosen_natural"][0].get<double>() >= 0.82);
  CHECK(j["inversion"]["solution_set_natural"].size() > 10);
  r = run("fit " + paper("table9_box_behnken.csv") + " --target 50 --json");
  REQUIRE(r.code == 0);
  j = nlohmann::json::parse(r.output);
  CHECK(j["inversion"]["reached"] == false);
}

TEST_CASE("command-line errors exit 2 and name the option; values never wrap") {
  auto r = run("loop a.json b.json --jobs 0");
  CHECK(r.code == 2);
  CHECK(r.output.find("--jobs") != std::string::npos);
  r = run("lab rebound --seed -1");
  CHECK(r.code == 2);
  CHECK(r.output.find("--seed") != std::string::npos);
  r = run("doe plackett-burman --runs 12 -f A=0:1 --randomize -1");
  CHECK(r.code == 2);
  r = run("calibrate " + std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/identity.json --jobs -1");
  CHECK(r.code == 2);
  CHECK(r.output.find("--jobs") != std::string::npos);
  r = run("fit --no-such-flag");
  CHECK(r.code == 2);
  CHECK(run("--help").code == 0);
  CHECK(run("--version").code == 0);
}

TEST_CASE("input files: a directory, a missing file and a number beyond double range name the path and exit 2") {
  const auto dir = test_support::fresh_dir("cli_input_files");
  std::filesystem::create_directories(dir);
  auto r = run("calibrate " + dir.string());
  CHECK(r.code == 2);
  CHECK(r.output.find(dir.string() + " is a directory") != std::string::npos);
  r = run("fit " + dir.string());
  CHECK(r.code == 2);
  CHECK(r.output.find("is a directory") != std::string::npos);
  r = run("simulate " + (dir / "missing.json").string());
  CHECK(r.code == 2);
  CHECK(r.output.find("missing.json does not exist") != std::string::npos);
  const auto huge = dir / "huge.json";
  std::ofstream(huge) << R"({"schema": "demcal.campaign/1", "seed": 1e999})";
  r = run("calibrate " + huge.string());
  CHECK(r.code == 2);
  CHECK(r.output.find(huge.string()) != std::string::npos);
  std::filesystem::remove_all(dir);
}
