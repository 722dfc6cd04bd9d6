#include "demcal/lab/seed_tests.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/dem/clump.hpp"
#include "demcal/dem/system.hpp"
#include "demcal/lab/effects.hpp"
#include "demcal/lab/identity_test.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/trajectory_measures.hpp"

namespace demcal::lab {

using core::InputError;
using dem::Vec3;
using nlohmann::json;

namespace {

constexpr std::size_t seed_material = 0, powder_material = 1;

std::vector<std::string> seed_plate_optional_factors() {
  return effect_parameter_names({"seed", "powder"}, {{"seed", "powder"}});
}

std::vector<std::string> seed_plate_factors() {
  std::vector<std::string> f = material_parameter_names("seed");
  append_unique(f, material_parameter_names("powder"));
  append_unique(f, pair_parameter_names("seed", "powder", false));
  return f;
}

// One seed and a powder plate: only the seed–powder pair acts (there is one seed and no powder
// particle), so the other pairs are set to it only because the table requires every pair.
// soften: whether the quick profile may cap the shear modulus (not for the rebound test: a 1.7 m/s
// impact on a softened seed overlaps beyond the Hertz range, and a rebound run is cheap anyway).
dem::System seed_plate_system(const core::ParameterSet& params, const RunOptions& o, bool soften,
                              dem::SystemOptions options = {}) {
  const bool quick = soften && o.profile == "quick";
  dem::InteractionTable t({material_from(params, "seed", quick), material_from(params, "powder", quick)});
  const dem::PairParams sp = pair_from(params, "seed", "powder", false);
  t.set_pair(seed_material, seed_material, sp);
  t.set_pair(seed_material, powder_material, sp);
  t.set_pair(powder_material, powder_material, sp);
  options.air = air_drag_from(params);
  return dem::System(std::move(t), options);
}

const dem::ClumpTemplate& seed_template() {
  static const dem::ClumpTemplate t = dem::red_clover_seed_template();
  return t;
}

// Lowest point of the seed below its centre of mass along −z when turned by q, m (negative).
double lowest_offset(const Eigen::Quaterniond& q) {
  double z = INFINITY;
  for (const auto& s : seed_template().spheres) z = std::min(z, (q * s.center).z() - s.radius);
  return z;
}

// Centre-of-mass height of the seed lying flat (smallest dimension vertical), m.
double flat_rest_height() { return -lowest_offset(Eigen::Quaterniond::Identity()); }

// A uniformly random orientation: a normalised 4-vector of platform-stable normal deviates.
Eigen::Quaterniond random_orientation(std::uint64_t seed, int k) {
  double c[4];
  for (int a = 0; a < 4; ++a) c[a] = standard_normal(seed * 1000003ULL + static_cast<std::uint64_t>(k) * 4 + a);
  return Eigen::Quaterniond(c[0], c[1], c[2], c[3]).normalized();
}

// A pose on the tilt cap (ReboundConfig::tilt_max): the flat-lying seed (identity: its shortest
// axis vertical) turned by a uniform yaw about that axis, then tilted so that the axis points to
// a direction uniform on the spherical cap of half-angle tilt_max about the vertical.
Eigen::Quaterniond capped_orientation(std::uint64_t seed, int k, double tilt_max) {
  auto uniform = [&](int a) {
    return 0.5 * std::erfc(-standard_normal(seed * 2000003ULL + static_cast<std::uint64_t>(k) * 3 + a) / std::numbers::sqrt2);
  };
  const double cos_t = 1.0 - uniform(0) * (1.0 - std::cos(tilt_max));
  const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
  const double phi = 2 * std::numbers::pi * uniform(1), yaw = 2 * std::numbers::pi * uniform(2);
  const Vec3 axis(sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t);
  return Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis) * Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vec3::UnitZ()));
}

// Hertz contact duration of body 0's smallest sphere landing on a flat plate at `speed` with the body's
// whole mass [s] (the shortest contact the drop can make: t_c ∝ (m*²/(E*²R*v))^(1/5); a bed sphere's
// curvature lowers R* and so lengthens the contact).
double impact_duration(const dem::System& s, double speed) {
  double r = INFINITY;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!s.is_fixed(i)) r = std::min(r, s.radius(i));
  const dem::PairConstants& pc = s.table().pair(seed_material, powder_material);
  const double mass = s.body_count() > 0 ? s.body_mass(0) : s.mass(0);
  return dem::hertz_impact_duration(mass, speed, pc.e_star, r);
}

