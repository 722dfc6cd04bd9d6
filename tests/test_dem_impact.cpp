// Binary impacts against analytic results: Hertz duration / overlap, restitution, JKR pull-off.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>

#include "demcal/core/error.hpp"
#include "demcal/dem/system.hpp"
#include "demcal/dem/time_step.hpp"

using namespace demcal::dem;

namespace {
const Material glass{"glass", 1e8, 0.3, 2500};
constexpr double R = 1e-3;

System make_system(const PairParams& p, const Material& m = glass) {
  InteractionTable t({m});
  t.set_pair(0, 0, p);
  SystemOptions o;
  o.gravity = Vec3::Zero();
  return System(std::move(t), o);
}

struct Impact {
  double duration, max_overlap, restitution;
};

// Sphere onto a floor (wall = true) or two spheres head-on at closing speed v; the contact
// start and end are found by linear interpolation of the overlap between steps.
Impact impact(const PairParams& p, bool wall, double v, double dt_fraction_of_tc) {
  System s = make_system(p);
  const double m = glass.density * 4.0 / 3.0 * M_PI * R * R * R;
  const double estar = effective_youngs_modulus(glass, glass);
  const double meff = wall ? m : m / 2, reff = wall ? R : R / 2;
  const double tc = hertz_impact_duration(meff, v, estar, reff);
  const double gap0 = 0.2 * v * tc;  // start slightly apart
  if (wall) {
    s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 0});
    s.add_sphere(SphereSpec{Vec3(0, 0, R + gap0), Vec3(0, 0, -v), Vec3::Zero(), R, 0});
  } else {
    s.add_sphere(SphereSpec{Vec3(-R - gap0 / 2, 0, 0), Vec3(v / 2, 0, 0), Vec3::Zero(), R, 0});
    s.add_sphere(SphereSpec{Vec3(R + gap0 / 2, 0, 0), Vec3(-v / 2, 0, 0), Vec3::Zero(), R, 0});
  }
  s.set_time_step(dt_fraction_of_tc * tc);
  auto overlap = [&] {
    return wall ? R - s.position(0).z() : 2 * R - (s.position(1) - s.position(0)).norm();
  };
  double prev = overlap(), t_start = -1, t_end = -1, dmax = 0;
  for (long k = 0; k < 100000 && t_end < 0; ++k) {
    const double t0 = s.time();
    s.step();
    const double d = overlap();
    dmax = std::max(dmax, d);
    if (prev <= 0 && d > 0) t_start = t0 + (s.time() - t0) * (-prev) / (d - prev);
    if (t_start >= 0 && prev > 0 && d <= 0) t_end = t0 + (s.time() - t0) * prev / (prev - d);
    prev = d;
  }
  const double vout = wall ? s.velocity(0).z() : s.velocity(1).x() - s.velocity(0).x();
  return {(t_end - t_start) / tc, dmax / hertz_impact_max_overlap(meff, v, estar, reff), std::abs(vout) / v};
}
}  // namespace

TEST_CASE("hertz elastic impact: duration and largest overlap within 2 % (wall and sphere)") {
  PairParams p;
  p.restitution = 1.0;
  p.static_friction = 0.0;
  for (bool wall : {true, false}) {
    const Impact r = impact(p, wall, 0.5, 1e-3);
    MESSAGE(fmt::format("{}: duration/analytic = {:.5f}, max overlap/analytic = {:.5f}, e = {:.5f}",
                        wall ? "sphere-wall" : "sphere-sphere", r.duration, r.max_overlap, r.restitution));
    CHECK(r.duration == doctest::Approx(1.0).epsilon(0.02));
    CHECK(r.max_overlap == doctest::Approx(1.0).epsilon(0.02));
    CHECK(r.restitution == doctest::Approx(1.0).epsilon(1e-3));
  }
}

