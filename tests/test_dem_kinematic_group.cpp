// Kinematic groups (a glued particle bed): rigid prescribed motion, no contacts among members or with
// walls, and a free sphere resting in a hollow of the bed at the height Hertz contact predicts.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>

#include "demcal/core/error.hpp"
#include "demcal/dem/system.hpp"
#include "demcal/dem/time_step.hpp"

using namespace demcal::dem;
using demcal::core::InputError;

namespace {
const Material glass{"glass", 1e8, 0.3, 2500};
constexpr double Rb = 0.5e-3, Rf = 0.8e-3;  // bed and free sphere radii [m]

System make_system(double static_friction = 0.5) {
  InteractionTable t({glass});
  PairParams p;
  p.restitution = 0.3;
  p.static_friction = static_friction;
  t.set_pair(0, 0, p);
  return System(std::move(t));
}

// A hexagonal monolayer of fixed spheres at the given centre spacing, centres at height z.
std::vector<std::size_t> add_bed(System& s, double spacing, double z, int rows = 9, int across = 9) {
  std::vector<std::size_t> members;
  for (int k = 0; k < rows; ++k)
    for (int q = 0; q < across; ++q) {
      SphereSpec b;
      b.position = Vec3((q + 0.5 * (k % 2) - across / 2) * spacing, (k - rows / 2) * spacing * std::sqrt(3.0) / 2, z);
      b.radius = Rb;
      b.fixed = true;
      members.push_back(s.add_sphere(b));
    }
  return members;
}
}  // namespace

TEST_CASE("kinematic group: members overlapping each other and their wall form no contact") {
  System s = make_system();
  s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 0});
  // Spacing 1.9 R and centres 0.9 R above the wall: every member overlaps its neighbours and the wall.
  const auto bed = add_bed(s, 1.9 * Rb, 0.9 * Rb);
  s.add_kinematic_group(bed);
  s.set_time_step(1e-7);
  s.run(10);
  CHECK(s.contact_count() == 0);
  for (std::size_t i : bed) CHECK(s.force(i).norm() == 0.0);
  CHECK(s.wall_force(0).norm() == 0.0);
}

TEST_CASE("kinematic group: a sphere in a hollow of the bed rests at the Hertz height") {
  System s = make_system(0.0);  // frictionless: tangential springs would carry part of the weight
  const double spacing = 2.0 * Rb;  // touching
  const auto bed = add_bed(s, spacing, Rb);
  s.add_kinematic_group(bed);
  // The hollow between the row-0 spheres at q = 4, 5 and the row-1 sphere above them (rows / 2 = 4).
  const Vec3 a = s.position(bed[4 * 9 + 4]), b = s.position(bed[4 * 9 + 5]), c = s.position(bed[5 * 9 + 4]);
  const Vec3 hollow = (a + b + c) / 3.0;
  const double s_h = (a - hollow).norm();  // in-plane distance to each of the three
  SphereSpec f;
  f.radius = Rf;
  f.position = hollow + Vec3(0, 0, std::sqrt((Rb + Rf) * (Rb + Rf) - s_h * s_h) + 2e-6);
  const std::size_t free = s.add_sphere(f);
  CHECK(s.rayleigh_time() == doctest::Approx(rayleigh_time(Rf, glass)));  // the bed is not in it
  s.set_time_step(0.2 * s.rayleigh_time());
  s.run(40000);
  // Equilibrium: three equal Hertz contacts carry the weight, N·cos φ = m g / 3 with cos φ = h/(R+r−δ).
  const double m = s.mass(free), e_star = effective_youngs_modulus(glass, glass);
  const double r_eff = Rb * Rf / (Rb + Rf);
  double delta = 0, h = 0;
  for (int it = 0; it < 50; ++it) {
    const double l = Rb + Rf - delta;
    h = std::sqrt(l * l - s_h * s_h);
    const double normal = m * 9.81 / 3.0 * l / h;
    delta = std::pow(3.0 * normal / (4.0 * e_star * std::sqrt(r_eff)), 2.0 / 3.0);
  }
  const double z_expected = hollow.z() + h;
  MESSAGE(fmt::format("rest height above the bed centres {:.6f} mm, Hertz {:.6f} mm (overlap {:.3g} m); {} contacts",
                      (s.position(free).z() - hollow.z()) * 1e3, h * 1e3, delta, s.contact_count()));
  CHECK(s.contact_count() == 3);
  CHECK(std::abs(s.position(free).z() - z_expected) < 0.02 * delta);
  CHECK((s.position(free) - hollow).head<2>().norm() < 1e-3 * Rf);
  CHECK(s.velocity(free).norm() < 1e-6);

  // The bed then slides sideways at 1 mm/s for 0.1 s: the sphere rides in its hollow. Only the bed
  // spheres with a pair are placed at every step (the others when asked for), so this fails if those
  // lag behind the group's motion between neighbour builds.
  const Vec3 v(1e-3, 0, 0);
  const std::size_t builds = s.neighbour_rebuilds();
  s.set_group_motion(0, v, Vec3::Zero(), Vec3::Zero());
  const long steps = 100 * std::lround(0.001 / s.time_step());
  double worst_dz = 0.0;
  for (long k = 0; k < steps; k += 100) {
    s.run(100);
    worst_dz = std::max(worst_dz, std::abs(s.position(free).z() - z_expected));
  }
  const double t = steps * s.time_step();
  const Vec3 hollow_now = hollow + t * v;
  MESSAGE(fmt::format("bed sliding 0.1 mm: {} neighbour builds, sphere {:.3g} Rf off the moved hollow, height off "
                      "by up to {:.3g} overlaps",
                      s.neighbour_rebuilds() - builds, (s.position(free) - hollow_now).head<2>().norm() / Rf,
                      worst_dz / delta));
  CHECK(s.neighbour_rebuilds() > builds);
  CHECK((s.position(bed[4 * 9]) - (a - Vec3(4 * spacing, 0, 0) + t * v)).norm() < 1e-12);  // a far member, placed on demand
  CHECK((s.position(free) - hollow_now).head<2>().norm() < 1e-2 * Rf);
  CHECK(worst_dz < 2.0 * delta);  // the start at full speed rocks it by 0.8 δ; bed spheres lagging by a build throw it by 10⁵ δ
}