// Height of the plate's top above the plate plane [m]: the crests of a glued bed, or 0 for the wall.
double plate_surface(const PowderPlate& p) { return p.bed ? p.bed_diameter : 0.0; }

// Options of a seed-on-plate system. With a bed the Verlet skin is a whole radius: the list is then
// rebuilt about every hundred steps of a rolling seed instead of every ten, and each rebuild bins
// the whole bed while each step only touches the spheres near the seed. A seed tip landing on a
// 0.1 mm bed sphere overlaps it by more than a tenth of that sphere's radius (which the wall does
// not have); the glued sphere cannot be thrown, so the instability limit is raised to 0.3.
dem::SystemOptions plate_options(const PowderPlate& p, dem::SystemOptions o = {}) {
  if (p.bed) {
    o.skin_fraction = 1.0;
    o.max_overlap_fraction = std::max(o.max_overlap_fraction, 0.3);
  }
  return o;
}

// Glues a hexagonal monolayer of touching powder spheres of diameter d onto the plane through
// `origin` with unit normal n (centres d/2 above it), rows along eu, covering u ∈ [u0, u1] and
// v ∈ [v0, v1] of the in-plane axes eu, ev. The lattice has a sphere at the origin whatever the
// extents, so widening the bed does not move the bumps under the seed. Returns the new indices;
// `test` names the config in the error for a bed too large.
std::vector<std::size_t> glue_bed_patch(dem::System& s, const std::string& test, const Vec3& origin, const Vec3& eu,
                                        const Vec3& ev, const Vec3& n, double d, double u0, double u1, double v0,
                                        double v1) {
  const double row = d * std::sqrt(3.0) / 2;
  const long k0 = std::lround(std::ceil(v0 / row)), k1 = std::lround(std::floor(v1 / row));
  const long q0 = std::lround(std::floor(u0 / d)) - 1, q1 = std::lround(std::ceil(u1 / d));
  constexpr long max_spheres = 1000000;
  const long count = (k1 - k0 + 1) * (q1 - q0 + 1);
  if (count > max_spheres)
    throw InputError(test + ".bed_diameter", fmt::format("{} m glues about {} spheres on this plate; at most {} are "
                                                       "allowed (raise the diameter or shrink the bed)",
                                                       d, count, max_spheres));
  std::vector<std::size_t> members;
  for (long k = k0; k <= k1; ++k)
    for (long q = q0; q <= q1; ++q) {
      const double u = (static_cast<double>(q) + 0.5 * static_cast<double>(k & 1)) * d, v = static_cast<double>(k) * row;
      if (u < u0 || u > u1) continue;
      dem::SphereSpec b;
      b.position = origin + u * eu + v * ev + 0.5 * d * n;
      b.radius = 0.5 * d;
      b.material = powder_material;
      b.fixed = true;
      members.push_back(s.add_sphere(b));
    }
  return members;
}

json plate_diagnostics(const PowderPlate& p, std::size_t bed_spheres) {
  if (!p.bed) return "wall with the seed-powder interaction";
  return json{{"model", "glued bed of powder spheres (hexagonal monolayer) on the powder wall"},
              {"bed_diameter_m", p.bed_diameter},
              {"bed_spheres", bed_spheres}};
}

constexpr double bed_diameter_min = 0.05e-3, bed_diameter_max = 5e-3;  // m
constexpr double bed_margin_min = 1e-3, bed_margin_max = 0.2;            // m

void validate(const PowderPlate& p, const std::string& test) {
  core::require_in_range(test + ".bed_diameter", p.bed_diameter, bed_diameter_min, bed_diameter_max);
  core::require_in_range(test + ".bed_margin", p.bed_margin, bed_margin_min, bed_margin_max);
}

struct RunClock {
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
};

json run_diagnostics(const dem::System& s, const RunOptions& o, const RunClock& clock, long steps) {
  return json{{"profile", o.profile},
              {"seed", o.seed},
              {"particles", s.size()},
              {"time_step_s", s.time_step()},
              {"rayleigh_fraction", lab_time_step_fraction},
              {"steps", steps},
              {"simulated_time_s", s.time()},
              {"wall_time_s", clock.seconds()}};
}

