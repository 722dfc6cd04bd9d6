// Renumbering the particles' storage in cell order (SystemOptions::reorder_interval): particle
// indices seen from outside do not change, contact histories survive it (a pair whose ends swap
// sees its tangential spring from the other side), and the physics is that of a run never
// renumbered, to round-off.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <random>

#include "demcal/core/error.hpp"
#include "demcal/dem/system.hpp"

using namespace demcal::dem;

namespace {
constexpr double R = 0.5e-3;  // [m]
constexpr double period = 8 * 2.02 * R;  // of the periodic bed, 8 sites of 2.02 R [m]

// A heap poured onto a floor (and, plain, a periodic bed): spheres of two sizes added in random
// order, so that neighbours in space start far apart in storage, and with `clumps` two-sphere
// clumps and a glued patch of fixed spheres among them.
System make_pour(bool cohesive, bool periodic, bool reorder, int clumps) {
  InteractionTable t({Material{"grain", 3e7, 0.3, 1800}, Material{"steel", 7e10, 0.3, 7800}});
  PairParams p;
  p.restitution = 0.2;
  p.static_friction = 0.6;
  if (cohesive) {
    p.normal = NormalModel::jkr;
    p.surface_energy = 0.05;
    p.rolling = RollingModel::constant_torque;
    p.rolling_friction = 0.2;
  }
  t.set_pair(0, 0, p);
  t.set_pair(0, 1, p);
  t.set_pair(1, 1, p);
  SystemOptions o;
  o.reorder_interval = reorder ? 1 : 0;  // every build: the harshest case for history carry-over
  o.reorder_min_particles = 0;
  System s(std::move(t), o);
  s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 1});
  const int nx = 8, ny = 8, nz = 6;
  const double a = period / nx;  // nearly touching: a pack within a hundred steps
  const double z0 = periodic ? 1.02 * R : 2.95 * R;  // above the floor, or above the glued patch
  if (periodic) {
    s.set_periodic(0, 0.0, nx * a);
    s.set_periodic(1, 0.0, ny * a);
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.005 * R, 0.005 * R), size(0.97, 1.0), lateral(-0.1, 0.1);
  std::vector<Vec3> sites;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        sites.emplace_back((i + 0.5) * a + jitter(rng), (j + 0.5) * a + jitter(rng), z0 + k * a + jitter(rng));
  std::shuffle(sites.begin(), sites.end(), rng);
  const ClumpTemplate pair = ClumpTemplate::from_spheres({{Vec3(-0.4 * R, 0, 0), 0.5 * R}, {Vec3(0.4 * R, 0, 0), 0.5 * R}},
                                                         1800, 40);
  std::vector<std::size_t> glued;
  for (std::size_t q = 0; q < sites.size(); ++q) {
    if (static_cast<int>(q) < clumps) {
      ClumpSpec c;
      c.position = sites[q];
      c.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * q, Vec3::UnitZ()));
      s.add_clump(pair, c);
      continue;
    }
    SphereSpec sp;
    sp.position = sites[q];
    sp.radius = size(rng) * R;
    sp.velocity = Vec3(lateral(rng), lateral(rng), -0.3);  // [m/s]
    s.add_sphere(sp);
  }
  if (!periodic) {  // a glued patch on the floor, under part of the heap
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        SphereSpec b;
        b.position = Vec3((i + 0.5) * 2.0 * R, (j + 0.5) * 2.0 * R, R);
        b.radius = 0.9 * R;
        b.fixed = true;
        glued.push_back(s.add_sphere(b));
      }
    s.add_kinematic_group(glued);
  }
  s.check_no_overlaps();
  s.set_time_step_fraction(0.2);
  return s;
}

void compare(bool cohesive, bool periodic, int clumps, long steps) {
  System a = make_pour(cohesive, periodic, true, clumps), b = make_pour(cohesive, periodic, false, clumps);
  double contacts = 0.0, worst = 0.0;
  for (long k = 0; k < steps; k += 100) {
    a.run(100);
    b.run(100);
    contacts += static_cast<double>(b.contact_count());
  }
  CHECK(a.reorders() > 0);
  CHECK(a.reorders() <= a.neighbour_rebuilds());
  CHECK(b.reorders() == 0);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    Vec3 d = a.position(i) - b.position(i);
    if (periodic)  // a particle on the seam may be wrapped in one run and not yet in the other
      for (int ax = 0; ax < 2; ++ax) d[ax] -= period * std::nearbyint(d[ax] / period);
    worst = std::max(worst, d.norm());
    CHECK(a.radius(i) == b.radius(i));
    CHECK(a.body_of(i) == b.body_of(i));
    CHECK(a.is_fixed(i) == b.is_fixed(i));
  }
  for (std::size_t c = 0; c < a.body_count(); ++c) {
    CHECK(a.body_first_member(c) == b.body_first_member(c));
    worst = std::max(worst, (a.body_position(c) - b.body_position(c)).norm());
  }
  MESSAGE(fmt::format("{} {}: {} reorders in {} builds, {:.0f} contacts on average, largest position "
                      "difference {:.3g} m = {:.3g} R",
                      cohesive ? "JKR + rolling" : "Hertz-Mindlin", periodic ? "periodic bed" : "heap", a.reorders(),
                      a.neighbour_rebuilds(), contacts / (steps / 100), worst, worst / R));
  CHECK(contacts / (steps / 100) > 0.25 * static_cast<double>(a.size()));  // a pack, not a gas
  // Renumbering changes only the order of sums: round-off, ~1e-12 R after these steps (the
  // collisions amplify it, and far more over longer runs). Not turning a swapped pair's tangential
  // spring round moved the grains by 1e-7 R (periodic bed) and 2e-4 R (heap).
  CHECK(worst < 1e-9 * R);
}
// Equal grains without gravity, renumbered at every neighbour build.
System renumbered_at_every_build() {
  InteractionTable t({Material{"grain", 3e7, 0.3, 1800}});
  t.set_pair(0, 0, PairParams{});
  SystemOptions o;
  o.reorder_interval = 1;
  o.reorder_min_particles = 0;
  o.gravity = Vec3::Zero();
  return System(std::move(t), o);
}