TEST_CASE("restitution: measured e within 3 % of the input for e = 0.2 .. 0.9 at dt = 1 % of t_c") {
  for (bool wall : {true, false})
    for (double e : {0.2, 0.3, 0.5, 0.7, 0.9}) {
      PairParams p;
      p.restitution = e;
      const Impact r = impact(p, wall, 0.5, 0.01);
      CHECK_MESSAGE(r.restitution == doctest::Approx(e).epsilon(0.03),
                    fmt::format("{} e_in {} e_out {:.4f}", wall ? "wall" : "sphere", e, r.restitution));
    }
  // How the error grows at coarser steps (printed so a user can choose Δt).
  const double m = glass.density * 4.0 / 3.0 * M_PI * R * R * R;
  const double tc = hertz_impact_duration(m, 0.5, effective_youngs_modulus(glass, glass), R);
  const double tr = rayleigh_time(R, glass);
  std::string table = fmt::format("restitution error vs time step (sphere-wall, v = 0.5 m/s, t_c = {:.3g} s, "
                                  "T_R = {:.3g} s; 20% T_R = {:.1f}% t_c)\n  e_in ", tc, tr, 20 * tr / tc);
  const double fracs[] = {0.01, 0.02, 0.05, 0.1, 0.2 * tr / tc};
  for (double f : fracs) table += fmt::format("  dt={:5.2f}%tc", 100 * f);
  for (double e : {0.15, 0.2, 0.5, 0.9}) {
    table += fmt::format("\n  {:4.2f} ", e);
    for (double f : fracs) {
      PairParams p;
      p.restitution = e;
      table += fmt::format("  {:+10.2f}% ", 100 * (impact(p, true, 0.5, f).restitution - e) / e);
    }
  }
  MESSAGE(table);
}

namespace {
const Material powder{"powder", 3e7, 0.296, 1833};
constexpr double Rp = 0.635e-3, gamma_p = 0.16;
}  // namespace

TEST_CASE("jkr: slow displacement-controlled pull-off follows the law, release at delta_c") {
  for (bool hysteretic : {false, true}) {
    PairParams p;
    p.normal = NormalModel::jkr;
    p.surface_energy = gamma_p;
    p.restitution = 0.5;
    p.jkr_hysteretic = hysteretic;
    System s = make_system(p, powder);
    const double reff = Rp / 2, estar = effective_youngs_modulus(powder, powder);
    const double d0 = jkr::zero_load_overlap(estar, reff, gamma_p);
    const double speed = 1e-4;  // m/s; 1e-10 m per step against a range of ~1e-6 m
    SphereSpec a{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Rp, 0, true};
    SphereSpec b{Vec3(2 * Rp - 2 * d0, 0, 0), Vec3(speed, 0, 0), Vec3::Zero(), Rp, 0, true};
    s.add_sphere(a);
    s.add_sphere(b);
    s.set_time_step(1e-6);
    double fmax = 0, f_zero = NAN, last_active_overlap = NAN, prev_overlap = 2 * d0, prev_f = 0;
    for (int k = 0; k < 40000; ++k) {
      s.step();
      const double overlap = 2 * Rp - s.position(1).x();
      const double f = s.force(0).x();  // tension pulls sphere 0 towards sphere 1 (+x)
      fmax = std::max(fmax, f);
      if (prev_overlap > 0 && overlap <= 0)
        f_zero = prev_f + (f - prev_f) * prev_overlap / (prev_overlap - overlap);
      if (s.contact_count() > 0) last_active_overlap = overlap;
      prev_overlap = overlap;
      prev_f = f;
    }
    const double fc = jkr::pull_off_force(reff, gamma_p);
    const double dc = jkr::critical_overlap(estar, reff, gamma_p);
    MESSAGE(fmt::format("pull-off (hysteretic={}): max tension/3πγR* = {:.5f}; tension at zero overlap/(8/3πγR*) = {:.5f}; "
                        "release overlap/δc = {:.5f}", hysteretic, fmax / fc,
                        -f_zero / jkr::force_at_zero_overlap(reff, gamma_p), last_active_overlap / dc));
    CHECK(fmax / fc == doctest::Approx(1.0).epsilon(0.02));
    CHECK(f_zero / (8.0 / 3.0 * M_PI * gamma_p * reff) == doctest::Approx(1.0).epsilon(0.01));
    CHECK(last_active_overlap / dc == doctest::Approx(1.0).epsilon(0.005));
    CHECK(s.contact_count() == 0);
  }
}

TEST_CASE("jkr: a slow approach is captured and comes to rest at the zero-load overlap") {
  PairParams p;
  p.normal = NormalModel::jkr;
  p.surface_energy = gamma_p;
  p.restitution = 0.3;
  System s = make_system(p, powder);
  const double reff = Rp / 2, estar = effective_youngs_modulus(powder, powder);
  s.add_sphere(SphereSpec{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Rp, 0, true});
  s.add_sphere(SphereSpec{Vec3(2 * Rp + 2e-6, 0, 0), Vec3(-2e-3, 0, 0), Vec3::Zero(), Rp, 0});
  s.set_time_step(0.2 * s.rayleigh_time());
  s.run(60000);
  const double overlap = 2 * Rp - s.position(1).x();
  const double d0 = jkr::zero_load_overlap(estar, reff, gamma_p);
  MESSAGE(fmt::format("captured: rest overlap/δ0 = {:.5f}, |v| = {:.3g} m/s after {:.3g} s",
                      overlap / d0, s.velocity(1).norm(), s.time()));
  CHECK(overlap / d0 == doctest::Approx(1.0).epsilon(0.01));
  CHECK(s.velocity(1).norm() < 1e-5);
}