Eigen::VectorXd to_vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}
Eigen::MatrixX3d to_matrix(const std::vector<Vec3>& v) {
  Eigen::MatrixX3d m(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t k = 0; k < v.size(); ++k) m.row(static_cast<Eigen::Index>(k)) = v[k].transpose();
  return m;
}

}  // namespace

// ---------------------------------------------------------------------------------------------- rebound

ReboundTest::ReboundTest(ReboundConfig c) : config_(c) {
  core::require_in_range("rebound.drop_height", c.drop_height, 1e-3, 2.0);
  core::require_in_range("rebound.orientations_quick", static_cast<long long>(c.orientations_quick), 1, 1000);
  core::require_in_range("rebound.orientations_paper", static_cast<long long>(c.orientations_paper), 1, 1000);
  core::require_in_range("rebound.sample_interval", c.sample_interval, 1e-6, 1e-2);
  core::require_in_range("rebound.impact_steps", c.impact_steps, 5, 1000);
  if (c.tilt_max) core::require_in_range("rebound.tilt_max_deg", *c.tilt_max / degree, 0, 180);
  validate(c.plate, "rebound");
}

std::vector<std::string> ReboundTest::factors() const { return seed_plate_factors(); }
std::vector<std::string> ReboundTest::optional_factors() const { return seed_plate_optional_factors(); }