// Adds spheres of radius R at the sites in a random order; returns the sites in that order.
std::vector<Vec3> add_shuffled(System& s, std::vector<Vec3> sites, std::uint64_t seed) {
  std::shuffle(sites.begin(), sites.end(), std::mt19937_64(seed));
  for (const Vec3& x : sites) {
    SphereSpec sp;
    sp.position = x;
    sp.radius = R;
    s.add_sphere(sp);
  }
  return sites;
}
}  // namespace

TEST_CASE("renumbering in cell order: a cohesive heap with clumps and a glued patch moves as if never renumbered") {
  compare(true, false, 20, 1500);
}

TEST_CASE("renumbering in cell order: a plain Hertz-Mindlin periodic bed moves as if never renumbered") {
  compare(false, true, 0, 1500);
}

TEST_CASE("renumbering in cell order: messages name particles by their index, not their slot") {
  System s = renumbered_at_every_build();
  std::vector<Vec3> lattice;  // a sparse lattice added in random order: no contacts
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) lattice.emplace_back(4.0 * R * i, 4.0 * R * j, 4.0 * R * k);
  const std::vector<Vec3> sites = add_shuffled(s, lattice, 3);
  s.set_time_step_fraction(0.2);
  s.run(2);
  REQUIRE(s.reorders() == 1);  // the first build renumbered, and the order stays
  CHECK(s.position(0) == sites[0]);
  // Particle 0 was added first; a small sphere at its centre overlaps it alone, and the error must
  // name both by index.
  SphereSpec sp;
  sp.position = s.position(0);
  sp.radius = 0.05 * R;
  const std::size_t id = s.add_sphere(sp);
  try {
    s.check_no_overlaps();
    FAIL("the overlap was not reported");
  } catch (const demcal::core::InputError& e) {
    const std::string what = e.what();
    CHECK(what.find(fmt::format("particles[{}]", id)) != std::string::npos);
    CHECK(what.find("particle 0 ") != std::string::npos);
  }
}

TEST_CASE("the neighbour search finds every contact whichever axis the cell order makes slowest") {
  // The cell index's slowest axis is the one of smallest cross-section (doubled if periodic): a
  // slab long along x, y or z, periodic along it or not, puts each axis there in turn. Its spheres
  // are renumbered by cell at every build and jittered so that about half the lattice's neighbours
  // overlap; after one step the contact count must equal a brute-force count over all pairs (with
  // periodic images).
  for (int axis = 0; axis < 3; ++axis)
    for (const bool periodic : {false, true}) {
      CAPTURE(axis);
      CAPTURE(periodic);
      System s = renumbered_at_every_build();
      const int long_side = 24, side1 = 3, side2 = 5;  // unequal, so that the two fast axes differ too
      const double a = 2.0 * R;  // lattice spacing: touching spheres, then jittered [m]
      if (periodic) s.set_periodic(axis, -0.5 * a, (long_side - 0.5) * a);
      std::mt19937_64 rng(11 + axis);
      std::uniform_real_distribution<double> jitter(-0.02 * R, 0.02 * R);
      std::vector<Vec3> sites;
      for (int i = 0; i < long_side; ++i)
        for (int j = 0; j < side1; ++j)
          for (int k = 0; k < side2; ++k) {
            Vec3 x;
            x[axis] = i * a;
            x[(axis + 1) % 3] = j * a;
            x[(axis + 2) % 3] = k * a;
            sites.push_back(x + Vec3(jitter(rng), jitter(rng), jitter(rng)));
          }
      add_shuffled(s, sites, 5);
      s.set_time_step_fraction(0.05);
      s.run(1);
      REQUIRE(s.reorders() >= 1);
      const double len = long_side * a;
      std::size_t overlapping = 0;
      for (std::size_t i = 0; i < s.size(); ++i)
        for (std::size_t j = i + 1; j < s.size(); ++j) {
          Vec3 d = s.position(i) - s.position(j);
          if (periodic) d[axis] -= len * std::round(d[axis] / len);
          overlapping += d.norm() < 2.0 * R;
        }
      MESSAGE(fmt::format("slab along axis {}{}: {} contacts, {} by brute force", axis, periodic ? ", periodic" : "",
                          s.contact_count(), overlapping));
      CHECK(overlapping > s.size() / 2);  // the test has contacts to miss
      CHECK(s.contact_count() == overlapping);
    }
}
