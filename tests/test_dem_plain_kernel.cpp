// The plain Hertz–Mindlin pair kernel (used when no pair has JKR, e(v) or rolling friction, and
// vectorised across pairs) against the general contact law on the same scene: a periodic box of
// spheres thrown at each other with random velocities and spins, so that contacts load, slip,
// turn their planes and separate. The general law runs because every pair is given type A rolling
// friction with μ_r = 0, which adds no torque.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <random>

#include "demcal/dem/system.hpp"

using namespace demcal::dem;

namespace {
constexpr double R = 0.5e-3;                // [m]
constexpr int sites = 7;                    // per axis
constexpr double spacing = 1.98 * R;        // overlapping a little from the start [m]
constexpr double period = sites * spacing;  // [m]

System make_box(bool general, int materials) {
  std::vector<Material> m{Material{"grain", 3e7, 0.3, 1800}, Material{"seed", 5e7, 0.25, 1279}};
  m.resize(materials);
  InteractionTable t(m);
  for (int a = 0; a < materials; ++a)
    for (int b = a; b < materials; ++b) {
      PairParams p;
      p.restitution = a == b ? 0.3 : 0.6;
      p.static_friction = a == b ? 0.4 : 0.7;
      if (general) {
        p.rolling = RollingModel::constant_torque;
        p.rolling_friction = 0.0;
      }
      t.set_pair(a, b, p);
    }
  SystemOptions o;
  o.gravity = Vec3(0, 0, -9.81);
  System s(std::move(t), o);
  for (int ax = 0; ax < 3; ++ax) s.set_periodic(ax, 0.0, period);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> jitter(-0.004 * R, 0.004 * R), size(0.96, 1.0), speed(-0.5, 0.5),
      spin(-800.0, 800.0);
  int k = 0;
  for (int z = 0; z < sites; ++z)
    for (int y = 0; y < sites; ++y)
      for (int x = 0; x < sites; ++x, ++k) {
        SphereSpec sp;
        sp.position = Vec3((x + 0.5) * spacing + jitter(rng), (y + 0.5) * spacing + jitter(rng),
                           (z + 0.5) * spacing + jitter(rng));
        sp.radius = size(rng) * 0.99 * R;
        sp.velocity = Vec3(speed(rng), speed(rng), speed(rng));  // [m/s]
        sp.angular_velocity = Vec3(spin(rng), spin(rng), spin(rng));  // [rad/s]
        sp.material = static_cast<std::size_t>(k % materials);
        s.add_sphere(sp);
      }
  s.set_time_step_fraction(0.2);
  return s;
}

void compare(int materials) {
  System plain = make_box(false, materials), general = make_box(true, materials);
  double contacts = 0.0, worst_x = 0.0, worst_w = 0.0, w_scale = 0.0;
  const int blocks = 6, steps = 50;
  for (int b = 0; b < blocks; ++b) {
    plain.run(steps);
    general.run(steps);
    contacts += static_cast<double>(plain.contact_count());
    CHECK(plain.contact_count() == general.contact_count());
  }
  for (std::size_t i = 0; i < plain.size(); ++i) {
    Vec3 d = plain.position(i) - general.position(i);
    for (int ax = 0; ax < 3; ++ax) d[ax] -= period * std::nearbyint(d[ax] / period);
    worst_x = std::max(worst_x, d.norm());
    worst_w = std::max(worst_w, (plain.angular_velocity(i) - general.angular_velocity(i)).norm());
    w_scale = std::max(w_scale, general.angular_velocity(i).norm());
  }
  MESSAGE(fmt::format("{} material(s), {} spheres, {:.0f} contacts on average: largest difference {:.3g} R in "
                      "position, {:.3g} of the largest spin in angular velocity",
                      materials, plain.size(), contacts / blocks, worst_x / R, worst_w / w_scale));
  CHECK(contacts / blocks > 0.25 * static_cast<double>(plain.size()));  // a dense gas of colliding spheres
  // The two laws differ only in round-off (the plain kernel restores the turned spring's length
  // by the exact factor, the general one by a series; one reciprocal there replaces several
  // divisions): 7e-13 R over these 300 steps. The plain kernel without its friction cap moved
  // the spheres by 0.29 R (one material) and 0.17 R (two).
  CHECK(worst_x < 1e-8 * R);
  CHECK(worst_w < 1e-6 * w_scale);
}
}  // namespace

TEST_CASE("the plain Hertz-Mindlin kernel moves spheres of one material as the general contact law does") {
  compare(1);
}

TEST_CASE("the plain Hertz-Mindlin kernel moves spheres of two materials as the general contact law does") {
  compare(2);
}
