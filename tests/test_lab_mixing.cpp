// Mixing indices (Eq. 18–19) on constructed arrangements whose answers are known.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <random>

#include "demcal/core/error.hpp"
#include "demcal/lab/mixing_index.hpp"

using demcal::lab::MixingGrid;
using demcal::lab::mixing_indices;
using Vec3 = Eigen::Vector3d;

namespace {
// `per_bin` particles at random points inside each of nx × ny × nz unit bins; species(bin, k) says
// whether the k-th particle of a bin is powder.
template <class Species>
void fill(int nx, int ny, int nz, int per_bin, Species species, std::vector<Vec3>& x, std::vector<char>& powder,
          std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.01, 0.99);
  int bin = 0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k, ++bin)
        for (int q = 0; q < per_bin; ++q) {
          x.emplace_back(i + u(rng), j + u(rng), k + u(rng));
          powder.push_back(species(bin, q) ? 1 : 0);
        }
}
}  // namespace

TEST_CASE("fully segregated: powder in one half of the bins, seeds in the other — M = 0") {
  std::mt19937_64 rng(1);
  std::vector<Vec3> x;
  std::vector<char> powder;
  fill(4, 4, 4, 10, [](int bin, int) { return bin < 32; }, x, powder, rng);
  const auto m = mixing_indices(x, powder, MixingGrid{Vec3::Zero(), 1.0});
  CHECK(m.bins == 64);
  CHECK(m.powder_fraction == doctest::Approx(0.5));
  CHECK(m.lacey == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(m.variance == doctest::Approx(m.segregated_variance));
  CHECK(m.coefficient_of_variation == doctest::Approx(std::sqrt(64.0 / 63.0)));  // x ∈ {0, 1}, x̄ = ½
}

TEST_CASE("perfectly ordered: every bin holds the overall fraction — S² = 0, C_v = 0, M slightly above 1") {
  std::mt19937_64 rng(2);
  std::vector<Vec3> x;
  std::vector<char> powder;
  fill(5, 5, 4, 20, [](int, int q) { return q % 4 != 0; }, x, powder, rng);  // 3/4 powder everywhere
  const auto m = mixing_indices(x, powder, MixingGrid{Vec3::Zero(), 1.0});
  CHECK(m.powder_fraction == doctest::Approx(0.75));
  CHECK(m.coefficient_of_variation == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(m.variance == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(m.lacey == doctest::Approx(1.0 / (1.0 - 1.0 / 20.0)));  // S₀²/(S₀² − S₀²/n)
}

TEST_CASE("random mixture: M ≈ 1 and C_v ≈ √((1−p)/(p·n)) within their sampling error, over seeds") {
  const double p = 0.3;
  const int per_bin = 40, bins = 216;
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    std::mt19937_64 rng(seed);
    std::bernoulli_distribution draw(p);
    std::vector<Vec3> x;
    std::vector<char> powder;
    fill(6, 6, 6, per_bin, [&](int, int) { return draw(rng); }, x, powder, rng);
    const auto m = mixing_indices(x, powder, MixingGrid{Vec3::Zero(), 1.0});
    // S²/S_r² ~ χ²_B/B: its standard deviation √(2/B) = 0.096 bounds 1 − M by about (S_r²/(S₀² − S_r²))·3·0.096.
    const double tolerance = 3 * std::sqrt(2.0 / bins) * m.random_variance / (m.segregated_variance - m.random_variance);
    const double cv_expected = std::sqrt((1 - m.powder_fraction) / (m.powder_fraction * per_bin));
    MESSAGE(fmt::format("seed {}: M = {:.4f} (±{:.4f}), C_v = {:.3f} (binomial {:.3f})", seed, m.lacey, tolerance,
                        m.coefficient_of_variation, cv_expected));
    CHECK(std::abs(m.lacey - 1.0) < tolerance);
    CHECK(m.coefficient_of_variation == doctest::Approx(cv_expected).epsilon(0.2));
  }
}

TEST_CASE("a partly mixed arrangement lies between: 0 < M < 1, and bins below the minimum count are skipped") {
  std::mt19937_64 rng(4);
  std::vector<Vec3> x;
  std::vector<char> powder;
  // Half the bins random at p = ½, half segregated.
  std::bernoulli_distribution coin(0.5);
  fill(4, 4, 4, 30, [&](int bin, int) { return bin < 32 ? coin(rng) : bin < 48; }, x, powder, rng);
  x.emplace_back(100.5, 0.5, 0.5);  // a lone particle far away: one bin with n = 1 < 2, not sampled
  powder.push_back(1);
  const auto m = mixing_indices(x, powder, MixingGrid{Vec3::Zero(), 1.0});
  CHECK(m.bins == 64);
  CHECK(m.lacey > 0.3);
  CHECK(m.lacey < 0.7);
}

TEST_CASE("unequal bins: many sparse seed-only bins beside dense powder bins keep 0 ≤ M (count-weighted S²)") {
  std::vector<Vec3> x;
  std::vector<char> powder;
  // 8 bins of 100 powder particles, 56 bins of 2 seeds: fully segregated with p = 800/912.
  int bin = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k, ++bin) {
        const bool dense = bin < 8;
        for (int q = 0; q < (dense ? 100 : 2); ++q) {
          x.emplace_back(i + 0.5, j + 0.5, k + 0.5);
          powder.push_back(dense ? 1 : 0);
        }
      }
  const auto m = mixing_indices(x, powder, MixingGrid{Vec3::Zero(), 1.0});
  CHECK(m.powder_fraction == doctest::Approx(800.0 / 912.0));
  CHECK(m.lacey == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(m.variance == doctest::Approx(m.segregated_variance));
}

TEST_CASE("mixing input errors name the field") {
  std::vector<Vec3> x{Vec3::Zero(), Vec3(2, 0, 0)};
  std::vector<char> one{1, 1};
  CHECK_THROWS_WITH_AS(mixing_indices(x, {1}, MixingGrid{Vec3::Zero(), 1.0}), doctest::Contains("mixing.species"),
                       demcal::core::InputError);
  CHECK_THROWS_WITH_AS(mixing_indices(x, one, MixingGrid{Vec3::Zero(), 0.0}), doctest::Contains("mixing.bin_size"),
                       demcal::core::InputError);
  CHECK_THROWS_WITH_AS(mixing_indices(x, one, MixingGrid{Vec3::Zero(), 1.0}), doctest::Contains("mixing.bin_size"),
                       demcal::core::InputError);  // every bin has one particle: fewer than 2 sampled
}

// --- The mixing virtual test: seeds and powder fluidized in the coating pot (CFD-DEM) ---

#include "demcal/core/parameter_set.hpp"
#include "demcal/lab/registry.hpp"

namespace {
demcal::core::ParameterSet pot_parameters() {
  demcal::core::ParameterSet s;
  s.scaling_factor = 6;
  const std::vector<std::pair<std::string, double>> values{
      {"seed.density", 1279},   {"seed.shear_modulus", 1.25e7},   {"seed.poisson_ratio", 0.3},
      {"powder.density", 1833}, {"powder.shear_modulus", 3e7},    {"powder.poisson_ratio", 0.296},
      {"steel.density", 7800},  {"steel.shear_modulus", 7e10},    {"steel.poisson_ratio", 0.3},
      {"seed-seed.restitution", 0.5},     {"seed-seed.static_friction", 0.6},    {"seed-seed.rolling_friction", 0.6},
      {"seed-powder.restitution", 0.25},  {"seed-powder.static_friction", 0.78}, {"seed-powder.rolling_friction", 0.25},
      {"powder-powder.restitution", 0.15}, {"powder-powder.static_friction", 0.89}, {"powder-powder.rolling_friction", 0.32},
      {"powder-powder.surface_energy", 0.16},
      {"seed-steel.restitution", 0.57},   {"seed-steel.static_friction", 0.39},  {"seed-steel.rolling_friction", 0.37},
      {"powder-steel.restitution", 0.15}, {"powder-steel.static_friction", 0.72}, {"powder-steel.rolling_friction", 0.29}};
  for (const auto& [n, v] : values) s.parameters.push_back(demcal::core::make_parameter(n, v, "test"));
  return s;
}
}  // namespace

TEST_CASE("mixing test: air below the powder's suspension speed leaves it down, 8 m/s lifts seeds and powder") {
  const nlohmann::json config{{"geometry", std::string(DEMCAL_SOURCE_DIR) + "/data/geometry/coating_pot.json"},
                              {"inlet_velocities", {1.0, 8.0}}, {"seeds_quick", 10}, {"powder_quick", 100},
                              {"simulated_time_quick", 0.03}, {"cell_size", 0.01}, {"progress", false}};
  const auto test = demcal::lab::make_virtual_test("mixing", config);
  const auto r = test->run(pot_parameters(), demcal::lab::RunOptions{});
  const auto& slow = r.diagnostics["speeds"][0];
  const auto& fast = r.diagnostics["speeds"][1];
  MESSAGE(fmt::format("1 m/s: seeds {:.1f} mm, powder {:.1f} mm; 8 m/s: seeds {:.1f} mm, powder {:.1f} mm; {:.1f} s",
                      slow["mean_seed_height_mm"].get<double>(), slow["mean_powder_height_mm"].get<double>(),
                      fast["mean_seed_height_mm"].get<double>(), fast["mean_powder_height_mm"].get<double>(),
                      r.diagnostics["wall_time_s"].get<double>()));
  // The layered start is segregated on the bins: M = 0 at t = 0.
  CHECK(slow["lacey"][0].get<double>() == doctest::Approx(0.0).epsilon(1e-9));
  CHECK(fast["mean_powder_height_mm"].get<double>() > slow["mean_powder_height_mm"].get<double>() + 10);
  CHECK(fast["mean_seed_height_mm"].get<double>() > slow["mean_seed_height_mm"].get<double>());
  for (const auto& speed : r.diagnostics["speeds"])
    for (const auto& m : speed["lacey"]) {
      if (m.is_null()) continue;
      CHECK(m.get<double>() >= -1e-9);
      CHECK(m.get<double>() <= 1.5);
    }
  // The best speed is the one whose Lacey index, averaged over the last 40 % of its run (the default
  // final_fraction), is the largest: recomputed here from each speed's time series.
  double best_u = 0, best_m = -1;
  for (const auto& speed : r.diagnostics["speeds"]) {
    const auto& t = speed["time_s"];
    const double end = t.back().get<double>();
    double sum = 0;
    int n = 0;
    for (std::size_t k = 0; k < t.size(); ++k)
      if (t[k].get<double>() >= 0.6 * end - 1e-12 && !speed["lacey"][k].is_null()) sum += speed["lacey"][k].get<double>(), ++n;
    REQUIRE(n > 0);
    CHECK(speed["final_lacey"].get<double>() == doctest::Approx(sum / n).epsilon(1e-12));
    if (sum / n > best_m) best_m = sum / n, best_u = speed["inlet_velocity_m_per_s"].get<double>();
  }
  CHECK(r.value("best_inlet_velocity") == best_u);
  CHECK(r.value("lacey_index") == doctest::Approx(best_m).epsilon(1e-12));
}

TEST_CASE("mixing config errors name the key") {
  const std::string pot = std::string(DEMCAL_SOURCE_DIR) + "/data/geometry/coating_pot.json";
  CHECK_THROWS_WITH_AS(demcal::lab::make_virtual_test("mixing", {{"inlet_velocities", {2}}}), doctest::Contains("mixing.geometry"),
                       demcal::core::InputError);
  CHECK_THROWS_WITH_AS(demcal::lab::make_virtual_test("mixing", {{"geometry", pot}, {"cell_size", 0.001}}),
                       doctest::Contains("mixing.cell_size"), demcal::core::InputError);
  CHECK_THROWS_WITH_AS(demcal::lab::make_virtual_test("mixing", {{"geometry", pot}, {"inlet_velocities", nlohmann::json::array()}}),
                       doctest::Contains("mixing.inlet_velocities"), demcal::core::InputError);
  CHECK_THROWS_WITH_AS(demcal::lab::make_virtual_test("mixing", {{"geometry", pot}, {"fan", 1}}), doctest::Contains("mixing.fan"),
                       demcal::core::InputError);
  // Too many seeds for the pot: the error names the count's key.
  const auto crowded = demcal::lab::make_virtual_test("mixing", {{"geometry", pot}, {"seeds_quick", 90000}, {"progress", false}});
  CHECK_THROWS_WITH_AS(crowded->run(pot_parameters(), demcal::lab::RunOptions{}), doctest::Contains("mixing.seeds_quick"),
                       demcal::core::InputError);
}