TEST_CASE("velocity-dependent restitution: e(v) = e·(v/1 m/s)^(−k) at each impact speed, within 3 %") {
  PairParams p;
  p.restitution = 0.6;
  p.restitution_velocity_exponent = 0.2;
  p.static_friction = 0.0;
  for (bool wall : {true, false})
    for (double v : {0.3, 1.0, 3.0}) {
      const Impact r = impact(p, wall, v, 1e-2);
      const double expected = restitution_at_speed(p, v);
      MESSAGE(fmt::format("{} v = {} m/s: e = {:.4f}, e(v) = {:.4f}", wall ? "sphere-wall" : "sphere-sphere", v,
                          r.restitution, expected));
      CHECK(r.restitution == doctest::Approx(expected).epsilon(0.03));
    }
  // The exponent changes the answer: at 3 m/s e(v) is 0.6·3^(−0.2) = 0.48, not 0.6.
  CHECK(restitution_at_speed(p, 3.0) == doctest::Approx(0.6 * std::pow(3.0, -0.2)));
  CHECK(restitution_at_speed(p, 1e-6) == 1.0);  // capped: slow impacts cannot gain energy
}

TEST_CASE("a rigid wall: E* from the particle alone, and the impact of Hertz theory against a rigid plane") {
  const Material rigid = Material::rigid_wall("rigid");
  const double estar = glass.youngs_modulus() / (1 - glass.poisson_ratio * glass.poisson_ratio);  // E/(1 − ν²)
  CHECK(effective_youngs_modulus(glass, rigid) == doctest::Approx(estar).epsilon(1e-14));
  CHECK(effective_shear_modulus(glass, rigid) == doctest::Approx(glass.shear_modulus / (2 - glass.poisson_ratio)).epsilon(1e-14));
  InteractionTable t({glass, rigid});
  PairParams p;
  p.restitution = 1.0;  // no dashpot: Hertz's elastic impact
  t.set_pair(0, 0, p);
  t.set_pair(0, 1, p);
  t.set_pair(1, 1, p);
  SystemOptions o;
  o.gravity = Vec3::Zero();
  System s(std::move(t), o);
  const double v = 0.5, m = glass.density * 4.0 / 3.0 * M_PI * R * R * R;
  const double tc = hertz_impact_duration(m, v, estar, R), dmax_theory = hertz_impact_max_overlap(m, v, estar, R);
  s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 1});
  s.add_sphere(SphereSpec{Vec3(0, 0, R + 0.1 * v * tc), Vec3(0, 0, -v), Vec3::Zero(), R, 0});
  s.set_time_step(2e-3 * tc);
  double dmax = 0, t_in = -1, t_out = -1;
  for (long k = 0; k < 100000 && t_out < 0; ++k) {
    s.step();
    const double d = R - s.position(0).z();
    dmax = std::max(dmax, d);
    if (t_in < 0 && d > 0) t_in = s.time();
    if (t_in >= 0 && d <= 0) t_out = s.time();
  }
  MESSAGE(fmt::format("rigid wall: contact {:.5g} s (Hertz {:.5g}), max overlap {:.5g} m (Hertz {:.5g})", t_out - t_in, tc, dmax, dmax_theory));
  CHECK(t_out - t_in == doctest::Approx(tc).epsilon(0.005));
  CHECK(dmax == doctest::Approx(dmax_theory).epsilon(0.005));
  CHECK(s.velocity(0).z() == doctest::Approx(v).epsilon(1e-3));
  // A wall of the particle's own material is half as stiff (E* halves): 2^(2/5) = 1.32 x longer.
  CHECK(hertz_impact_duration(m, v, effective_youngs_modulus(glass, glass), R) == doctest::Approx(std::pow(2.0, 0.4) * tc));
  // Particles cannot be rigid.
  CHECK_THROWS_WITH_AS(s.add_sphere(SphereSpec{Vec3(0, 0, 0.01), Vec3::Zero(), Vec3::Zero(), R, 1}), doctest::Contains("rigid"),
                       demcal::core::InputError);
}
