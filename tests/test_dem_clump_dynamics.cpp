#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "demcal/core/error.hpp"
#include "demcal/dem/clump.hpp"
#include "demcal/dem/system.hpp"
#include "demcal/lab/trajectory_measures.hpp"

using namespace demcal::dem;

namespace {
constexpr double deg = std::numbers::pi / 180;
// A soft seed material keeps the Rayleigh step large; these tests check rigid-body mechanics.
const Material soft_seed{"seed", 1e6, 0.3, 1279};
const Material plate{"plate", 1e6, 0.3, 2500};

System seed_on_plate(const PairParams& p, const Vec3& gravity = Vec3(0, 0, -9.81)) {
  InteractionTable t({soft_seed, plate});
  t.set_pair(0, 0, p);
  t.set_pair(0, 1, p);
  t.set_pair(1, 1, p);
  SystemOptions o;
  o.gravity = gravity;
  return System(std::move(t), o);
}

double lowest_member_gap(const System& s, std::size_t b, const PlaneWall& w) {
  double gap = INFINITY;
  for (std::size_t k = s.body_first_member(b); k < s.body_first_member(b) + s.body_member_count(b); ++k)
    gap = std::min(gap, (s.position(k) - w.point).dot(w.normal) - s.radius(k));
  return gap;
}
}  // namespace

TEST_CASE("a free clump falls like a point mass and spins with constant angular momentum and energy") {
  PairParams p;
  System s = seed_on_plate(p);
  const ClumpTemplate seed = red_clover_seed_template();
  ClumpSpec c;
  c.position = Vec3(0, 0, 1);
  c.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
  c.angular_velocity = Vec3(40, -25, 70);  // not about a principal axis: the body precesses
  const std::size_t b = s.add_clump(seed, c);
  CHECK(s.body_mass(b) == doctest::Approx(seed.properties.mass));
  s.set_time_step(0.2 * s.rayleigh_time());
  const Vec3 L0 = s.angular_momentum() - s.body_mass(b) * s.body_position(b).cross(s.body_velocity(b));
  const double e0 = s.rotational_energy();
  const double t_end = 0.2;
  s.run(static_cast<long>(t_end / s.time_step()));
  const double t = s.time();
  CHECK(s.contact_count() == 0);  // members of one clump never touch each other
  CHECK(s.body_position(b).z() == doctest::Approx(1 - 0.5 * 9.81 * t * t).epsilon(1e-9));
  const Vec3 L1 = s.angular_momentum() - s.body_mass(b) * s.body_position(b).cross(s.body_velocity(b));
  MESSAGE(fmt::format("torque-free seed after {:.3g} s: |ΔL|/|L| = {:.2e}, ΔE/E = {:.2e}", t, (L1 - L0).norm() / L0.norm(),
                      (s.rotational_energy() - e0) / e0));
  CHECK((L1 - L0).norm() < 1e-12 * L0.norm());
  CHECK(std::abs(s.rotational_energy() - e0) < 2e-3 * e0);
  // Members follow the body rigidly.
  const auto& q = s.body_orientation(b);
  for (std::size_t k = 0; k < seed.spheres.size(); ++k)
    CHECK((s.position(s.body_first_member(b) + k) - (s.body_position(b) + q * seed.spheres[k].center)).norm() < 1e-12);
}

TEST_CASE("an elastic frictionless clump bouncing on a floor conserves energy") {
  PairParams p;
  p.restitution = 1.0;
  p.static_friction = 0.0;
  System s = seed_on_plate(p);
  s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 1});
  ClumpSpec c;
  c.position = Vec3(0, 0, 3e-3);
  c.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3(1, 1, 0).normalized()));
  c.angular_velocity = Vec3(5, 0, 3);
  s.add_clump(red_clover_seed_template(), c);
  s.check_no_overlaps();
  s.set_time_step(0.05 * s.rayleigh_time());
  const double e0 = s.kinetic_energy() + s.rotational_energy() + s.gravitational_energy();
  double e_min = e0, e_max = e0;
  std::size_t contacts_seen = 0;
  for (int k = 0; k < 200; ++k) {
    s.run(static_cast<long>(1e-3 / s.time_step()));
    contacts_seen += s.contact_count();
    const double e = s.kinetic_energy() + s.rotational_energy() + s.gravitational_energy() + s.elastic_energy();
    e_min = std::min(e_min, e);
    e_max = std::max(e_max, e);
  }
  MESSAGE(fmt::format("bouncing clump: energy {:.6g} J, range {:.3g} .. {:.3g} of it over 0.2 s", e0, e_min / e0, e_max / e0));
  CHECK(contacts_seen > 0);
  CHECK(e_min > 0.99 * e0);
  CHECK(e_max < 1.01 * e0);
}