TEST_CASE("kinematic group: prescribed turn is exact, velocities are omega x r, other fixed spheres keep theirs") {
  System s = make_system();
  const auto bed = add_bed(s, 2.0 * Rb, Rb, 3, 3);
  SphereSpec loose;  // a fixed sphere outside the group, moving at its own speed
  loose.position = Vec3(0.02, 0, 0);
  loose.velocity = Vec3(0, 0, 1e-3);
  loose.radius = Rb;
  loose.fixed = true;
  const std::size_t other = s.add_sphere(loose);
  const std::size_t g = s.add_kinematic_group(bed);
  std::vector<Vec3> start;
  for (std::size_t i : bed) start.push_back(s.position(i));
  const Vec3 pivot(1e-3, 0, 0), omega(0, -0.5, 0), v(1e-3, 0, 0);
  s.set_group_motion(g, v, omega, pivot);
  const double dt = 5e-6;
  s.set_time_step(dt);
  const long steps = 40000;  // 0.2 s: a turn of 0.1 rad
  s.run(steps);
  const double t = steps * dt;
  const Eigen::AngleAxisd turn(0.5 * t, -Vec3::UnitY());
  const Vec3 pivot_now = pivot + t * v;
  double worst = 0, worst_v = 0;
  for (std::size_t k = 0; k < bed.size(); ++k) {
    const Vec3 expected = pivot_now + turn * (start[k] - pivot);
    worst = std::max(worst, (s.position(bed[k]) - expected).norm());
    worst_v = std::max(worst_v, (s.velocity(bed[k]) - (v + omega.cross(expected - pivot_now))).norm());
    CHECK((s.angular_velocity(bed[k]) - omega).norm() == 0.0);
  }
  MESSAGE(fmt::format("after 0.1 rad in {} steps: position error {:.3g} m, velocity error {:.3g} m/s", steps, worst, worst_v));
  CHECK(worst < 1e-12);
  CHECK(worst_v < 1e-12);
  CHECK((s.position(other) - (loose.position + t * loose.velocity)).norm() < 1e-12);
}

