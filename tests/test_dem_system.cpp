// System-level physics: conservation laws, sliding onset, rolling resistance, threads,
// validation and instability reports.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <random>
#include <tuple>

#include "demcal/core/error.hpp"
#include "demcal/dem/system.hpp"

using namespace demcal::dem;
using demcal::core::InputError;

namespace {
const Material glass{"glass", 1e8, 0.3, 2500};
constexpr double R = 1e-3;

System make_system(const PairParams& p, Vec3 gravity = Vec3(0, 0, -9.81), const Material& m = glass) {
  InteractionTable t({m});
  t.set_pair(0, 0, p);
  SystemOptions o;
  o.gravity = gravity;
  return System(std::move(t), o);
}

void add_box(System& s, double half) {
  for (int a = 0; a < 3; ++a)
    for (int sgn : {-1, 1}) {
      Vec3 n = Vec3::Zero();
      n[a] = -sgn;
      Vec3 p = Vec3::Zero();
      p[a] = sgn * half;
      s.add_wall(PlaneWall{p, n, 0});
    }
}

// A loose gas of spheres on a non-overlapping jittered lattice with random velocities.
void add_gas(System& s, int per_side, double spacing, double speed, unsigned seed, double r = R) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double off = -0.5 * (per_side - 1) * spacing;
  for (int i = 0; i < per_side; ++i)
    for (int j = 0; j < per_side; ++j)
      for (int k = 0; k < per_side; ++k) {
        SphereSpec sp;
        sp.position = Vec3(off + i * spacing, off + j * spacing, off + k * spacing) +
                      0.05 * spacing * Vec3(u(rng), u(rng), u(rng));
        sp.velocity = speed * Vec3(u(rng), u(rng), u(rng));
        sp.radius = r * (1.0 + 0.1 * u(rng));
        s.add_sphere(sp);
      }
}

// The message of the InstabilityError that `steps` more steps of s must throw (a failed check if none).
std::string instability_message(System& s, long steps) {
  try {
    s.run(steps);
  } catch (const InstabilityError& e) {
    return e.what();
  }
  FAIL("expected an instability");
  return "";
}

double total_energy(const System& s) {
  return s.kinetic_energy() + s.rotational_energy() + s.gravitational_energy() + s.elastic_energy();
}
}  // namespace

TEST_CASE("elastic frictionless system in a box conserves energy") {
  PairParams p;
  p.restitution = 1.0;
  p.static_friction = 0.0;
  System s = make_system(p);
  add_box(s, 5 * R);
  add_gas(s, 3, 3 * R, 0.5, 7);
  s.check_no_overlaps();
  s.set_time_step(0.05 * s.rayleigh_time());
  const double e0 = total_energy(s);
  double worst = 0;
  for (int k = 0; k < 40; ++k) {
    s.run(500);
    worst = std::max(worst, std::abs(total_energy(s) - e0) / e0);
  }
  MESSAGE(fmt::format("energy: max relative drift {:.3g} over {:.3g} s", worst, s.time()));
  CHECK(worst < 2e-3);
}

TEST_CASE("collisions conserve linear and angular momentum (friction, JKR, type C rolling)") {
  PairParams p;
  p.restitution = 0.4;
  p.static_friction = 0.5;
  p.rolling_friction = 0.2;
  p.rolling = RollingModel::epsd;
  p.normal = NormalModel::jkr;
  p.surface_energy = 0.5;
  System s = make_system(p, Vec3::Zero());
  add_gas(s, 3, 2.3 * R, 0.5, 11);
  for (std::size_t i = 0; i < s.size(); ++i) s.set_angular_velocity(i, Vec3(100.0 * i, -50.0, 30.0));
  s.set_time_step(0.1 * s.rayleigh_time());
  const Vec3 p0 = s.momentum(), l0 = s.angular_momentum();
  const double pscale = s.mass(0) * 0.5 * s.size();
  s.run(20000);
  CHECK(s.neighbour_rebuilds() > 1);
  const double dp = (s.momentum() - p0).norm() / pscale;
  const double dl = (s.angular_momentum() - l0).norm() / l0.norm();
  MESSAGE(fmt::format("momentum: |Δp|/p = {:.3g}, |ΔL|/L = {:.3g}, contacts at end {}", dp, dl, s.contact_count()));
  CHECK(dp < 1e-12);
  CHECK(dl < 1e-10);
}