TEST_CASE("a seed that cannot roll on a tilting plate starts sliding at atan(mu_s) (within 0.5 deg)") {
  for (double mu : {0.5, 0.8}) {
    PairParams p;
    p.restitution = 0.3;
    p.static_friction = mu;
    System s = seed_on_plate(p);
    const double start = std::atan(mu) - 4 * deg, rate = 4 * deg;  // rad, rad/s
    PlaneWall w{Vec3::Zero(), Vec3(-std::sin(start), 0, std::cos(start)), 1};
    s.add_wall(w);
    ClumpSpec c;
    c.rotation_locked = true;
    c.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(start, Vec3::UnitY()).inverse());
    const ClumpTemplate seed = red_clover_seed_template();
    c.position = w.normal * (0.55e-3 + 1e-6);  // the central sphere just above the plate
    const std::size_t b = s.add_clump(seed, c);
    s.check_no_overlaps();
    s.set_time_step(0.2 * s.rayleigh_time());
    s.run(static_cast<long>(0.3 / s.time_step()));  // settle on the still plate
    s.set_wall_motion(0, Vec3::Zero(), Vec3(0, -rate, 0), Vec3::Zero());
    std::vector<double> t, angle;
    std::vector<Vec3> pos;
    const long every = static_cast<long>(2e-3 / s.time_step());
    const double t0 = s.time();
    while (s.time() - t0 < 8 * deg / rate) {
      s.run(every);
      t.push_back(s.time());
      angle.push_back(start + rate * (s.time() - t0));
      pos.push_back(s.body_position(b));
    }
    Eigen::MatrixX3d world(pos.size(), 3);
    for (std::size_t k = 0; k < pos.size(); ++k) world.row(static_cast<Eigen::Index>(k)) = pos[k].transpose();
    const Eigen::VectorXd tv = Eigen::Map<Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(t.size()));
    const Eigen::VectorXd av = Eigen::Map<Eigen::VectorXd>(angle.data(), static_cast<Eigen::Index>(angle.size()));
    // The plate turns about −y, so in the plate frame the angle is measured about −y as well.
    const auto onset = demcal::lab::measure_sliding_onset(
        tv, av, demcal::lab::to_plate_frame(world, av, Vec3::Zero(), -Vec3::UnitY()), 0.1e-3);
    MESSAGE(fmt::format("mu_s {}: sliding onset {:.3f} deg, atan(mu_s) {:.3f} deg; plate normal now ({:.4f}, {:.4f}, {:.4f})",
                        mu, onset.angle / deg, std::atan(mu) / deg, s.wall(0).normal.x(), s.wall(0).normal.y(),
                        s.wall(0).normal.z()));
    CHECK(onset.slid);
    CHECK(std::abs(onset.angle - std::atan(mu)) < 0.5 * deg);
    CHECK(lowest_member_gap(s, b, s.wall(0)) < 0);  // it slid on the plate, it did not jump off
  }
}

TEST_CASE("a disc wall holds what lies over it and lets the rest fall past its rim") {
  PairParams p;
  System s = seed_on_plate(p);
  PlaneWall disc{Vec3::Zero(), Vec3::UnitZ(), 1};
  disc.radius = 5e-3;
  s.add_wall(disc);
  SphereSpec inside, outside;
  inside.radius = outside.radius = 0.5e-3;
  inside.position = Vec3(4e-3, 0, 0.6e-3);
  outside.position = Vec3(6e-3, 0, 0.6e-3);
  s.add_sphere(inside);
  s.add_sphere(outside);
  s.set_time_step(0.2 * s.rayleigh_time());
  s.run(static_cast<long>(0.1 / s.time_step()));
  CHECK(s.position(0).z() > 0.4e-3);
  CHECK(s.position(1).z() < -0.02);
  PlaneWall bad = disc;
  bad.radius = -1;
  CHECK_THROWS_AS(s.add_wall(bad), demcal::core::InputError);
}

TEST_CASE("clumps meeting across a periodic seam collide as they do where there is no seam") {
  // Two seeds closing at 0.2 m/s meet at the seam x = L: periodic over [0, L) the second starts a
  // period back, at 0.6 mm, its left end outside the box; without the seam it starts at L + 0.6 mm.
  // The collision must be the same.
  PairParams p;
  p.restitution = 0.5;
  p.static_friction = 0.5;
  const double L = 8e-3;
  auto run = [&](bool periodic) {
    System s = seed_on_plate(p, Vec3::Zero());
    if (periodic) s.set_periodic(0, 0.0, L);
    ClumpSpec a, b;
    a.position = Vec3(L - 1.5e-3, 0, 0);
    a.velocity = Vec3(0.1, 0, 0);
    b.position = Vec3((periodic ? 0.0 : L) + 0.6e-3, 0.3e-3, 0.1e-3);
    b.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(30 * deg, Vec3::UnitZ()));
    b.velocity = Vec3(-0.1, 0, 0);
    s.add_clump(red_clover_seed_template(), a);
    s.add_clump(red_clover_seed_template(), b);
    s.check_no_overlaps();
    s.set_time_step_fraction(0.2);
    s.run(static_cast<long>(20e-3 / s.time_step()));
    return s;
  };
  const System with_seam = run(true), without = run(false);
  CHECK(without.body_velocity(0).x() < 0.0);  // they met and bounced
  CHECK(without.body_angular_velocity(1).norm() > 1.0);  // obliquely: the seeds spin
  for (std::size_t k = 0; k < 2; ++k) {
    CHECK((with_seam.body_velocity(k) - without.body_velocity(k)).norm() < 1e-9);
    CHECK((with_seam.body_angular_velocity(k) - without.body_angular_velocity(k)).norm() < 1e-6);
    Vec3 d = with_seam.body_position(k) - without.body_position(k);
    d.x() -= L * std::nearbyint(d.x() / L);
    CHECK(d.norm() < 1e-12);
    CHECK(with_seam.body_position(k).x() >= 0.0);  // wrapped into the box by the centre of mass
    CHECK(with_seam.body_position(k).x() < L);
  }
  const Vec3 momentum = with_seam.body_mass(0) * with_seam.body_velocity(0) + with_seam.body_mass(1) * with_seam.body_velocity(1);
  CHECK(momentum.norm() < 1e-12 * with_seam.body_mass(0) * 0.1);
  ClumpSpec bad;
  bad.material = 7;
  System s = seed_on_plate(p);
  CHECK_THROWS_AS(s.add_clump(red_clover_seed_template(), bad), demcal::core::InputError);
}