TEST_CASE("kinematic group: bad members are errors naming the group") {
  System s = make_system();
  SphereSpec f;
  f.radius = Rb;
  const std::size_t free = s.add_sphere(f);
  f.position = Vec3(0.01, 0, 0);
  f.fixed = true;
  const std::size_t fixed = s.add_sphere(f);
  auto field_of = [&](const std::vector<std::size_t>& members) {
    try {
      s.add_kinematic_group(members);
    } catch (const InputError& e) {
      return e.field() + ": " + e.what();
    }
    return std::string("no error");
  };
  CHECK(field_of({free}).rfind("kinematic_groups[0]", 0) == 0);
  CHECK(field_of({7}).rfind("kinematic_groups[0]", 0) == 0);
  CHECK(s.add_kinematic_group({fixed}) == 0);
  CHECK(field_of({fixed}).find("already in group 0") != std::string::npos);
  CHECK_THROWS_AS(s.set_group_motion(3, Vec3::Zero(), Vec3::Zero(), Vec3::Zero()), InputError);
  CHECK_THROWS_AS(s.set_group_motion(0, Vec3(NAN, 0, 0), Vec3::Zero(), Vec3::Zero()), InputError);
}

TEST_CASE("kinematic group: a bed sliding across a periodic seam carries a sphere as it does without the seam") {
  // The bed of add_bed, its centre 1.5 mm short of x = L/2, slides 2 mm at 5 mm/s with a sphere in a
  // hollow. Periodic in x over [−L/2, L/2) the bed is wrapped where it crosses and the sphere crosses
  // the seam; without periodic axes nothing is wrapped. The sphere must move the same.
  const double L = 14e-3, spacing = 2.0 * Rb;
  auto run = [&](bool periodic) {
    System s = make_system(0.0);
    if (periodic) s.set_periodic(0, -0.5 * L, 0.5 * L);
    auto wrapped = [&](Vec3 p) {
      if (periodic) p.x() -= L * std::floor((p.x() + 0.5 * L) / L);
      return p;
    };
    std::vector<Vec3> sites;
    for (int k = 0; k < 9; ++k)
      for (int q = 0; q < 9; ++q)
        sites.emplace_back(0.5 * L - 1.5e-3 + (q + 0.5 * (k % 2) - 4) * spacing, (k - 4) * spacing * std::sqrt(3.0) / 2, Rb);
    std::vector<std::size_t> bed;
    for (const Vec3& x : sites) {
      SphereSpec b;
      b.position = wrapped(x);
      b.radius = Rb;
      b.fixed = true;
      bed.push_back(s.add_sphere(b));
    }
    s.add_kinematic_group(bed);
    const Vec3 hollow = (sites[4 * 9 + 4] + sites[4 * 9 + 5] + sites[5 * 9 + 4]) / 3.0;
    const double s_h = (sites[4 * 9 + 4] - hollow).norm();
    SphereSpec f;
    f.radius = Rf;
    f.position = wrapped(hollow + Vec3(0, 0, std::sqrt((Rb + Rf) * (Rb + Rf) - s_h * s_h) - 1e-8));
    s.add_sphere(f);
    s.set_time_step(2e-6);
    s.run(20000);  // settle
    s.set_group_motion(0, Vec3(5e-3, 0, 0), Vec3::Zero(), Vec3::Zero());
    s.run(200000);  // 0.4 s: 2 mm
    return s;
  };
  const System with_seam = run(true), without = run(false);
  const std::size_t free = with_seam.size() - 1;
  Vec3 off = with_seam.position(free) - without.position(free);
  off.x() -= L * std::nearbyint(off.x() / L);
  MESSAGE(fmt::format("sphere at x {:.4g} mm (seam) / {:.4g} mm (none), {:.3g} m apart; {} contacts",
                      with_seam.position(free).x() * 1e3, without.position(free).x() * 1e3, off.norm(),
                      with_seam.contact_count()));
  CHECK(without.position(free).x() > 0.5 * L);       // carried over x = L/2 ...
  CHECK(with_seam.position(free).x() < 0.0);         // ... where the periodic run wraps it
  CHECK(with_seam.contact_count() == 3);             // still in its hollow
  CHECK(off.norm() < 1e-12);
  CHECK((with_seam.velocity(free) - without.velocity(free)).norm() < 1e-9);
}
