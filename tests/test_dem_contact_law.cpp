#include <doctest/doctest.h>

#include <cmath>

#include "demcal/dem/contact_law.hpp"

using namespace demcal::dem;

namespace {
constexpr double E = 4.26e7, R = 3.175e-4, G = 0.16;  // the bench powder pair
double scaled_overlap_of(double u) { return u * u * u * u - 2.0 * u; }
}  // namespace

TEST_CASE("hertz: force and contact radius") {
  const auto r = hertz_normal(1e-6, E, R);
  CHECK(r.force == doctest::Approx(4.0 / 3.0 * E * std::sqrt(R) * std::pow(1e-6, 1.5)));
  CHECK(r.contact_radius == doctest::Approx(std::sqrt(R * 1e-6)));
  CHECK(r.friction_load == r.force);
}

TEST_CASE("jkr: the solver inverts delta(a) on the stable branch") {
  for (double u : {jkr::u_min, 0.8, 0.95, 1.0, 1.2599, 1.5, 3.0, 10.0, 40.0}) {
    const double got = jkr::solve_scaled(scaled_overlap_of(u));
    CHECK(got == doctest::Approx(u).epsilon(u == jkr::u_min ? 1e-6 : 1e-11));
  }
  // Warm starts from either side of the root give the same root.
  for (double u : {0.8, 1.0, 1.3, 2.0, 5.0})
    for (double guess : {0.0, 0.7, 0.7938, 0.81, 1.0, 1.5, 3.0, 100.0})
      CHECK(jkr::solve_scaled(scaled_overlap_of(u), guess) == doctest::Approx(u).epsilon(1e-11));
  // Physical units: δ = a²/R* − √(4πγa/E*) holds at the returned a.
  for (double delta : {-3e-7, 0.0, 5e-7, 1e-5}) {
    const auto r = jkr::normal(delta, E, R, G);
    const double a = r.contact_radius;
    CHECK(a * a / R - std::sqrt(4 * M_PI * G * a / E) == doctest::Approx(delta).epsilon(1e-9).scale(1e-7));
    CHECK(r.force == doctest::Approx(4 * E * a * a * a / (3 * R) - 4 * std::sqrt(M_PI * G * E * a * a * a))
                         .epsilon(1e-10));
  }
}

TEST_CASE("jkr: analytic landmarks of the law") {
  const double pgr = M_PI * G * R;
  CHECK(jkr::normal(0.0, E, R, G).force == doctest::Approx(-8.0 / 3.0 * pgr).epsilon(1e-10));
  CHECK(jkr::force_at_zero_overlap(R, G) == doctest::Approx(-8.0 / 3.0 * pgr));
  CHECK(jkr::normal(jkr::zero_load_overlap(E, R, G), E, R, G).force == doctest::Approx(0.0).scale(pgr));
  // δc is the minimum of δ(a): scan a finely.
  double dmin = 1e9;
  for (int k = 0; k <= 200000; ++k) {
    const double a = 1e-9 + k * 1e-10;
    dmin = std::min(dmin, a * a / R - std::sqrt(4 * M_PI * G * a / E));
  }
  CHECK(jkr::critical_overlap(E, R, G) == doctest::Approx(dmin).epsilon(1e-6));
  CHECK(jkr::normal(jkr::critical_overlap(E, R, G), E, R, G).force == doctest::Approx(-5.0 / 3.0 * pgr).epsilon(1e-5));
  // The largest tension over the curve is 3πγR* (not the paper's 3/2·πγR*).
  double fmin = 0.0;
  const double dc = jkr::critical_overlap(E, R, G);
  for (int k = 0; k <= 100000; ++k) fmin = std::min(fmin, jkr::normal(dc + k * 1e-11, E, R, G).force);
  CHECK(-fmin == doctest::Approx(jkr::pull_off_force(R, G)).epsilon(1e-6));
  CHECK(jkr::pull_off_force(R, G) == doctest::Approx(3 * pgr));
  // Friction load |F + 2Fc| stays positive over the whole curve.
  CHECK(jkr::normal(dc, E, R, G).friction_load == doctest::Approx(6 * pgr - 5.0 / 3.0 * pgr));
  // Large overlap: cohesion becomes negligible against Hertz.
  const double big = 2e-5;
  CHECK(jkr::normal(big, E, R, G).force == doctest::Approx(hertz_normal(big, E, R).force).epsilon(0.1));
}

TEST_CASE("mindlin: spring, Coulomb cap, rotation into the contact plane") {
  Vec3 spring = Vec3::Zero();
  const Vec3 n = Vec3::UnitZ();
  Vec3 f = mindlin_tangential(spring, n, Vec3(1e-3, 0, 0), 1e-3, 100.0, 0.0, 1.0);
  CHECK(f.x() == doctest::Approx(-1e-4));
  CHECK(spring.x() == doctest::Approx(1e-6));
  f = mindlin_tangential(spring, n, Vec3(1.0, 0, 0), 1e-1, 100.0, 0.0, 1.0);
  CHECK(f.norm() == doctest::Approx(1.0));
  CHECK(spring.x() == doctest::Approx(0.01));  // reset to the cap
  // Tilted normal: the history is turned into the new plane with its length kept.
  Vec3 h(1e-6, 0, 0);
  const Vec3 n2 = Vec3(0.1, 0, 1).normalized();
  rotate_into_plane(h, n2);
  CHECK(h.dot(n2) == doctest::Approx(0.0).scale(1e-12));
  CHECK(h.norm() == doctest::Approx(1e-6));
}