Responses ReboundTest::evaluate(const core::ParameterSet& params, const std::vector<double>&, const RunOptions& o) const {
  const RunClock clock;
  const bool sphere = config_.body == ReboundBody::sphere;
  const int n = sphere ? 1 : o.profile == "quick" ? config_.orientations_quick : config_.orientations_paper;
  const double sphere_radius = std::cbrt(3 * seed_template().properties.volume / (4 * std::numbers::pi));
  const double surface = plate_surface(config_.plate);
  const double rest_z = surface + (sphere ? sphere_radius : flat_rest_height()), g = 9.81;
  const double fall_time = std::sqrt(2 * config_.drop_height / g);
  std::vector<double> heights;
  json runs = json::array();
  long steps = 0;
  json last;
  for (int k = 0; k < n; ++k) {
    // With the paper's moduli a tip sphere landing at √(2gH) overlaps the plate by about 10 % of its
    // radius (Hertz: δ = (15m*v²/(16E*√R))^(2/5)): physical for this soft seed, so the instability
    // limit is raised for this test rather than the impact softened.
    dem::SystemOptions options = plate_options(config_.plate);
    options.max_overlap_fraction = 0.3;
    dem::System s = seed_plate_system(params, o, false, options);
    s.add_wall(dem::PlaneWall{Vec3::Zero(), Vec3::UnitZ(), powder_material});
    std::size_t bed_spheres = 0;
    if (config_.plate.bed) {
      const double m = config_.plate.bed_margin;
      const auto bed = glue_bed_patch(s, "rebound", Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(),
                                      config_.plate.bed_diameter, -m, m, -m, m);
      s.add_kinematic_group(bed);
      bed_spheres = bed.size();
    }
    dem::ClumpSpec c;
    c.orientation = config_.tilt_max ? capped_orientation(o.seed, k, *config_.tilt_max) : random_orientation(o.seed, k);
    c.material = seed_material;
    std::size_t body_index = 0;
    if (sphere) {
      body_index = s.add_sphere(dem::SphereSpec{Vec3(0, 0, surface + config_.drop_height + sphere_radius), Vec3::Zero(),
                                                Vec3::Zero(), sphere_radius, seed_material});
    } else {
      c.position = Vec3(0, 0, surface + config_.drop_height - lowest_offset(c.orientation));
      s.add_clump(seed_template(), c);
    }
    auto height = [&] { return sphere ? s.position(body_index).z() : s.body_position(0).z(); };
    auto velocity = [&] { return sphere ? s.velocity(body_index) : s.body_velocity(0); };
    // Largest distance of a member surface from the seed's centre of mass [m].
    auto bounding_radius = [] {
      double r = 0;
      for (const auto& m : seed_template().spheres) r = std::max(r, m.center.norm() + m.radius);
      return r;
    };
    s.set_time_step_fraction(lab_time_step_fraction);
    // The Rayleigh step does not know the impact speed: a landing at √(2gH) lasts only ~10 such
    // steps. The damped Hertz force starts with an infinite slope, so where in a step the contact
    // begins is a first-order error in e (1 % at 50 steps per contact, 0.05 % at 200: README).
    // Near the plate the step is cut so that the Hertz contact at that speed spans impact_steps
    // steps; free flight keeps the Rayleigh step.
    const double free_dt = s.time_step();
    const double impact_dt = std::min(free_dt, impact_duration(s, std::sqrt(2 * g * config_.drop_height)) / config_.impact_steps);
    const double time_limit = fall_time + 0.5;  // a run ends by then at the latest
    // Bounded as if every orientation's whole run took the fine step.
    require_affordable("rebound", time_limit * static_cast<double>(n), impact_dt, static_cast<double>(s.size()), o);
    const double reach = sphere ? sphere_radius : bounding_radius();
    std::vector<double> t{0}, z{height()};
    bool touched = false;
    double z_low = INFINITY, z_high = -INFINITY;  // sampled extremes since the first touch
    std::string stop = "time limit";
    // A tumbling seed can touch with several of its spheres before it leaves the plate, so the run
    // goes on until it is clearly coming down from its highest point (or lies still), and the
    // rebound is the highest sampled centre of mass after the first impact.
    while (s.time() < time_limit) {
      // Fine steps while the body is within two sample intervals' travel of the plate. Contact is
      // checked at every step, not only at the samples: an impact is far shorter than a sample
      // interval, and a touch missed between samples would make the run wait for a later bounce.
      const bool near =
          height() - surface - reach < 2 * velocity().norm() * config_.sample_interval + 1e-3 || s.contact_count() > 0;
      const double dt = near ? impact_dt : free_dt;
      if (s.time_step() != dt) s.set_time_step(dt);
      const long n_steps = std::max(1L, std::lround(config_.sample_interval / dt));
      for (long step = 0; step < n_steps; ++step) {
        s.step();
        touched = touched || s.contact_count() > 0;
      }
      steps += n_steps;
      t.push_back(s.time());
      z.push_back(height());
      if (!touched) continue;
      z_low = std::min(z_low, z.back());
      z_high = std::max(z_high, z.back());
      if (s.contact_count() == 0 && velocity().z() < 0 && z_high > z_low + 0.1e-3 &&
          z.back() < z_high - 0.5e-3) {
        stop = "past the apex";
        break;
      }
      if (velocity().norm() < 1e-3 && s.contact_count() > 0 && s.time() > fall_time + 0.05) {
        stop = "at rest on the plate";
        break;
      }
    }
    const Rebound r = measure_rebound(to_vector(t), to_vector(z), rest_z);
    heights.push_back(r.height);
    const Eigen::Quaterniond& q = c.orientation;
    runs.push_back({{"orientation_wxyz", sphere ? json(nullptr) : json{q.w(), q.x(), q.y(), q.z()}},
                    {"rebound_height_m", r.height},
                    {"bounced", r.bounced},
                    {"apex_time_s", r.apex_time},
                    {"stopped", stop}});
    last = run_diagnostics(s, o, clock, steps);
    last["plate"] = plate_diagnostics(config_.plate, bed_spheres);
  }
  double mean = 0;
  for (double h : heights) mean += h / n;
  double ss = 0;
  for (double h : heights) ss += (h - mean) * (h - mean);
  Responses out;
  out.values.push_back({"rebound_height", mean, "m"});
  out.diagnostics = last;
  out.diagnostics["simulated_time_s"] = nullptr;  // per run, see runs
  out.diagnostics["drop_height_m"] = config_.drop_height;
  out.diagnostics["rest_height_m"] = rest_z;
  out.diagnostics["orientations"] = n;
  out.diagnostics["tilt_max_deg"] = config_.tilt_max ? json(*config_.tilt_max / degree) : json("uniform");
  out.diagnostics["sd_m"] = n > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
  out.diagnostics["runs"] = runs;
  out.diagnostics["body"] = sphere ? "sphere of the seed's volume" : "seed clump";
  return out;
}

// ---------------------------------------------------------------------------------------------- incline