TEST_CASE("a body that cannot roll starts sliding at tan(theta) = mu_s (within 0.5 deg)") {
  const double mu = 0.5, theta_c = std::atan(mu);
  auto slide = [&](double theta) {
    PairParams p;
    p.restitution = 0.3;
    p.static_friction = mu;
    System s = make_system(p, 9.81 * Vec3(std::sin(theta), 0, -std::cos(theta)));
    s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 0});
    SphereSpec sp;
    sp.radius = R;
    sp.rotation_locked = true;
    const double m = glass.density * 4.0 / 3.0 * M_PI * R * R * R;
    const double estar = effective_youngs_modulus(glass, glass);
    sp.position = Vec3(0, 0, R - std::pow(m * 9.81 * std::cos(theta) / (4.0 / 3.0 * estar * std::sqrt(R)), 2.0 / 3.0));
    s.add_sphere(sp);
    s.set_time_step(0.2 * s.rayleigh_time());
    s.run(static_cast<long>(0.1 / s.time_step()));
    return std::pair{s.position(0).x(), s.velocity(0).x()};
  };
  const double half_deg = 0.5 * M_PI / 180;
  const auto [x_below, v_below] = slide(theta_c - half_deg);
  const auto [x_above, v_above] = slide(theta_c + half_deg);
  const double a_expected = 9.81 * (std::sin(theta_c + half_deg) - mu * std::cos(theta_c + half_deg));
  MESSAGE(fmt::format("incline: at θc−0.5° x = {:.3g} m v = {:.3g} m/s; at θc+0.5° v = {:.4g} m/s "
                      "(expected {:.4g} m/s after 0.1 s)", x_below, v_below, v_above, a_expected * 0.1));
  CHECK(std::abs(x_below) < 1e-3 * R);
  CHECK(std::abs(v_below) < 1e-6);
  CHECK(v_above == doctest::Approx(a_expected * 0.1).epsilon(0.05));
}

TEST_CASE("type A rolling friction stops a rolling sphere at the energy-balance distance (within 5 %)") {
  for (double mu_r : {0.05, 0.2}) {
    PairParams p;
    p.restitution = 0.5;
    p.static_friction = 0.5;
    p.rolling_friction = mu_r;
    p.rolling = RollingModel::constant_torque;
    System s = make_system(p);
    s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 0});
    const double m = glass.density * 4.0 / 3.0 * M_PI * R * R * R;
    const double estar = effective_youngs_modulus(glass, glass);
    const double v0 = 0.1;
    SphereSpec sp;
    sp.radius = R;
    sp.position = Vec3(0, 0, R - std::pow(m * 9.81 / (4.0 / 3.0 * estar * std::sqrt(R)), 2.0 / 3.0));
    sp.velocity = Vec3(v0, 0, 0);
    sp.angular_velocity = Vec3(0, v0 / R, 0);
    s.add_sphere(sp);
    s.set_time_step(0.2 * s.rayleigh_time());
    const double t_stop = v0 / (5.0 / 7.0 * mu_r * 9.81);
    s.run(static_cast<long>(1.5 * t_stop / s.time_step()));
    // ½mv² + ½Iω² = 0.7·m·v0² is dissipated by the torque μr·m·g·R over the angle s/R.
    const double expected = 0.7 * v0 * v0 / (mu_r * 9.81);
    MESSAGE(fmt::format("rolling μr={}: stop distance {:.5g} m vs energy balance {:.5g} m ({:+.2f}%), "
                        "final v {:.2g} m/s", mu_r, s.position(0).x(), expected,
                        100 * (s.position(0).x() / expected - 1), s.velocity(0).norm()));
    CHECK(s.position(0).x() == doctest::Approx(expected).epsilon(0.05));
    CHECK(s.velocity(0).norm() < 1e-4 * v0);
  }
}

