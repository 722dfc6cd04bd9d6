#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <fmt/format.h>
#include <functional>
#include <memory>

#include "demcal/calib/paper_calibration.hpp"
#include "demcal/calib/protocol_fit.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/lab/identity_test.hpp"
#include "demcal/lab/registry.hpp"
#include "demcal/stats/distributions.hpp"
#include "support.hpp"

using namespace demcal;

namespace {

constexpr double true_height = 0.12;  // m: the protocol the reference sweeps are made with
const std::vector<double> restitutions{0.10, 0.15, 0.20, 0.25, 0.30, 0.35};
std::atomic<int> synthetic_runs{0};

// y = e²·H + noise [m]: e the seed-powder restitution, H the config's "drop_height" [m] (a rigid sphere's rebound).
// Half the noise variance is drawn from the seed and e alone, so it repeats at every H as common seeds make a DEM
// test's noise do; the other half afresh per H.
class DropTest : public lab::VirtualTest {
public:
  DropTest(double height, double noise_sd) : height_(height), noise_sd_(noise_sd) {}
  std::string name() const override { return "drop"; }
  std::vector<std::string> factors() const override { return {"seed-powder.restitution"}; }
  std::vector<std::string> responses() const override { return {"rebound_height"}; }

protected:
  lab::Responses evaluate(const core::ParameterSet&, const std::vector<double>& x, const lab::RunOptions& o) const override {
    ++synthetic_runs;
    const double shared = lab::standard_normal(lab::IdentityTest::noise_seed(o.seed, {x[0]}));
    const double own = lab::standard_normal(lab::IdentityTest::noise_seed(o.seed, {x[0], height_}));
    lab::Responses r;
    r.values.push_back({"rebound_height", x[0] * x[0] * height_ + noise_sd_ * (shared + own) / std::sqrt(2.0), "m"});
    return r;
  }

private:
  double height_, noise_sd_;
};

// The drop test's config is {"drop_height": H}, strict as the real tests' are.
calib::TestFactory drop_factory(double noise_sd) {
  return [noise_sd](const std::string&, const nlohmann::json& config) {
    core::check_keys(config, "drop", {"drop_height"});
    const double h = config.value("drop_height", 0.15);
    core::require_in_range("drop.drop_height", h, 1e-3, 2.0);
    return std::make_unique<DropTest>(h, noise_sd);
  };
}

calib::ProtocolSweep drop_sweep(const std::vector<double>& values = restitutions) {
  calib::ProtocolSweep s;
  s.base.test = "drop";
  s.base.params.parameters.push_back(core::make_parameter("seed-powder.restitution", 0.2, "test"));
  s.base.options.seed = 1;
  s.parameter = "seed-powder.restitution";
  s.values = values;
  s.protocol = "drop_height";
  s.low = 0.06;
  s.high = 0.25;
  return s;
}

calib::ProtocolGridOptions drop_options(double noise_sd, int replicates = 4) {
  calib::ProtocolGridOptions o;
  o.replicates = replicates;
  o.jobs = 2;
  o.factory = drop_factory(noise_sd);
  return o;
}

// e²·H at each e, plus the reference's own seeded noise of sd `sd` [m].
calib::ProtocolReference reference_at(double height, const std::vector<double>& e, double sd, std::uint64_t seed) {
  calib::ProtocolReference r{{}, {sd}};
  for (std::size_t i = 0; i < e.size(); ++i)
    r.y.push_back(e[i] * e[i] * height + sd * lab::standard_normal(seed * 1000 + i));
  return r;
}

// The field of the InputError f throws ("" if it throws none).
std::string error_field(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::InputError& e) {
    MESSAGE(std::string(e.what()));
    return e.field();
  }
  return "";
}

}  // namespace