InclineTest::InclineTest(InclineConfig c) : config_(c) {
  core::require_in_range("incline.start_angle_quick", c.start_angle_quick, 0, 80 * degree);
  core::require_in_range("incline.start_angle_paper", c.start_angle_paper, 0, 80 * degree);
  core::require_in_range("incline.tilt_rate_quick", c.tilt_rate_quick, 0.01 * degree, 90 * degree);
  core::require_in_range("incline.tilt_rate_paper", c.tilt_rate_paper, 0.01 * degree, 90 * degree);
  core::require_in_range("incline.max_angle", c.max_angle, 1 * degree, 89 * degree);
  core::require_in_range("incline.threshold", c.threshold, 1e-6, 1e-2);
  core::require_in_range("incline.settle_time", c.settle_time, 0, 10);
  core::require_in_range("incline.sample_interval", c.sample_interval, 1e-5, 0.1);
  validate(c.plate, "incline");
}

std::vector<std::string> InclineTest::factors() const { return seed_plate_factors(); }
std::vector<std::string> InclineTest::optional_factors() const { return seed_plate_optional_factors(); }

Responses InclineTest::evaluate(const core::ParameterSet& params, const std::vector<double>&, const RunOptions& o) const {
  const RunClock clock;
  const bool quick = o.profile == "quick";
  const double start = quick ? config_.start_angle_quick : config_.start_angle_paper;
  const double rate = quick ? config_.tilt_rate_quick : config_.tilt_rate_paper;
  const Vec3 axis = -Vec3::UnitY();  // the plate turns about −y: its normal leans towards −x
  dem::System s = seed_plate_system(params, o, true, plate_options(config_.plate));
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(start, axis));
  s.add_wall(dem::PlaneWall{Vec3::Zero(), tilt * Vec3::UnitZ(), powder_material});
  std::vector<std::size_t> bed;
  if (config_.plate.bed) {
    const double m = config_.plate.bed_margin;
    bed = glue_bed_patch(s, "incline", Vec3::Zero(), tilt * Vec3::UnitX(), tilt * Vec3::UnitY(), tilt * Vec3::UnitZ(),
                         config_.plate.bed_diameter, -m, m, -m, m);
    s.add_kinematic_group(bed);  // group 0
  }
  dem::ClumpSpec c;
  c.material = seed_material;
  c.orientation = tilt;  // lying flat, long axis down the slope
  c.position = s.wall(0).normal * (plate_surface(config_.plate) + flat_rest_height() + 1e-6);
  s.add_clump(seed_template(), c);
  s.set_time_step_fraction(lab_time_step_fraction);
  require_affordable("incline", config_.settle_time + (config_.max_angle - start) / rate, s.time_step(), static_cast<double>(s.size()), o);
  long steps = std::lround(config_.settle_time / s.time_step());
  s.run(steps);
  const Vec3 settled = s.body_position(0);
  s.set_wall_motion(0, Vec3::Zero(), rate * axis, Vec3::Zero());
  if (config_.plate.bed) s.set_group_motion(0, Vec3::Zero(), rate * axis, Vec3::Zero());
  const double t0 = s.time();
  const long every = std::max(1L, std::lround(config_.sample_interval / s.time_step()));
  std::vector<double> t{t0}, angle{start};
  std::vector<Vec3> pos{settled};
  const Eigen::Vector3d first_in_plate = Eigen::AngleAxisd(-start, axis) * settled;
  std::string stop = "maximum angle reached";
  while (angle.back() < config_.max_angle) {
    s.run(every);
    steps += every;
    t.push_back(s.time());
    angle.push_back(start + rate * (s.time() - t0));
    pos.push_back(s.body_position(0));
    const Eigen::Vector3d in_plate = Eigen::AngleAxisd(-angle.back(), axis) * pos.back();
    if ((in_plate - first_in_plate).norm() > config_.threshold) {
      stop = "slid";
      break;
    }
  }
  const Eigen::VectorXd av = to_vector(angle);
  const SlidingOnset onset = measure_sliding_onset(to_vector(t), av, to_plate_frame(to_matrix(pos), av, Vec3::Zero(), axis),
                                                   config_.threshold);
  // Moving during the settle means the onset lies below the start angle: say so, do not hide it.
  const double settle_drift = (Eigen::AngleAxisd(-start, axis) * (settled - c.position)).head<2>().norm();
  Responses out;
  out.values.push_back({"sliding_angle", onset.angle, "rad"});
  out.diagnostics = run_diagnostics(s, o, clock, steps);
  out.diagnostics["sliding_angle_deg"] = onset.angle / degree;
  out.diagnostics["slid"] = onset.slid;
  out.diagnostics["stopped"] = stop;
  out.diagnostics["start_angle_deg"] = start / degree;
  out.diagnostics["tilt_rate_deg_per_s"] = rate / degree;
  out.diagnostics["threshold_m"] = config_.threshold;
  out.diagnostics["settle_drift_m"] = settle_drift;
  if (settle_drift > config_.threshold)
    out.diagnostics["warning"] = "the seed moved on the still plate at the start angle: the onset lies below it";
  out.diagnostics["plate"] = plate_diagnostics(config_.plate, bed.size());
  return out;
}