namespace {
// A sphere that cannot slip (μs 1) at rest on a plate under gravity tilted by θ (an incline), after
// t_end [s] of type A rolling friction μr: how far it moved down the slope [m].
double roll_down_slope(double theta_deg, double mu_r, RollingModel model, double t_end) {
  const double th = theta_deg * M_PI / 180;
  PairParams p;
  p.restitution = 0.5;
  p.static_friction = 1.0;
  p.rolling_friction = mu_r;
  p.rolling = model;
  System s = make_system(p, Vec3(9.81 * std::sin(th), 0, -9.81 * std::cos(th)));
  s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 0});
  const double m = glass.density * 4.0 / 3.0 * M_PI * R * R * R;
  const double estar = effective_youngs_modulus(glass, glass);
  SphereSpec sp;
  sp.radius = R;
  sp.position = Vec3(0, 0, R - std::pow(m * 9.81 * std::cos(th) / (4.0 / 3.0 * estar * std::sqrt(R)), 2.0 / 3.0));
  s.add_sphere(sp);
  s.set_time_step(0.2 * s.rayleigh_time());
  s.run(static_cast<long>(t_end / s.time_step()));
  return s.position(0).x();
}
}  // namespace

TEST_CASE("type A rolling friction holds a sphere on a slope below atan(mu_r) and lets it roll above at the analytic rate") {
  // The sphere rolls when the slope's torque m·g·sinθ·R beats the rolling moment μr·m·g·cosθ·R, i.e.
  // tanθ > μr; then a = g(sinθ − μr cosθ)/(1 + I/mR²) = g(sinθ − μr cosθ)/1.4. Below that it must
  // stay put; the explicit form (the torque from the spin at the step's start) does not: its spin
  // flips each step and it creeps, at a speed that grows with the time step.
  const double mu_r = 0.2, t_end = 0.2;
  for (const double theta_deg : {8.0, 20.0}) {
    const double x = roll_down_slope(theta_deg, mu_r, RollingModel::constant_torque, t_end);
    const double th = theta_deg * M_PI / 180;
    const double expected = std::max(0.0, 0.5 * 9.81 * (std::sin(th) - mu_r * std::cos(th)) / 1.4 * t_end * t_end);
    MESSAGE(fmt::format("slope {} deg (atan mu_r = {:.2f} deg): moved {:.4g} m in {} s, analytic {:.4g} m", theta_deg,
                        std::atan(mu_r) * 180 / M_PI, x, t_end, expected));
    if (expected == 0.0)
      CHECK(std::abs(x) < 1e-3 * R);  // the tangential spring's give, no roll
    else
      CHECK(x == doctest::Approx(expected).epsilon(0.03));
  }
  const double creep = roll_down_slope(8.0, mu_r, RollingModel::constant_torque_explicit, t_end);
  MESSAGE(fmt::format("explicit type A on the 8 deg slope: moved {:.4g} m in {} s", creep, t_end));
  CHECK(creep > 1e-3 * R);
}

TEST_CASE("1 and 2 threads give the same run (periodic, floor; JKR and type C, and the plain Hertz-Mindlin kernel)") {
  // The general law, and plain Hertz–Mindlin, which runs the separate pair kernel. The third run
  // changes its team every 50 steps, as the team sizer does when another process takes a core.
  for (const bool plain : {false, true}) {
    auto run = [plain](auto threads_at) {
      PairParams p;
      p.restitution = 0.3;
      p.static_friction = 0.6;
      if (!plain) {
        p.rolling_friction = 0.3;
        p.rolling = RollingModel::epsd;
        p.normal = NormalModel::jkr;
        p.surface_energy = 0.3;
      }
      System s = make_system(p);
      // Without cohesion nothing holds the gas together: a hotter gas keeps it colliding.
      add_gas(s, 8, 2.4 * R, plain ? 0.5 : 0.05, 3);
      s.add_wall(PlaneWall{Vec3(0, 0, -12 * R), Vec3::UnitZ(), 0});
      s.set_periodic(0, -9.6 * R, 9.6 * R);
      s.set_periodic(1, -9.6 * R, 9.6 * R);
      s.set_time_step(0.2 * s.rayleigh_time());
      std::size_t contacts = 0;  // summed over samples every 50 steps: how much the run collided
      for (int k = 0; k < 120; ++k) {
        s.set_threads(threads_at(k));
        s.run(50);
        contacts += s.contact_count();
      }
      return std::pair{std::move(s), contacts};
    };
    const auto [a, sampled] = run([](int) { return 1; });
    const System b = run([](int) { return 2; }).first;
    const System c = run([](int k) { return k % 2 ? 1 : 2; }).first;
    double dx = 0, dv = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      dx = std::max({dx, (a.position(i) - b.position(i)).norm(), (a.position(i) - c.position(i)).norm()});
      dv = std::max({dv, (a.velocity(i) - b.velocity(i)).norm(), (a.velocity(i) - c.velocity(i)).norm()});
    }
    MESSAGE(fmt::format("threads ({}): {} particles, {} contacts at the end, {} over 120 samples; max |Δx| = {:.3g} m, "
                        "max |Δv| = {:.3g} m/s", plain ? "plain Hertz-Mindlin" : "JKR, type C", a.size(), a.contact_count(),
                        sampled, dx, dv));
    CHECK(sampled > 1000);
    CHECK(a.contact_count() == b.contact_count());
    CHECK(a.contact_count() == c.contact_count());
    CHECK(dx == 0.0);
    CHECK(dv == 0.0);
  }
}