TEST_CASE("protocol fit: a synthetic y = e^2 H sweep made at H = 0.12 m gives H back inside a closed interval") {
  const double noise = 0.3e-3, reference_sd = 0.5e-3;  // m
  const calib::ProtocolGrid grid = calib::run_protocol_grid(drop_sweep(), drop_options(noise));
  REQUIRE(grid.protocol_values.size() == 7);
  CHECK(grid.unit == "m");
  CHECK(grid.seeds == std::vector<std::uint64_t>{1, 2, 3, 4});
  const calib::ProtocolFit fit = calib::fit_protocol(grid, reference_at(true_height, restitutions, reference_sd, 7));
  MESSAGE(fmt::format("H = {:.4f} m, 95 % interval {:.4f} .. {:.4f}, chi2 {:.2f} on {} df, p = {:.3f}", fit.best, fit.low, fit.high,
                      fit.chi2_min, fit.df, fit.p_value));
  CHECK(fit.low <= true_height);
  CHECK(true_height <= fit.high);
  CHECK(fit.high - fit.low < 0.25 * (0.25 - 0.06));
  CHECK_FALSE(fit.open_low);
  CHECK_FALSE(fit.open_high);
  CHECK(fit.df == 5);
  CHECK(fit.reproduces);
  // The smoothed curve at the best H is e²·H within its own sd's few multiples.
  for (const auto& c : fit.curve) CHECK(std::abs(c.model - c.x * c.x * fit.best) < 4 * c.model_sd + 1e-9);
  const std::string verdict = calib::protocol_verdict(grid, fit, 1e3, "mm");
  MESSAGE(verdict);
  CHECK(verdict.find("reproduces the curve within its noise") != std::string::npos);
  const nlohmann::json j = calib::to_json(grid, fit);
  CHECK(j["best"]["value"] == fit.best);
  CHECK(j["best"]["interval"][1] == fit.high);
  REQUIRE(j["grid"].size() == 7);
  CHECK(j["grid"][3]["mean"].size() == restitutions.size());
  CHECK(j["curve"][2]["miss"] == fit.curve[2].miss());
}

TEST_CASE("protocol fit: a reference no H can make (falling with e) is not reproduced, its misfit named in mm") {
  const calib::ProtocolGrid grid = calib::run_protocol_grid(drop_sweep(), drop_options(0.3e-3));
  calib::ProtocolReference falling = reference_at(true_height, restitutions, 0.5e-3, 7);
  for (std::size_t i = 0; i < falling.y.size(); ++i) falling.y[i] = 0.016 - falling.y[i];
  const calib::ProtocolFit fit = calib::fit_protocol(grid, falling);
  const std::string verdict = calib::protocol_verdict(grid, fit, 1e3, "mm");
  MESSAGE(verdict);
  CHECK_FALSE(fit.reproduces);
  CHECK(fit.p_value < 0.05);
  CHECK(verdict.find("No value of drop_height in [0.06, 0.25] reproduces the curve") != std::string::npos);
  CHECK(verdict.find(" mm at seed-powder.restitution = ") != std::string::npos);
}

TEST_CASE("protocol fit: a response with a step in the setting, which the quadratic cannot follow, is undecided") {
  // A deterministic test whose response jumps between the first two grid points (as the incline's sliding angle
  // does in its onset threshold): the quadratic's misfit (several mm) dwarfs the reference's 0.5 mm, and
  // would otherwise be counted as the model's noise and let a reference on neither branch pass.
  calib::ProtocolGrid grid;
  grid.sweep = drop_sweep({0.1, 0.2, 0.3});
  grid.protocol_values = {0.06, 0.098, 0.136, 0.174, 0.212, 0.25};
  grid.seeds = {1, 2};
  for (double p : grid.protocol_values) {
    std::vector<std::vector<double>> at_p;
    for (double e : grid.sweep.values) {
      const double y = p < 0.07 ? 1e-3 : 0.01 + 0.02 * e;  // m
      at_p.push_back({y, y});
    }
    grid.runs.push_back(at_p);
  }
  // The reference is the smoothed model at 0.15 m itself, on neither branch: χ² is zero there.
  calib::ProtocolReference between{{0.007, 0.009, 0.011}, {0.5e-3}};
  const calib::ProtocolFit first = calib::fit_protocol(grid, between);
  for (std::size_t i = 0; i < between.y.size(); ++i) between.y[i] = first.curve_at(0.15)[i].model;
  CHECK(std::abs(between.y[0] - 0.012) > 0.5e-3);  // off the branch by more than the reference's sd
  const calib::ProtocolFit fit = calib::fit_protocol(grid, between);
  const std::string verdict = calib::protocol_verdict(grid, fit, 1e3, "mm");
  MESSAGE(verdict);
  CHECK(fit.p_value >= 0.05);  // χ² alone would pass it
  CHECK_FALSE(fit.reproduces);
  CHECK(fit.inadequate_smoothing == 0);
  CHECK(verdict.find("Undecided") == 0);
  CHECK(verdict.find("seed-powder.restitution = 0.1 it misses the grid by up to") != std::string::npos);
  // The same grid without the step is smooth: the reference on its branch is then reproduced.
  for (auto& at_p : grid.runs)
    for (std::size_t i = 0; i < at_p.size(); ++i) at_p[i] = {0.01 + 0.02 * grid.sweep.values[i], 0.01 + 0.02 * grid.sweep.values[i]};
  const calib::ProtocolFit smooth = calib::fit_protocol(grid, {{0.012, 0.014, 0.016}, {0.5e-3}});
  CHECK(smooth.reproduces);
  CHECK(smooth.inadequate_smoothing == 3);
}