// ---------------------------------------------------------------------------------------------- rolling

RollingTest::RollingTest(RollingConfig c) : config_(c) {
  core::require_in_range("rolling.incline_angle", c.incline_angle, 5 * degree, 85 * degree);
  core::require_in_range("rolling.release_height", c.release_height, 2e-3, 1.0);
  core::require_in_range("rolling.time_limit", c.time_limit, 0.01, 100);
  core::require_in_range("rolling.rest_speed", c.rest_speed, 1e-6, 1.0);
  core::require_in_range("rolling.rest_hold", c.rest_hold, 0, 10);
  core::require_in_range("rolling.sample_interval", c.sample_interval, 1e-5, 0.1);
  core::require_in_range("rolling.releases_quick", static_cast<long long>(c.releases_quick), 1, 1000);
  core::require_in_range("rolling.releases_paper", static_cast<long long>(c.releases_paper), 1, 1000);
  core::require_in_range("rolling.yaw_spread", c.yaw_spread, 0, 45 * degree);
  core::require_in_range("rolling.bed_length", c.bed_length, 1e-3, 1.0);
  core::require_in_range("rolling.bed_half_width", c.bed_half_width, 1e-3, 0.5);
  validate(c.plate, "rolling");
}

std::vector<std::string> RollingTest::factors() const { return seed_plate_factors(); }
std::vector<std::string> RollingTest::optional_factors() const { return seed_plate_optional_factors(); }