TEST_CASE("a non-finite state stops the run at its first step, naming the particle") {
  // Two spheres at the same point have no contact normal (0/0): their forces, and then their
  // velocities, are NaN. A gas of 343 around them puts the system above the parallel threshold, so
  // every path that probes for it is run: the closing kick fused into the force passes (the plain
  // kernel and the general law; serial, and per chunk on 2 threads) and the per-particle kick that
  // an external force selects. Each must stop the run: the largest overlap alone does not see a NaN.
  PairParams plain;
  PairParams jkr;
  jkr.normal = NormalModel::jkr;
  jkr.surface_energy = 0.3;
  jkr.rolling = RollingModel::constant_torque;
  jkr.rolling_friction = 0.1;
  for (const auto& [name, p, external] : {std::tuple{"plain kernel, fused kick", plain, false},
                                           std::tuple{"general law, fused kick", jkr, false},
                                           std::tuple{"per-particle kick", plain, true}})
    for (const int threads : {1, 2}) {
      CAPTURE(name);
      CAPTURE(threads);
      System s = make_system(p);
      s.set_threads(threads);
      add_gas(s, 7, 3 * R, 0.1, 5);
      const Vec3 spot(0.0, 0.0, 12 * R);  // outside the gas
      const std::size_t a = s.add_sphere(SphereSpec{spot, Vec3::Zero(), Vec3::Zero(), R, 0});
      s.add_sphere(SphereSpec{spot, Vec3::Zero(), Vec3::Zero(), R, 0});
      if (external) s.set_external_force(0, Vec3(0, 0, 1e-9));
      s.set_time_step(0.2 * s.rayleigh_time());
      const std::string m = instability_message(s, 1);
      CHECK(m.find("non-finite") != std::string::npos);
      CHECK(m.find(fmt::format("particle {} ", a)) != std::string::npos);
      CHECK(m.find("t = ") != std::string::npos);
    }
}

TEST_CASE("bad input and instabilities are clear errors") {
  PairParams p;
  System s = make_system(p);
  CHECK_THROWS_AS(s.add_sphere(SphereSpec{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), -1.0, 0}), InputError);
  CHECK_THROWS_AS(s.add_sphere(SphereSpec{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), R, 3}), InputError);
  s.add_sphere(SphereSpec{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), R, 0});
  s.add_sphere(SphereSpec{Vec3(1.5 * R, 0, 0), Vec3::Zero(), Vec3::Zero(), R, 0});
  try {
    s.check_no_overlaps();
    FAIL("expected overlap error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("overlaps particle 0") != std::string::npos);
  }
  try {
    s.set_time_step(2 * s.rayleigh_time());
    FAIL("expected time step error");
  } catch (const InputError& e) {
    CHECK(e.field() == "time_step");
    CHECK(std::string(e.what()).find("stability bound") != std::string::npos);
  }
  InteractionTable t({glass});
  CHECK_THROWS_AS(System{t}, InputError);  // pair not set

  // A head-on impact far too fast for the time step is stopped with a message.
  System f = make_system(p, Vec3::Zero());
  f.add_sphere(SphereSpec{Vec3(-1.1 * R, 0, 0), Vec3(200, 0, 0), Vec3::Zero(), R, 0});
  f.add_sphere(SphereSpec{Vec3(1.1 * R, 0, 0), Vec3(-200, 0, 0), Vec3::Zero(), R, 0});
  f.set_time_step(0.5 * f.rayleigh_time());
  const std::string m = instability_message(f, 1000);
  MESSAGE(m);
  CHECK(m.find("particles 0 and 1") != std::string::npos);
  CHECK(m.find("t = ") != std::string::npos);
}