TEST_CASE("protocol fit: over 200 references at H = 0.12 m the 95 % interval covers it and chi2 rejects about 5 %") {
  const calib::ProtocolGrid grid = calib::run_protocol_grid(drop_sweep(), drop_options(0.3e-3));
  int covered = 0, rejected = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    const calib::ProtocolFit fit = calib::fit_protocol(grid, reference_at(true_height, restitutions, 0.5e-3, 100 + t));
    covered += fit.low <= true_height && true_height <= fit.high;
    rejected += !fit.reproduces;
  }
  MESSAGE(fmt::format("covered {} of {}, rejected {}", covered, trials, rejected));
  CHECK(covered >= 0.90 * trials);
  CHECK(covered <= 0.99 * trials);
  CHECK(rejected >= 0.01 * trials);
  CHECK(rejected <= 0.10 * trials);
}

TEST_CASE("protocol fit: a deterministic test needs --reference-sd, and with it the misses are weighed by that sd") {
  const calib::ProtocolGrid grid = calib::run_protocol_grid(drop_sweep({0.1, 0.2, 0.3}), drop_options(0, 2));
  calib::ProtocolReference exact = reference_at(true_height, {0.1, 0.2, 0.3}, 0, 1);
  exact.sd.clear();
  CHECK(error_field([&] { calib::fit_protocol(grid, exact); }) == "--reference-sd");
  exact.sd = {0.2e-3};
  const calib::ProtocolFit fit = calib::fit_protocol(grid, exact);
  // Noise-free data on an exact quadratic (y is linear in H): the minimum sits on 0.12 and χ² vanishes there.
  CHECK(fit.best == doctest::Approx(true_height).epsilon(1e-6));
  CHECK(fit.chi2_min < 1e-8);
  // Δχ² = 3.84 at sd 0.2 mm: |H − 0.12|·√Σe⁴ = 0.2 mm · 1.96.
  const double half = 0.2e-3 * std::sqrt(stats::chi2_quantile(0.95, 1)) / std::sqrt(1e-4 + 16e-4 + 81e-4);
  CHECK(fit.high - fit.best == doctest::Approx(half).epsilon(1e-3));
}

TEST_CASE("protocol fit: bad input is refused before the first run, naming the option") {
  const calib::ProtocolReference reference = reference_at(true_height, restitutions, 0.5e-3, 7);
  const int runs_before = synthetic_runs;
  auto field = [](calib::ProtocolSweep s, calib::ProtocolGridOptions o) {
    return error_field([&] { calib::run_protocol_grid(s, o); });
  };
  calib::ProtocolSweep s = drop_sweep();
  s.low = 0.25, s.high = 0.06;
  CHECK(field(s, drop_options(0.3e-3)) == "--range");
  s = drop_sweep();
  s.points = 2;
  CHECK(field(s, drop_options(0.3e-3)) == "--points");
  s = drop_sweep();
  s.protocol = "drop_hieght";
  CHECK(field(s, drop_options(0.3e-3)) == "--protocol");
  s.protocol = "drop_height";
  s.high = 5.0;  // outside what the test's config accepts
  CHECK(field(s, drop_options(0.3e-3)) == "--protocol");
  calib::ProtocolGridOptions many = drop_options(0.3e-3, 500);
  CHECK(field(drop_sweep(), many) == "--max-runs");
  s = drop_sweep();
  s.parameter = "seed-powder.static_friction";
  CHECK(field(s, drop_options(0.3e-3)) == "--parameter");
  s = drop_sweep({0.1, NAN});
  CHECK(field(s, drop_options(0.3e-3)) == "--values");
  CHECK(synthetic_runs == runs_before);
  CHECK(error_field([&] { calib::check_reference({{1e-3, 2e-3}, {}}, restitutions.size()); }) == "--reference");
  CHECK(error_field([&] { calib::check_reference({reference.y, {1e-3, 2e-3}}, restitutions.size()); }) == "--reference-sd");
  CHECK(error_field([&] { calib::check_reference({reference.y, {-1e-3}}, restitutions.size()); }) == "--reference-sd");
  calib::ProtocolFitOptions cubic;
  cubic.degree = 3;
  CHECK(error_field([&] { calib::check_fit_options(cubic, 3); }) == "--degree");
  CHECK(error_field([&] { calib::check_fit_options(cubic, 4); }).empty());
  // The real rebound test's strict config refuses a key it does not have.
  calib::ProtocolSweep rebound = drop_sweep();
  rebound.base.test = "rebound";
  rebound.protocol = "drop_hieght";
  CHECK(field(rebound, calib::ProtocolGridOptions{}) == "--protocol");
}