Responses RollingTest::evaluate(const core::ParameterSet& params, const std::vector<double>&, const RunOptions& o) const {
  const RunClock clock;
  const double alpha = config_.incline_angle;
  const int n = o.profile == "quick" ? config_.releases_quick : config_.releases_paper;
  // The incline z = −x·tan α (x < 0) meets the horizontal plate z = 0 (x > 0) at the foot x = 0.
  const Vec3 incline_normal(std::sin(alpha), 0, std::cos(alpha));
  const Eigen::Quaterniond across(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ()));
  const double rest = -lowest_offset(across);
  const double x0 = (config_.release_height - rest * std::cos(alpha)) / std::tan(alpha);
  if (x0 <= 0)
    throw InputError("rolling.release_height", fmt::format("{} m leaves no slope to roll down; must exceed {} m",
                                                           config_.release_height, rest * std::cos(alpha)));
  std::vector<double> distances;
  json runs = json::array();
  long steps = 0;
  json last;
  const double slope_length = x0 / std::cos(alpha);
  for (int k = 0; k < n; ++k) {
    // Lying flat with its long axis across the slope, so that it can roll about it as the lab seed
    // does, turned about the plate normal by a seeded yaw: where the seed lands at the foot decides
    // how far it goes, so the test averages over releases as a lab repeats its throws.
    const double yaw = k == 0 ? 0.0 : config_.yaw_spread * std::clamp(standard_normal(o.seed * 7919ULL + k) / 2, -1.0, 1.0);
    // The bed covers the slope from bed_margin above the release to the foot and bed_length of the
    // plate, bed_half_width each side, widened by the drift of a seed rolling straight about its
    // yawed long axis (on either side: the bounces at the foot can send it across).
    const double v1 = (slope_length + config_.bed_length) * std::tan(std::abs(yaw)) + config_.bed_half_width, v0 = -v1;
    dem::System s = seed_plate_system(params, o, true, plate_options(config_.plate));
    s.add_wall(dem::PlaneWall{Vec3::Zero(), incline_normal, powder_material});
    s.add_wall(dem::PlaneWall{Vec3::Zero(), Vec3::UnitZ(), powder_material});
    std::size_t bed_spheres = 0;
    if (config_.plate.bed) {
      const double d = config_.plate.bed_diameter;
      const Vec3 down_slope(std::cos(alpha), 0, -std::sin(alpha));
      auto slope = glue_bed_patch(s, "rolling", Vec3::Zero(), down_slope, Vec3::UnitY(), incline_normal, d,
                                  -slope_length - config_.plate.bed_margin, 0, v0, v1);
      const auto plate =
          glue_bed_patch(s, "rolling", Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), d, 0.5 * d, config_.bed_length,
                         v0, v1);
      slope.insert(slope.end(), plate.begin(), plate.end());
      s.add_kinematic_group(slope);
      bed_spheres = slope.size();
    }
    const double surface = plate_surface(config_.plate);
    dem::ClumpSpec c;
    c.material = seed_material;
    c.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(alpha, Vec3::UnitY())) *
                    Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vec3::UnitZ())) * across;
    c.position = Vec3(-x0, 0, x0 * std::tan(alpha)) +
                 incline_normal * (surface - lowest_offset(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vec3::UnitZ())) * across) + 1e-6);
    s.add_clump(seed_template(), c);
    s.set_time_step_fraction(lab_time_step_fraction);
    require_affordable("rolling", config_.time_limit * static_cast<double>(n), s.time_step(), static_cast<double>(s.size()), o);
    const long every = std::max(1L, std::lround(config_.sample_interval / s.time_step()));
    std::vector<double> t{0};
    std::vector<Vec3> pos{s.body_position(0)};
    std::string stop = "time limit";
    double slow_since = -1;
    while (s.time() < config_.time_limit) {
      s.run(every);
      steps += every;
      t.push_back(s.time());
      pos.push_back(s.body_position(0));
      // At rest as measure_rolling_distance decides it afterwards: the speed between two samples
      // below rest_speed for rest_hold, counted from the start of the first slow interval. (The
      // body's velocity at the samples, used before, stopped a seed rocking on a glued bed that the
      // measure then reported as not at rest: "stopped": "at rest" beside "came_to_rest": false.)
      const std::size_t k = pos.size() - 1;
      const bool on_plate = pos[k].x() > 0;
      if (on_plate && (pos[k] - pos[k - 1]).norm() / (t[k] - t[k - 1]) < config_.rest_speed) {
        if (slow_since < 0) slow_since = t[k - 1];
        if (t[k] - slow_since >= config_.rest_hold) {
          stop = "at rest";
          break;
        }
      } else {
        slow_since = -1;
      }
    }
    const Eigen::Vector2d foot(0, c.position.y());
    const RollingDistance d =
        measure_rolling_distance(to_vector(t), to_matrix(pos), foot, config_.rest_speed, config_.rest_hold);
    // Distance from the foot of the incline: a seed that stops on the slope has travelled 0 on the plate.
    distances.push_back(d.rest_xy.x() > 0 ? d.distance : 0.0);
    runs.push_back({{"yaw_deg", yaw / degree}, {"rolling_distance_m", distances.back()}, {"came_to_rest", d.came_to_rest},
                    {"stopped", stop}, {"rest_xy_m", {d.rest_xy.x(), d.rest_xy.y()}}});
    if (config_.plate.bed && (d.rest_xy.x() > config_.bed_length || d.rest_xy.y() < v0 || d.rest_xy.y() > v1))
      runs.back()["warning"] = "the seed left the glued bed: raise rolling.bed_length or rolling.bed_half_width";
    last = run_diagnostics(s, o, clock, steps);
    last["plate"] = plate_diagnostics(config_.plate, bed_spheres);
  }
  double mean = 0, ss = 0;
  for (double d : distances) mean += d / n;
  for (double d : distances) ss += (d - mean) * (d - mean);
  Responses out;
  out.values.push_back({"rolling_distance", mean, "m"});
  out.diagnostics = last;
  out.diagnostics["simulated_time_s"] = nullptr;  // per release, see runs
  out.diagnostics["releases"] = n;
  out.diagnostics["sd_m"] = n > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
  out.diagnostics["runs"] = runs;
  out.diagnostics["incline_angle_deg"] = alpha / degree;
  out.diagnostics["release_height_m"] = config_.release_height;
  return out;
}

// ---------------------------------------------------------------------------------------------- JSON

