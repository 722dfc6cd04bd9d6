#include "demcal/lab/mixing_test.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <numbers>
#include <random>

#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/dem/cfd_coupling.hpp"
#include "demcal/dem/clump.hpp"
#include "demcal/dem/gas_flow.hpp"
#include "demcal/dem/system.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/mixing_index.hpp"
#include "demcal/lab/pot_gas.hpp"
#include "demcal/lab/suspension_test.hpp"

namespace demcal::lab {

using Vec3 = Eigen::Vector3d;
using json = nlohmann::json;

MixingTest::MixingTest(MixingConfig c) : config_(std::move(c)) {
  if (config_.pot.profile.size() < 2) throw core::InputError("mixing.geometry", "is required: a coating-pot file or object");
  if (config_.inlet_velocities.empty()) throw core::InputError("mixing.inlet_velocities", "needs at least one speed");
  for (double u : config_.inlet_velocities) core::require_in_range("mixing.inlet_velocities", u, 0.0, 50.0);
  core::require_in_range("mixing.cell_size", config_.gas.cell_size, min_coupled_cell_size, 0.05);
}

std::vector<std::string> MixingTest::factors() const {
  std::vector<std::string> f = material_parameter_names("seed");
  append_unique(f, material_parameter_names("powder"));
  append_unique(f, material_parameter_names("steel"));
  append_unique(f, pair_parameter_names("seed", "seed", false));
  append_unique(f, pair_parameter_names("seed", "powder", false));
  append_unique(f, pair_parameter_names("powder", "powder", true));
  append_unique(f, pair_parameter_names("seed", "steel", false));
  append_unique(f, pair_parameter_names("powder", "steel", false));
  return f;
}

namespace {

// n points of a jittered cubic lattice of spacing a inside the pot, `margin` from its side, layer by
// layer from z0 upward (each layer in random order, so a part-filled last layer is not one-sided).
std::vector<Vec3> fill_layers(const CoatingPot& pot, double a, double z0, double margin, int n, std::mt19937_64& rng,
                              const std::string& field) {
  std::vector<Vec3> points;
  std::uniform_real_distribution<double> jitter(-0.04 * a, 0.04 * a);
  for (double z = z0; static_cast<int>(points.size()) < n; z += a) {
    if (z > pot.top() - margin)
      throw core::InputError(field, fmt::format("{} particles do not fit in the pot at a spacing of {:.3g} mm", n, a * 1e3));
    const double r = pot.radius_at(z) - margin;
    const int m = static_cast<int>(std::floor(r / a));
    std::vector<Vec3> layer;
    for (int i = -m; i <= m; ++i)
      for (int j = -m; j <= m; ++j)
        if (std::hypot(i * a, j * a) < r) layer.emplace_back(i * a + jitter(rng), j * a + jitter(rng), z + jitter(rng));
    std::shuffle(layer.begin(), layer.end(), rng);
    for (const Vec3& p : layer) {
      if (static_cast<int>(points.size()) == n) break;
      points.push_back(p);
    }
  }
  return points;
}

struct Sample {
  double time, cv, lacey;
};

}  // namespace

Responses MixingTest::evaluate(const core::ParameterSet& params, const std::vector<double>&, const RunOptions& o) const {
  const auto clock = std::chrono::steady_clock::now();
  const bool quick = o.profile == "quick";
  const CoatingPot& pot = config_.pot;
  const int n_seeds = quick ? config_.seeds_quick : config_.seeds_paper;
  const int n_powder = quick ? config_.powder_quick : config_.powder_paper;
  const double duration = quick ? config_.simulated_time_quick : config_.simulated_time_paper;
  const double h = config_.coarse_grain > 0 ? config_.coarse_grain : params.scaling_factor;
  core::require_in_range("mixing.coarse_grain (or the parameter set's scaling_factor)", h, 1.0, 100.0);

  std::vector<dem::Material> materials;
  for (const char* m : {"seed", "powder", "steel"}) materials.push_back(material_from(params, m, quick));
  enum { seed_m = 0, powder_m = 1, wall_m = 2 };
  dem::InteractionTable table(materials);
  table.set_pair(seed_m, seed_m, pair_from(params, "seed", "seed", false));
  table.set_pair(seed_m, powder_m, pair_from(params, "seed", "powder", false));
  table.set_pair(powder_m, powder_m, pair_from(params, "powder", "powder", true));
  table.set_pair(seed_m, wall_m, pair_from(params, "seed", "steel", false));
  table.set_pair(powder_m, wall_m, pair_from(params, "powder", "steel", false));
  table.set_pair(wall_m, wall_m, dem::PairParams{});

  const dem::ClumpTemplate seed = dem::red_clover_seed_template();
  const double seed_d = std::cbrt(6 * seed.properties.volume / std::numbers::pi);
  const double parcel_d = h * config_.powder_diameter;
  const double mean_d = (n_seeds * seed_d + n_powder * parcel_d) / (n_seeds + n_powder);
  const double bin = config_.bin_diameters * mean_d;
  const double seed_reach = dem::red_clover_seed_length / 2;  // the seed's bounding sphere
  const double seed_sphericity = ellipsoid_sphericity(dem::red_clover_seed_length, dem::red_clover_seed_width, dem::red_clover_seed_height);

  json per_speed = json::array();
  double best_u = 0, best_m = -1e300, best_cv = 0;
  long total_steps = 0;
  std::size_t cells = 0;
  for (double u_in : config_.inlet_velocities) {
    const auto run_clock = std::chrono::steady_clock::now();
    std::mt19937_64 rng(o.seed);
    dem::SystemOptions system_options;
    system_options.max_overlap_fraction = config_.max_overlap_fraction;
    dem::System s(table, system_options);
    s.set_scaling(dem::ParticleScaling{h});
    pot.add_walls(s, wall_m);
    const auto seed_points = fill_layers(pot, 2.3 * seed_reach, pot.bottom() + 1.2 * seed_reach, 1.2 * seed_reach, n_seeds,
                                         rng, quick ? "mixing.seeds_quick" : "mixing.seeds_paper");
    double seeds_top = pot.bottom();
    for (const Vec3& p : seed_points) {
      dem::ClumpSpec spec;
      spec.position = p;
      spec.orientation = dem::random_orientation(rng);
      spec.material = seed_m;
      s.add_clump(seed, spec);
      seeds_top = std::max(seeds_top, p.z() + seed_reach);
    }
    // The powder layer starts at the next bin boundary above the seeds: the first sample is segregated.
    const double pa = 1.1 * parcel_d;
    const double powder_start = pot.bottom() + std::ceil((seeds_top - pot.bottom()) / bin) * bin + 0.6 * pa;
    for (const Vec3& p : fill_layers(pot, pa, powder_start, parcel_d, n_powder, rng,
                                     quick ? "mixing.powder_quick" : "mixing.powder_paper"))
      s.add_sphere(dem::SphereSpec{p, Vec3::Zero(), Vec3::Zero(), parcel_d / 2, powder_m});
    s.set_time_step_fraction(lab_time_step_fraction);
    require_affordable("mixing", duration, s.time_step(), static_cast<double>(s.size()), o);

    dem::GasFlow gas = make_pot_gas(pot, u_in, config_.gas);
    const dem::GasGrid& grid = gas.grid();
    cells = gas.cell_count();

    dem::CfdCouplingOptions coupling_options;
    coupling_options.dem_steps_per_coupling = config_.dem_steps_per_coupling;
    coupling_options.drag.correlation = config_.drag;
    coupling_options.drag.density = config_.gas.options.density;
    coupling_options.drag.viscosity = config_.gas.options.viscosity;
    // Seeds carry the shape correction of their measured ellipsoid (as the suspension test).
    dem::DragLaw seed_law = coupling_options.drag;
    seed_law.shape = config_.seed_shape;
    seed_law.sphericity = config_.seed_shape == dem::ShapeCorrection::none ? 1.0 : seed_sphericity;
    coupling_options.drag_by_material = {seed_law, coupling_options.drag, coupling_options.drag};
    coupling_options.coarse_grain_by_material = {1.0, h, 1.0};
    dem::CfdCoupling coupling(s, gas, coupling_options);

    const double dt_c = coupling.interval();
    const long intervals = static_cast<long>(std::ceil(duration / dt_c));
    const long every = std::max(1L, std::lround(config_.sample_interval / dt_c));
    std::vector<Sample> series;
    auto sample = [&] {
      std::vector<Vec3> x;
      std::vector<char> powder;
      for (std::size_t b = 0; b < s.body_count(); ++b) {
        x.push_back(s.body_position(b));
        powder.push_back(0);
      }
      for (std::size_t i = 0; i < s.size(); ++i)
        if (s.body_of(i) < 0) {
          x.push_back(s.position(i));
          powder.push_back(1);
        }
      // Every particle counts, as in EDEM's bin group; a sample whose occupied bins hold one species
      // only (a sparse start) has no index and is recorded as null.
      try {
        const MixingIndices m = mixing_indices(x, powder, MixingGrid{grid.origin, bin, 1});
        series.push_back({s.time(), m.coefficient_of_variation, m.lacey});
      } catch (const core::InputError&) {
        series.push_back({s.time(), std::nan(""), std::nan("")});
      }
    };
    sample();
    for (long k = 1; k <= intervals; ++k) {
      coupling.step();
      if (k % every == 0 || k == intervals) sample();
      if (config_.progress && (k * 10) / intervals != ((k - 1) * 10) / intervals && !series.empty())
        fmt::print(stderr, "mixing {:.3g} m/s: t = {:.3f}/{:.3f} s, M = {:.3f}, C_v = {:.3f} ({:.0f} s)\n", u_in, s.time(),
                   duration, series.back().lacey, series.back().cv,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - run_clock).count());
    }
    total_steps += intervals * config_.dem_steps_per_coupling;

    double mean_m = 0, mean_cv = 0;
    int count = 0;
    for (const Sample& smp : series)
      if (smp.time >= (1 - config_.final_fraction) * duration - 1e-12 && std::isfinite(smp.lacey)) {
        mean_m += smp.lacey;
        mean_cv += smp.cv;
        ++count;
      }
    if (count == 0)
      throw core::InputError("mixing", fmt::format("at {} m/s no sample of the final {:.0f} % of the run holds both species in its bins",
                                                   u_in, 100 * config_.final_fraction));
    mean_m /= count;
    mean_cv /= count;
    double seed_z = 0, powder_z = 0;
    for (std::size_t b = 0; b < s.body_count(); ++b) seed_z += (s.body_position(b).z() - pot.bottom()) / s.body_count();
    int parcels = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s.body_of(i) < 0) {
        powder_z += s.position(i).z() - pot.bottom();
        ++parcels;
      }
    powder_z /= std::max(parcels, 1);
    json t = json::array(), cv = json::array(), lacey = json::array();
    auto value_or_null = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
    for (const Sample& smp : series) {
      t.push_back(smp.time);
      cv.push_back(value_or_null(smp.cv));
      lacey.push_back(value_or_null(smp.lacey));
    }
    per_speed.push_back({{"inlet_velocity_m_per_s", u_in},
                         {"final_lacey", mean_m},
                         {"final_powder_cv", mean_cv},
                         {"mean_seed_height_mm", seed_z * 1e3},
                         {"mean_powder_height_mm", powder_z * 1e3},
                         {"gas_steps", gas.steps()},
                         {"pressure_factorizations", gas.pressure_factorizations()},
                         {"wall_time_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - run_clock).count()},
                         {"time_s", t},
                         {"powder_cv", cv},
                         {"lacey", lacey}});
    if (mean_m > best_m) {
      best_m = mean_m;
      best_u = u_in;
      best_cv = mean_cv;
    }
  }