namespace {

core::ParameterSet paper_set() {
  static const core::ParameterSet s = calib::calibrate_from_paper_data({std::string(DEMCAL_SOURCE_DIR) + "/data/paper", 1});
  return s;
}

core::ParameterSet with_restitution(double e) {
  core::ParameterSet s = paper_set();
  core::Parameter p = s.get("seed-powder.restitution");
  p.value = e;
  s.set(p);
  return s;
}

}  // namespace

TEST_CASE("protocol fit: demcal's own rebound sweep made at drop_height 0.12 m gives 0.12 back (sphere body)") {
  // A sphere has no orientation to average: one deterministic run per point, so the reference's sd is stated.
  const std::vector<double> e{0.10, 0.20, 0.35};
  const auto truth = lab::make_virtual_test("rebound", {{"body", "sphere"}, {"drop_height", true_height}});
  calib::ProtocolReference reference{{}, {0.1e-3}};
  for (double x : e) reference.y.push_back(truth->run(with_restitution(x), {}).value("rebound_height"));
  calib::ProtocolSweep s;
  s.base = {"rebound", {{"body", "sphere"}}, paper_set(), {}};
  s.parameter = "seed-powder.restitution";
  s.values = e;
  s.protocol = "drop_height";
  s.low = 0.06;
  s.high = 0.25;
  s.points = 5;
  calib::ProtocolGridOptions o;
  o.replicates = 2;
  o.jobs = 2;
  const calib::ProtocolGrid grid = calib::run_protocol_grid(s, o);
  const calib::ProtocolFit fit = calib::fit_protocol(grid, reference);
  MESSAGE(fmt::format("rebound: drop_height = {:.5f} m, 95 % interval {:.5f} .. {:.5f}, chi2 {:.3g} on {} df, p = {:.3f}, "
                      "grid {:.1f} s", fit.best, fit.low, fit.high, fit.chi2_min, fit.df, fit.p_value, grid.wall_seconds));
  MESSAGE(calib::protocol_verdict(grid, fit, 1e3, "mm"));
  CHECK(fit.low <= true_height);
  CHECK(true_height <= fit.high);
  CHECK(fit.high - fit.low < 0.1 * (s.high - s.low));
  CHECK(fit.reproduces);
  reference.sd.clear();
  CHECK(error_field([&] { calib::fit_protocol(grid, reference); }) == "--reference-sd");

  // The command line on a smaller grid: the same answer in its Markdown, a figure, and a bad --points named.
  const auto dir = test_support::fresh_dir("protocol_fit");
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "sphere.json") << R"({"body": "sphere"})";
  }
  const std::string args = fmt::format(
      "protocol-fit rebound --paper-data --config {} --parameter seed-powder.restitution --values 0.1,0.35 "
      "--reference {:.6g},{:.6g} --reference-sd 0.1 --protocol drop_height --range 0.06,0.25 --replicates 2 --jobs 2",
      (dir / "sphere.json").string(), reference.y[0] * 1e3, reference.y[2] * 1e3);
  const auto md = test_support::run_cli(args + fmt::format(" --points 3 --plots {}", dir.string()));
  MESSAGE(md.output);
  CHECK(md.code == 0);
  CHECK(md.output.find("## Fit") != std::string::npos);
  CHECK(md.output.find("reproduces the curve within its noise") != std::string::npos);
  CHECK(md.output.find("demcal: grid point 3/3 (drop_height = 0.25) done") != std::string::npos);
  CHECK(std::filesystem::exists(dir / "protocol-fit.png"));
  const auto bad = test_support::run_cli(args + " --points 2");
  CHECK(bad.code == 2);
  CHECK(bad.output.find("--points") != std::string::npos);
  std::filesystem::remove_all(dir);
}
