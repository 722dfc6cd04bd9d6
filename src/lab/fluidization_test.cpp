#include "demcal/lab/fluidization_test.hpp"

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
#include "demcal/lab/fluidization_curve.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/suspension_test.hpp"

namespace demcal::lab {

using Vec3 = Eigen::Vector3d;
using json = nlohmann::json;

const std::vector<double>& FluidizationConfig::steps() const {
  if (!velocity_fractions.empty()) return velocity_fractions;
  return bed == FluidizedBed::powder ? powder_bed_velocity_fractions : seed_bed_velocity_fractions;
}

FluidizationTest::FluidizationTest(FluidizationConfig c) : config_(std::move(c)) {
  const auto& f = config_.steps();
  if (f.size() < 3) throw core::InputError("fluidization.velocity_fractions", "needs at least three steps (U / U_mf of Wen–Yu)");
  for (std::size_t k = 0; k < f.size(); ++k) {
    core::require_in_range("fluidization.velocity_fractions", f[k], 0.0, 50.0);
    if (k > 0 && !(f[k] < f[k - 1]))
      throw core::InputError("fluidization.velocity_fractions", "must decrease strictly: the bed is defluidized step by step");
  }
  if (config_.cell_size < min_coupled_cell_size || config_.column_width < 3 * config_.cell_size * (1 - 1e-9))
    throw core::InputError("fluidization.cell_size_mm",
                           fmt::format("{:.3g} mm must be at least {:.3g} mm (a seed is 2 mm long) and a third of column_width_mm ({:.3g} mm) at most",
                                       config_.cell_size * 1e3, min_coupled_cell_size * 1e3, config_.column_width * 1e3));
}

namespace {
const char* bed_material(FluidizedBed bed) { return bed == FluidizedBed::powder ? "powder" : "seed"; }
}  // namespace

std::vector<std::string> FluidizationTest::factors() const {
  const char* m = bed_material(config_.bed);
  std::vector<std::string> f = material_parameter_names(m);
  append_unique(f, material_parameter_names("steel"));
  append_unique(f, pair_parameter_names(m, m, config_.bed == FluidizedBed::powder));
  append_unique(f, pair_parameter_names(m, "steel", false));
  return f;
}

namespace {

struct Column {
  double width = 0, cell = 0, top = 0;  // [m]; the distributor is at z = 0, the screen at z = top
  int lateral_cells = 0, plenum_cells = 0;
  double area() const { return width * width; }
  double low_probe() const { return -(plenum_cells - 0.5) * cell; }  // centre of the lowest gas layer
  double high_probe() const { return top - 0.5 * cell; }
};

// n seeds on a jittered lattice in the periodic column from just above the distributor upward, in
// random orientations; returns the height of the highest seed's bounding sphere.
double pour_seeds(dem::System& s, const dem::ClumpTemplate& seed, int n, double width, std::mt19937_64& rng) {
  const double reach = dem::red_clover_seed_length / 2;  // the seed's bounding sphere
  const int per_row = std::max(1, static_cast<int>(std::floor(width / (2.1 * reach))));
  const double a = width / per_row;
  std::uniform_real_distribution<double> jitter(-0.02 * a, 0.02 * a);
  double top = 0;
  for (int k = 0; k < n; ++k) {
    const int layer = k / (per_row * per_row), i = k % per_row, j = (k / per_row) % per_row;
    dem::ClumpSpec spec;
    spec.position = Vec3((i + 0.5) * a - width / 2 + jitter(rng), (j + 0.5) * a - width / 2 + jitter(rng),
                         1.1 * reach + layer * 2.1 * reach);
    spec.orientation = dem::random_orientation(rng);
    spec.material = 0;
    s.add_clump(seed, spec);
    top = std::max(top, spec.position.z() + reach);
  }
  return top;
}

// n parcels of diameter d on a jittered cubic lattice in the periodic column, layer by layer; returns
// the highest parcel's top.
double pour_parcels(dem::System& s, int n, double d, double width, std::mt19937_64& rng) {
  const int per_row = std::max(1, static_cast<int>(std::floor(width / (1.1 * d))));
  const double a = width / per_row;
  std::uniform_real_distribution<double> jitter(-0.02 * a, 0.02 * a);
  double top = 0;
  for (int k = 0; k < n; ++k) {
    const int layer = k / (per_row * per_row), i = k % per_row, j = (k / per_row) % per_row;
    const Vec3 x((i + 0.5) * a - width / 2 + jitter(rng), (j + 0.5) * a - width / 2 + jitter(rng), 0.55 * d + layer * 1.1 * d);
    s.add_sphere(dem::SphereSpec{x, Vec3::Zero(), Vec3::Zero(), d / 2, 0});
    top = std::max(top, x.z() + d / 2);
  }
  return top;
}

// Mean height of the bed's grains: the clumps' centres of mass, or the free spheres' centres.
double mean_grain_height(const dem::System& s) {
  if (s.body_count() > 0) {
    double z = 0;
    for (std::size_t b = 0; b < s.body_count(); ++b) z += s.body_position(b).z();
    return z / static_cast<double>(s.body_count());
  }
  double z = 0;
  for (std::size_t i = 0; i < s.size(); ++i) z += s.position(i).z();
  return z / static_cast<double>(s.size());
}

dem::GasFlow make_gas(const Column& c, const FluidizationConfig& cfg) {
  dem::GasGrid grid;
  grid.cell_size = c.cell;
  grid.cells = {c.lateral_cells, c.lateral_cells, c.plenum_cells + static_cast<int>(std::lround(c.top / c.cell))};
  grid.origin = Vec3(-c.width / 2, -c.width / 2, -c.plenum_cells * c.cell);
  dem::GasFlowOptions o;
  o.density = cfg.gas_density;
  o.viscosity = cfg.gas_viscosity;
  dem::GasFlow gas(grid, o);
  gas.set_periodic(0);
  gas.set_periodic(1);
  dem::GasBoundary outlet;
  outlet.kind = dem::GasBoundaryKind::outlet;
  gas.set_boundary(dem::BoxFace::z_high, outlet);
  return gas;
}

void set_inlet(dem::GasFlow& gas, double u) {
  dem::GasBoundary inlet;
  inlet.kind = dem::GasBoundaryKind::inlet;
  inlet.velocity = Vec3(0, 0, u);
  gas.set_boundary(dem::BoxFace::z_low, inlet);
}

struct Step {
  double velocity = 0, fraction = 0;         // U [m/s], U / U_mf(Wen–Yu)
  double pressure_drop = 0, pressure_sd = 0;  // mean and sd over the averaged part [Pa]
  double voidage = 0, bed_height = 0;        // ε_bed [-], 2·z̄ [m]
  double min_cell_voidage = 1;               // over the fluid cells at the step's end
};

// Runs `duration` of coupled time and averages ΔP, ε_bed and the bed height over its last `share`.
Step hold(dem::CfdCoupling& coupling, const dem::GasFlow& gas, const dem::System& s, const Column& c, double duration,
          double share, double grain_volume, int grains) {
  const long intervals = std::max(1L, static_cast<long>(std::ceil(duration / coupling.interval())));
  const long first = intervals - std::max(1L, std::lround(share * intervals));
  double n = 0, dp = 0, dp2 = 0, height = 0;
  for (long k = 0; k < intervals; ++k) {
    coupling.step();
    if (k < first) continue;
    const double p = gas.pressure_drop(2, c.low_probe(), c.high_probe());
    n += 1;
    dp += p;
    dp2 += p * p;
    height += 2 * mean_grain_height(s);
  }
  Step r;
  r.pressure_drop = dp / n;
  r.pressure_sd = std::sqrt(std::max(0.0, dp2 / n - r.pressure_drop * r.pressure_drop));
  r.bed_height = height / n;
  r.voidage = 1 - grains * grain_volume / (c.area() * r.bed_height);
  for (std::size_t cell = 0; cell < gas.cell_count(); ++cell)
    if (gas.is_fluid(cell)) r.min_cell_voidage = std::min(r.min_cell_voidage, gas.voidage(cell));
  return r;
}

// ε_mf: the voidage of the loosest fixed bed, the step at the top of the fixed-bed branch (above
// it a slugging bed's mean voidage says where the slug was, not how the bed packs).
double voidage_at(const std::vector<Step>& steps, double u) {
  for (const Step& st : steps)
    if (st.velocity == u) return st.voidage;
  return steps.back().voidage;
}

json step_json(const Step& st) {
  return json{{"velocity_m_per_s", st.velocity},   {"fraction_of_wen_yu", st.fraction},
              {"pressure_drop_pa", st.pressure_drop}, {"pressure_drop_sd_pa", st.pressure_sd},
              {"bed_voidage", st.voidage},           {"bed_height_mm", st.bed_height * 1e3},
              {"min_cell_voidage", st.min_cell_voidage}};
}

}  // namespace

Responses FluidizationTest::evaluate(const core::ParameterSet& params, const std::vector<double>&, const RunOptions& o) const {
  const auto clock = std::chrono::steady_clock::now();
  const bool quick = o.profile == "quick";
  const FluidizationConfig& cfg = config_;
  const bool powder = cfg.bed == FluidizedBed::powder;
  const char* m = bed_material(cfg.bed);
  const int grains = powder ? (quick ? cfg.powder_quick : cfg.powder_paper) : (quick ? cfg.seeds_quick : cfg.seeds_paper);
  const double hold_time = quick ? cfg.hold_time_quick : cfg.hold_time_paper;
  const double h = !powder ? 1.0 : cfg.coarse_grain > 0 ? cfg.coarse_grain : params.scaling_factor;
  core::require_in_range("fluidization.coarse_grain (or the parameter set's scaling_factor)", h, 1.0, 100.0);

  std::vector<dem::Material> materials{material_from(params, m, quick), material_from(params, "steel", quick)};
  dem::InteractionTable table(materials);
  table.set_pair(0, 0, pair_from(params, m, m, powder));
  table.set_pair(0, 1, pair_from(params, m, "steel", false));
  table.set_pair(1, 1, dem::PairParams{});
  dem::SystemOptions system_options;
  system_options.max_overlap_fraction = cfg.max_overlap_fraction;
  dem::System s(table, system_options);

  Column col;
  col.lateral_cells = std::max(3, static_cast<int>(std::lround(cfg.column_width / cfg.cell_size)));
  col.width = cfg.column_width;
  col.cell = col.width / col.lateral_cells;
  col.plenum_cells = cfg.plenum_cells;
  s.set_periodic(0, -col.width / 2, col.width / 2);
  s.set_periodic(1, -col.width / 2, col.width / 2);
  std::mt19937_64 rng(o.seed);
  // The clump's mass follows the material's density (System::add_clump).
  const double parcel = h * cfg.powder_diameter;
  const double poured_top = powder ? pour_parcels(s, grains, parcel, col.width, rng)
                                   : pour_seeds(s, dem::red_clover_seed_template(), grains, col.width, rng);
  // Twice the poured height: a bed blown up at the first steps stays clear of the screen.
  col.top = std::ceil(2 * poured_top / col.cell) * col.cell;
  dem::PlaneWall distributor;
  distributor.material = 1;
  s.add_wall(distributor);
  dem::PlaneWall screen;
  screen.point = Vec3(0, 0, col.top);
  screen.normal = -Vec3::UnitZ();
  screen.material = 1;
  s.add_wall(screen);
  s.set_time_step_fraction(lab_time_step_fraction);
  const double simulated = cfg.settle_time + hold_time * static_cast<double>(cfg.steps().size() - 1);
  require_affordable("fluidization", simulated, s.time_step(), static_cast<double>(s.size()), o);

  // d: the diameter the correlations see (the seed's volume-equivalent, or the real powder particle's).
  const double g = s.gravity().norm(), rho_p = materials[0].density;
  const double d = powder ? cfg.powder_diameter : s.body_equivalent_diameter(0);
  const double grain_d = powder ? parcel : d;
  const double grain_volume = std::numbers::pi / 6 * grain_d * grain_d * grain_d;
  const dem::ShapeCorrection shape = powder ? dem::ShapeCorrection::none : cfg.seed_shape;
  const double psi = shape == dem::ShapeCorrection::none
                         ? 1.0
                         : ellipsoid_sphericity(dem::red_clover_seed_length, dem::red_clover_seed_width, dem::red_clover_seed_height);
  const double u_wen_yu = wen_yu_minimum_fluidization(d, rho_p, cfg.gas_density, cfg.gas_viscosity, g);
  const double weight_per_area = grains * (powder ? s.mass(0) : s.body_mass(0)) * g / col.area();

  dem::GasFlow gas = make_gas(col, cfg);
  set_inlet(gas, cfg.steps().front() * u_wen_yu);
  dem::CfdCouplingOptions co;
  co.dem_steps_per_coupling = cfg.dem_steps_per_coupling;
  co.drag.correlation = cfg.drag;
  co.drag.density = cfg.gas_density;
  co.drag.viscosity = cfg.gas_viscosity;
  co.drag.shape = shape;
  co.drag.sphericity = psi;
  co.model_b_drag = cfg.model_b_drag;
  co.coarse_grain_by_material = {h, 1.0};
  dem::CfdCoupling coupling(s, gas, co);

  std::vector<Step> steps;
  std::vector<DefluidizationPoint> curve;
  for (std::size_t k = 0; k < cfg.steps().size(); ++k) {
    const double u = cfg.steps()[k] * u_wen_yu;
    set_inlet(gas, u);
    Step st = hold(coupling, gas, s, col, k == 0 ? cfg.settle_time : hold_time, cfg.average_fraction, grain_volume, grains);
    st.velocity = u;
    st.fraction = cfg.steps()[k];
    steps.push_back(st);
    // The first step prepares the bed (the poured grains fall and fluidize; a powder bed is blown
    // against the screen, ΔP above W/A): it is reported, not read.
    if (k > 0) curve.push_back({u, st.pressure_drop});
    if (cfg.progress)
      fmt::print(stderr, "fluidization step {}/{}: U = {:.4g} m/s, dP = {:.4g} Pa (W/A {:.4g}), bed voidage {:.3f} ({:.0f} s)\n", k + 1,
                 cfg.steps().size(), u, st.pressure_drop, weight_per_area, st.voidage,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count());
  }
  const MinimumFluidization mf = minimum_fluidization(curve, weight_per_area, cfg.fixed_bed_fraction);
  if (mf.plateau_points == 0) {
    double highest = 0;
    for (const DefluidizationPoint& p : curve) highest = std::max(highest, p.pressure_drop);
    throw core::InputError("fluidization.velocity_fractions",
                           fmt::format("no step lies above the measured U_mf {:.4g} m/s ({:.3g} × Wen–Yu): ΔP stayed below W/A at every "
                                       "measured step (at most {:.0f} % of it). Start higher, or the bed channels instead of "
                                       "fluidizing (a cohesive bed: see its surface energy)",
                                       mf.velocity, mf.velocity / u_wen_yu, 100 * highest / weight_per_area));
  }
  const double eps_mf = voidage_at(steps, mf.fixed_bed_top_velocity);
  const double u_ergun = ergun_minimum_fluidization(d, rho_p, cfg.gas_density, cfg.gas_viscosity, eps_mf, psi, g);

  Responses out;
  out.values = {{"minimum_fluidization_velocity", mf.velocity, "m/s"}, {"plateau_over_weight", mf.plateau / weight_per_area, "-"}};
  json& dg = out.diagnostics;
  dg["seed"] = o.seed;
  dg["profile"] = o.profile;
  dg["bed"] = powder ? "powder" : "seeds";
  dg["grains"] = grains;
  dg["particles"] = s.size();
  dg["column"] = fmt::format("square {:.3g} x {:.3g} mm, periodic sides, distributor at 0, screen at {:.3g} mm", col.width * 1e3,
                             col.width * 1e3, col.top * 1e3);
  dg["pressure_drop_measure"] = "mean gas pressure of the lowest plenum layer minus that of the top layer (empty column: 0)";
  dg["gas_cells"] = gas.cell_count();
  dg["cell_size_mm"] = col.cell * 1e3;
  dg["correlation_diameter_mm"] = d * 1e3;
  dg["grain_diameter_mm"] = grain_d * 1e3;
  dg["coarse_grain"] = h;
  dg["grain_density_kg_per_m3"] = rho_p;
  dg["sphericity"] = psi;
  dg["drag"] = dem::keyword(cfg.drag);
  dg["drag_shape"] = dem::keyword(shape);
  dg["model_b_drag"] = cfg.model_b_drag;
  dg["weight_per_area_pa"] = weight_per_area;
  dg["plateau_pa"] = mf.plateau;
  dg["plateau_points"] = mf.plateau_points;
  dg["fixed_bed_points"] = mf.fixed_bed_points;
  dg["fixed_bed_line_pa"] = fmt::format("{:.4g} + {:.4g} U", mf.intercept, mf.slope);
  dg["voidage_at_umf"] = eps_mf;
  dg["umf_wen_yu_m_per_s"] = u_wen_yu;
  dg["umf_ergun_m_per_s"] = u_ergun;
  dg["umf_over_wen_yu"] = mf.velocity / u_wen_yu;
  dg["umf_over_ergun"] = mf.velocity / u_ergun;
  dg["archimedes_number"] = archimedes_number(d, rho_p, cfg.gas_density, cfg.gas_viscosity, g);
  dg["time_step_s"] = s.time_step();
  dg["simulated_time_s"] = simulated;
  dg["dem_steps"] = coupling.steps() * cfg.dem_steps_per_coupling;
  dg["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  dg["curve"] = json::array();
  for (std::size_t k = 0; k < steps.size(); ++k) {
    dg["curve"].push_back(step_json(steps[k]));
    dg["curve"].back()["preparation"] = k == 0;
  }
  return out;
}

void from_json(const json& j, FluidizationConfig& c) {
  if (!j.is_object()) throw core::InputError("fluidization", "must be a JSON object");
  json numbers = j;
  if (j.contains("velocity_fractions")) {
    c.velocity_fractions = core::get_as<std::vector<double>>(j["velocity_fractions"], "fluidization.velocity_fractions");
    numbers.erase("velocity_fractions");
  }
  read_drag_keys(j, numbers, "fluidization", c.drag, c.seed_shape);
  if (j.contains("bed")) {
    const std::string bed = core::get_as<std::string>(j["bed"], "fluidization.bed");
    if (bed != "seeds" && bed != "powder") throw core::InputError("fluidization.bed", "must be \"seeds\" or \"powder\", got \"" + bed + "\"");
    c.bed = bed == "powder" ? FluidizedBed::powder : FluidizedBed::seeds;
    numbers.erase("bed");
  }
  for (auto [key, target] : {std::pair<const char*, bool*>{"progress", &c.progress}, {"model_b_drag", &c.model_b_drag}})
    if (j.contains(key)) {
      *target = core::get_as<bool>(j[key], std::string("fluidization.") + key);
      numbers.erase(key);
    }
  double seeds_quick = c.seeds_quick, seeds_paper = c.seeds_paper, powder_quick = c.powder_quick, powder_paper = c.powder_paper, plenum = c.plenum_cells, n_couple = c.dem_steps_per_coupling;
  core::read_number_fields(numbers, "fluidization",
                           {{"column_width_mm", &c.column_width, 3 * min_coupled_cell_size * 1e3, 100, 1e-3},
                            {"seeds_quick", &seeds_quick, 4, 1e5, 1, true},
                            {"seeds_paper", &seeds_paper, 4, 1e5, 1, true},
                            {"powder_quick", &powder_quick, 4, 1e6, 1, true},
                            {"powder_paper", &powder_paper, 4, 1e6, 1, true},
                            {"powder_diameter_mm", &c.powder_diameter, 1e-3, 10, 1e-3},
                            {"coarse_grain", &c.coarse_grain, 1, 100, 1},
                            {"settle_time", &c.settle_time, 1e-3, 100, 1},
                            {"hold_time_quick", &c.hold_time_quick, 1e-3, 100, 1},
                            {"hold_time_paper", &c.hold_time_paper, 1e-3, 100, 1},
                            {"average_fraction", &c.average_fraction, 0.01, 1, 1},
                            {"cell_size_mm", &c.cell_size, min_coupled_cell_size * 1e3, 50, 1e-3},
                            {"plenum_cells", &plenum, 1, 20, 1, true},
                            {"dem_steps_per_coupling", &n_couple, 1, 10000, 1, true},
                            {"fixed_bed_fraction", &c.fixed_bed_fraction, 0.1, 0.99, 1},
                            {"gas_density", &c.gas_density, dem::min_gas_density, dem::max_gas_density, 1},
                            {"gas_viscosity", &c.gas_viscosity, dem::min_gas_viscosity, dem::max_gas_viscosity, 1},
                            {"max_overlap_fraction", &c.max_overlap_fraction, 0.01, 0.5, 1}});
  c.seeds_quick = static_cast<int>(seeds_quick);
  c.seeds_paper = static_cast<int>(seeds_paper);
  c.powder_quick = static_cast<int>(powder_quick);
  c.powder_paper = static_cast<int>(powder_paper);
  c.plenum_cells = static_cast<int>(plenum);
  c.dem_steps_per_coupling = static_cast<int>(n_couple);
}

}  // namespace demcal::lab