TEST_CASE("rolling: type A moment, its implicit slowing of the spin, type C limit") {
  CHECK(rolling_constant_moment(0.3, 2.0, 1e-3, 1e6) == doctest::Approx(0.3 * 2.0 * 1e-3));
  CHECK(rolling_constant_moment(0.3, 2.0, 1e-3, 0.0) == 0.0);  // a body that cannot turn
  // A fast spin loses h·M/I along itself: 5 rad/s − 1e-6 s · 6e-4 N·m · 1e6 /(kg·m²) = 4.9994 rad/s.
  double w[3] = {3.0, 4.0, 0.0};
  rolling_friction_kick(w, 6e-4, 1e6, 1e-6);
  CHECK(std::hypot(w[0], w[1]) == doctest::Approx(5.0 - 6e-4));
  CHECK(w[0] / w[1] == doctest::Approx(0.75));
  // A spin the moment would reverse within the half-step stops instead.
  double slow[3] = {0.0, 1e-4, 0.0};
  rolling_friction_kick(slow, 6e-4, 1e6, 1e-6);
  CHECK(slow[1] == 0.0);
  double free_spin[3] = {0.0, 1e-4, 0.0};
  rolling_friction_kick(free_spin, 0.0, 1e6, 1e-6);
  CHECK(free_spin[1] == 1e-4);
  Vec3 m = Vec3::Zero();
  const Vec3 n = Vec3::UnitZ();
  const double kr = 10.0, mmax = 1e-3;
  Vec3 torque = rolling_epsd(m, n, Vec3(0, 1.0, 0), 1e-5, kr, 0.0, mmax);
  CHECK(torque.y() == doctest::Approx(-kr * 1e-5));
  for (int k = 0; k < 100; ++k) torque = rolling_epsd(m, n, Vec3(0, 1.0, 0), 1e-5, kr, 1.0, mmax);
  CHECK(torque.norm() == doctest::Approx(mmax));  // plastic: limited, dashpot off
  // Twisting about n does not load the rolling spring.
  Vec3 m2 = Vec3::Zero();
  rolling_epsd(m2, n, Vec3(0, 0, 3.0), 1e-3, kr, 0.0, mmax);
  CHECK(m2.norm() == 0.0);
}

TEST_CASE("composed law: activity rules for hertz, jkr and hysteretic jkr") {
  PairConstants pc;
  pc.e_star = E;
  pc.g_star = 1e7;
  pc.params.normal = NormalModel::jkr;
  pc.params.surface_energy = G;
  pc.jkr_gap_coefficient = -jkr::critical_overlap(E, 1.0, G);
  ContactInput in{};
  in.n = Vec3::UnitZ();
  in.r_eff = R;
  in.v_rel = Vec3::Zero();
  in.w_i = in.w_j = Vec3::Zero();
  in.lever_i = in.lever_j = 2 * R;
  in.inv_mass_i = in.inv_mass_j = 1.0;
  in.dt = 1e-6;
  in.jkr_length = jkr::length_scale(E, R, G);
  const double dc = jkr::critical_overlap(E, R, G);
  CHECK(std::abs(-pc.jkr_gap_coefficient * std::cbrt(R) - dc) < 1e-15);
  ContactHistory h;
  ContactOutput out;
  in.overlap = 0.5 * dc;  // in the gap, approaching: EDEM's law already pulls
  CHECK(evaluate_contact(pc, in, h, out));
  CHECK(out.force.z() < 0.0);
  in.overlap = 1.01 * dc;
  CHECK_FALSE(evaluate_contact(pc, in, h, out));
  pc.params.jkr_hysteretic = true;
  h = {};
  in.overlap = 0.5 * dc;
  CHECK_FALSE(evaluate_contact(pc, in, h, out));  // not yet touched
  in.overlap = 1e-9;
  CHECK(evaluate_contact(pc, in, h, out));
  in.overlap = 0.5 * dc;
  CHECK(evaluate_contact(pc, in, h, out));  // touched: held until δc
  in.overlap = 1.01 * dc;
  CHECK_FALSE(evaluate_contact(pc, in, h, out));
  CHECK_FALSE(h.touched);
  pc.params.normal = NormalModel::hertz;
  in.overlap = -1e-12;
  CHECK_FALSE(evaluate_contact(pc, in, h, out));
  in.overlap = 1e-7;
  CHECK(evaluate_contact(pc, in, h, out));
  CHECK(out.force.z() == doctest::Approx(hertz_normal(1e-7, E, R).force));
}