  Responses out;
  out.values.push_back({"best_inlet_velocity", best_u, "m/s"});
  out.values.push_back({"lacey_index", best_m, "-"});
  out.values.push_back({"powder_cv", best_cv, "-"});
  json& d = out.diagnostics;
  d["profile"] = o.profile;
  d["seed"] = o.seed;
  d["seeds"] = n_seeds;
  d["powder_parcels"] = n_powder;
  d["parcel_diameter_mm"] = parcel_d * 1e3;
  d["coarse_grain"] = h;
  d["drag"] = dem::keyword(config_.drag);
  d["seed_drag_shape"] = fmt::format("{}, sphericity {:.3f}", dem::keyword(config_.seed_shape),
                                     config_.seed_shape == dem::ShapeCorrection::none ? 1.0 : seed_sphericity);
  d["gas_cells"] = cells;
  d["bin_size_mm"] = bin * 1e3;
  d["simulated_time_s"] = duration;
  d["dem_steps"] = total_steps;
  d["pot"] = pot.name;
  d["gas"] = describe(config_.gas, pot);
  d["paper_best_inlet_velocity_m_per_s"] = 3.5;
  d["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  d["speeds"] = per_speed;
  return out;
}

void from_json(const json& j, MixingConfig& c) {
  if (!j.is_object()) throw core::InputError("mixing", "must be a JSON object");
  json numbers = j;
  if (j.contains("geometry")) {
    const json& g = j["geometry"];
    c.pot = g.is_string() ? read_coating_pot(g.get<std::string>()) : coating_pot_from_json(g);
    numbers.erase("geometry");
  }
  if (j.contains("inlet_velocities")) {
    c.inlet_velocities = core::get_as<std::vector<double>>(j["inlet_velocities"], "mixing.inlet_velocities");
    numbers.erase("inlet_velocities");
  }
  read_drag_keys(j, numbers, "mixing", c.drag, c.seed_shape);
  read_pot_gas_keys(j, numbers, "mixing", c.gas);
  if (j.contains("progress")) {
    c.progress = core::get_as<bool>(j["progress"], "mixing.progress");
    numbers.erase("progress");
  }
  double seeds_quick = c.seeds_quick, seeds_paper = c.seeds_paper, powder_quick = c.powder_quick,
         powder_paper = c.powder_paper, n_couple = c.dem_steps_per_coupling;
  core::read_number_fields(numbers, "mixing",
                           {{"seeds_quick", &seeds_quick, 2, 1e5, 1, true},
                            {"seeds_paper", &seeds_paper, 2, 1e5, 1, true},
                            {"powder_quick", &powder_quick, 2, 1e6, 1, true},
                            {"powder_paper", &powder_paper, 2, 1e6, 1, true},
                            {"simulated_time_quick", &c.simulated_time_quick, 1e-3, 100, 1},
                            {"simulated_time_paper", &c.simulated_time_paper, 1e-3, 100, 1},
                            {"bin_diameters", &c.bin_diameters, 1, 100, 1},
                            {"sample_interval", &c.sample_interval, 1e-5, 10, 1},
                            {"final_fraction", &c.final_fraction, 0.01, 1, 1},
                            {"dem_steps_per_coupling", &n_couple, 1, 10000, 1, true},
                            {"powder_diameter_mm", &c.powder_diameter, 1e-3, 10, 1e-3},
                            {"coarse_grain", &c.coarse_grain, 1, 100, 1},
                            {"max_overlap_fraction", &c.max_overlap_fraction, 0.01, 0.5, 1}});
  c.seeds_quick = static_cast<int>(seeds_quick);
  c.seeds_paper = static_cast<int>(seeds_paper);
  c.powder_quick = static_cast<int>(powder_quick);
  c.powder_paper = static_cast<int>(powder_paper);
  c.dem_steps_per_coupling = static_cast<int>(n_couple);
}

}  // namespace demcal::lab