namespace {
// Takes the plate keys ("plate": "wall" | "bed", "bed_diameter", "bed_margin" [m]) out of a test's
// object and returns the rest.
json take_plate_keys(const json& j, const std::string& test, PowderPlate& p) {
  if (!j.is_object()) return j;
  json rest = j, plate_numbers = json::object();
  if (j.contains("plate")) {
    const json& m = j["plate"];
    if (m == "wall") p.bed = false;
    else if (m == "bed") p.bed = true;
    else throw InputError(test + ".plate", "must be \"wall\" or \"bed\"");
    rest.erase("plate");
  }
  for (const char* key : {"bed_diameter", "bed_margin"})
    if (j.contains(key)) {
      plate_numbers[key] = j[key];
      rest.erase(key);
    }
  core::read_number_fields(plate_numbers, test, {{"bed_diameter", &p.bed_diameter, bed_diameter_min, bed_diameter_max, 1},
                                                 {"bed_margin", &p.bed_margin, bed_margin_min, bed_margin_max, 1}});
  return rest;
}
}  // namespace

void from_json(const json& j, ReboundConfig& c) {
  double quick = c.orientations_quick, paper = c.orientations_paper;
  double tilt_max = std::numeric_limits<double>::quiet_NaN();  // stays NaN unless the key is given
  json numbers = take_plate_keys(j, "rebound", c.plate);
  if (j.is_object() && j.contains("body")) {
    const json& b = j["body"];
    if (b == "seed") c.body = ReboundBody::seed;
    else if (b == "sphere") c.body = ReboundBody::sphere;
    else throw InputError("rebound.body", "must be \"seed\" or \"sphere\"");
    numbers.erase("body");
  }
  core::read_number_fields(numbers, "rebound", {{"drop_height", &c.drop_height, 1e-3, 2.0, 1},
                             {"orientations_quick", &quick, 1, 1000, 1, true},
                             {"orientations_paper", &paper, 1, 1000, 1, true},
                             {"sample_interval", &c.sample_interval, 1e-6, 1e-2, 1},
                             {"impact_steps", &c.impact_steps, 5, 1000, 1},
                             {"tilt_max_deg", &tilt_max, 0, 180, degree}});
  c.orientations_quick = static_cast<int>(quick);
  c.orientations_paper = static_cast<int>(paper);
  if (!std::isnan(tilt_max)) c.tilt_max = tilt_max;
}

void from_json(const json& j, InclineConfig& c) {
  core::read_number_fields(take_plate_keys(j, "incline", c.plate), "incline", {{"start_angle_quick_deg", &c.start_angle_quick, 0, 80, degree},
                             {"start_angle_paper_deg", &c.start_angle_paper, 0, 80, degree},
                             {"tilt_rate_quick_deg_per_s", &c.tilt_rate_quick, 0.01, 90, degree},
                             {"tilt_rate_paper_deg_per_s", &c.tilt_rate_paper, 0.01, 90, degree},
                             {"max_angle_deg", &c.max_angle, 1, 89, degree},
                             {"threshold", &c.threshold, 1e-6, 1e-2, 1},
                             {"settle_time", &c.settle_time, 0, 10, 1},
                             {"sample_interval", &c.sample_interval, 1e-5, 0.1, 1}});
}

void from_json(const json& j, RollingConfig& c) {
  double quick = c.releases_quick, paper = c.releases_paper;
  core::read_number_fields(take_plate_keys(j, "rolling", c.plate), "rolling", {{"releases_quick", &quick, 1, 1000, 1, true},
                             {"bed_length", &c.bed_length, 1e-3, 1.0, 1},
                             {"bed_half_width", &c.bed_half_width, 1e-3, 0.5, 1},
                             {"releases_paper", &paper, 1, 1000, 1, true},
                             {"yaw_spread_deg", &c.yaw_spread, 0, 45, degree},
                             {"incline_angle_deg", &c.incline_angle, 5, 85, degree},
                             {"release_height", &c.release_height, 2e-3, 1.0, 1},
                             {"time_limit", &c.time_limit, 0.01, 100, 1},
                             {"rest_speed", &c.rest_speed, 1e-6, 1.0, 1},
                             {"rest_hold", &c.rest_hold, 0, 10, 1},
                             {"sample_interval", &c.sample_interval, 1e-5, 0.1, 1}});
  c.releases_quick = static_cast<int>(quick);
  c.releases_paper = static_cast<int>(paper);
}

}  // namespace demcal::lab
