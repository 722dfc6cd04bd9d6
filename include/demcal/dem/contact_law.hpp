// Contact law slots as pure kernels: Hertz F = 4/3·E*·√R*·δ^(3/2) [N]; JKR (EDEM form)
// F = 4E*a³/(3R*) − 4√(πγE*a³) with δ = a²/R* − √(4πγa/E*) [N, m]; restitution damping
// F_d = −2√(5/6)·β·√(S·m*)·v with S_n = 2E*a, S_t = 8G*a [N]; Mindlin tangential spring
// F_t = −S_t·δ_t capped at μs·|F_ne + 2F_c|; rolling type A (−μr·|F|·r·ω̂) and type C (Ai 2011);
// optionally e(v) = e·(v/1 m/s)^(−k) from the approach speed at first touch (PairParams).
//
// Notes on the paper (Eq. 4–9) against the JKR literature (Johnson, Kendall & Roberts 1971;
// EDEM's "Hertz–Mindlin with JKR"); the code implements the law as written in the issue:
//  * Eq. 4/5 use R for the contact radius a; Δγ and γ are the same surface energy.
//  * Eq. 6 repeats Eq. 5 with a_c; the release gap is the minimum of δ(a):
//      a_c³ = πγR*²/(4E*),  δc = −3·4^(−2/3)·(π²γ²R*/E*²)^(1/3) ≈ −1.1906·(π²γ²R*/E*²)^(1/3).
//  * Eq. 7 prints a_c = [9πγR*²/(2E*) − (3−2√2)/4]^(1/3): the bracket must multiply, not
//    subtract (EDEM manual: a_c = [9πγR*²/(2E*)·(3/4 − 1/√2)]^(1/3)), and even then it is
//    not the minimum of δ(a): it gives δc ≈ −1.1864·(…)^(1/3), 0.35 % short of the true
//    end of the force curve. We release at the true minimum, where the force is continuous
//    with the unstable branch (F(δc) = −5/3·πγR*).
//  * Eq. 8 prints the pull-off force −3/2·πγR* (JKR's 3/2·πwR* with w the work of
//    adhesion); with EDEM's law above, w = 2γ and the largest tensile force is 3πγR*
//    (reached at a³ = 9πγR*²/(4E*)). The tests check 3πγR*.
//  * Eq. 9 prints G = −E/(2(1+μ)); the sign is stray: G = E/(2(1+ν)).
//  * Zero overlap carries F(0) = −8/3·πγR*; zero load sits at δ0 = 3^(1/3)·(π²γ²R*/E*²)^(1/3).
//
// Conventions (stated once, here):
//  * n points from body j to body i; δ > 0 is overlap; forces are on body i.
//  * The normal force is not clipped at zero: damping may pull at the end of an impact (as in
//    EDEM); this keeps the restitution coefficient exactly e for the Hertz law.
//  * The Coulomb limit uses the elastic normal force: μs·|F_ne + 2F_c| with F_c = 3πγR*
//    (Thornton's convention, as LAMMPS pair granular); for Hertz that is μs·|F_ne|. Type A
//    and type C rolling limits use the same |F_ne + 2F_c|, so a cohesive contact at zero load
//    still resists rolling.
//  * Type A is EDEM's per-body torque τ_i = −μr·|F|·r_i·ω̂_i (r_i: centre to contact point,
//    ω_i: the body's own angular velocity). All of a body's type A contacts oppose the same ω̂_i, so
//    the law returns only their moments M = μr·|F|·r_i and the kick applies the sum implicitly,
//    like Coulomb friction on the spin: ω ← ω*·max(0, 1 − ½Δt·ΣM/(I·|ω*|)) with ω* the spin after
//    the other torques (rolling_friction_kick). A body whose other torques stay below ΣM then
//    stops turning. Taken at the start of the step instead (RollingModel::constant_torque_explicit,
//    capped at I·|ω|/Δt per contact, kept to compare with codes that do so), ω̂ flips every step and
//    the body turns by about ½Δt·T/I each step, a creep whose speed grows with Δt
//    (experiments/test-precision).
//  * Type C (Ai, Chen, Rotter & Ooi 2011): k_r = 2.25·S_n·μr²·R*², spring torque limited to
//    μr·R*·|F|, dashpot C_r = 2ηr√(I_r·k_r) active only below the limit, relative rolling
//    ω_r = (ω_i − ω_j) in the contact plane, I_r = [Σ 1/(I_k + m_k·r_k²)]⁻¹.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "demcal/dem/material.hpp"

namespace demcal::dem {

using Vec3 = Eigen::Vector3d;

// Elastic normal response at one overlap: force (positive repulsive), contact radius, and the
// load used by the friction limits |F_ne + 2F_c|.
struct NormalResponse {
  double force = 0.0;           // [N]
  double contact_radius = 0.0;  // a [m]
  double friction_load = 0.0;   // [N]
};

inline NormalResponse hertz_normal(double overlap, double e_star, double r_eff) {
  const double a = std::sqrt(r_eff * overlap);
  const double f = 4.0 / 3.0 * e_star * a * overlap;
  return {f, a, std::abs(f)};
}

// JKR in scaled variables: a = u²·s_a, δ = (u⁴ − 2u)·s_δ, F = πγR*·(4/3·u⁶ − 4u³), with
// s_a = (πγR*²/E*)^(1/3), s_δ = s_a²/R*. The physical branch is u ≥ u_min = 4^(−1/6).
namespace jkr {
inline constexpr double u_min = 0.79370052598409979;  // 4^(−1/6)
inline constexpr double scaled_gap_min = -1.1905507889761495;  // u_min⁴ − 2u_min = −3·4^(−2/3)

inline double length_scale(double e_star, double r_eff, double gamma) {  // s_δ [m]
  const double pg = std::numbers::pi * gamma / e_star;
  return std::cbrt(pg * pg * r_eff);
}
inline double critical_overlap(double e_star, double r_eff, double gamma) {  // δc < 0 [m]
  return scaled_gap_min * length_scale(e_star, r_eff, gamma);
}
inline double pull_off_force(double r_eff, double gamma) {  // 3πγR* [N], the largest tension
  return 3.0 * std::numbers::pi * gamma * r_eff;
}
inline double force_at_zero_overlap(double r_eff, double gamma) {  // −8/3·πγR* [N]
  return -8.0 / 3.0 * std::numbers::pi * gamma * r_eff;
}
inline double zero_load_overlap(double e_star, double r_eff, double gamma) {  // δ0 > 0 [m]
  return std::cbrt(3.0) * length_scale(e_star, r_eff, gamma);
}
// Solves u⁴ − 2u = D on u ≥ u_min. Newton from the right of the root on a convex function
// converges monotonically; 2^(1/3) + max(D,0)^(1/4) is always right of the root, and so is one
// Newton step from any guess where f' > 0 (convexity), so a warm start `guess` (the last step's
// root) is turned into the closer of the two right-side starts.
inline double solve_scaled(double scaled_overlap, double guess = 0.0) {
  const double d = std::max(scaled_overlap, scaled_gap_min);
  double u = 1.2599210498948732 + (d > 0.0 ? std::sqrt(std::sqrt(d)) : 0.0);
  if (guess > u_min) {
    const double g3 = guess * guess * guess;
    const double fp = 4.0 * g3 - 2.0;
    const double f = g3 * guess - 2.0 * guess - d;
    const double w = f >= 0.0 ? guess : guess - f / fp;
    u = std::min(u, w);
  }
  for (int it = 0; it < 60; ++it) {
    const double u3 = u * u * u;
    const double fp = 4.0 * u3 - 2.0;
    if (fp <= 0.0) break;
    const double du = (u3 * u - 2.0 * u - d) / fp;
    u -= du;
    if (du < 1e-13 * u) break;
  }
  return std::max(u, u_min);
}
// s_delta = length_scale(E*, R*, γ), passed in so hot loops compute the cube root once per
// pair; guess: warm start for the scaled root u (0: none), updated to the new root.
inline NormalResponse normal_scaled(double overlap, double r_eff, double gamma, double s_delta,
                                    double& guess) {
  const double pgr = std::numbers::pi * gamma * r_eff;
  const double u = solve_scaled(overlap / s_delta, guess);
  guess = u;
  const double u3 = u * u * u;
  const double f = pgr * (4.0 / 3.0 * u3 * u3 - 4.0 * u3);
  const double a = u * u * std::sqrt(s_delta * r_eff);  // s_a = √(s_δ·R*)
  return {f, a, std::abs(f + 6.0 * pgr)};
}
inline NormalResponse normal(double overlap, double e_star, double r_eff, double gamma) {
  double guess = 0.0;
  return normal_scaled(overlap, r_eff, gamma, length_scale(e_star, r_eff, gamma), guess);
}
}  // namespace jkr

// Analytic Hertz impact of two bodies closing at speed v [m/s]: largest overlap [m] and
// contact duration [s] (Johnson 1985: t = 2.9432·δmax/v).
inline double hertz_impact_max_overlap(double m_eff, double v, double e_star, double r_eff) {
  return std::pow(15.0 * m_eff * v * v / (16.0 * e_star * std::sqrt(r_eff)), 0.4);
}
inline double hertz_impact_duration(double m_eff, double v, double e_star, double r_eff) {
  return 2.9432 * hertz_impact_max_overlap(m_eff, v, e_star, r_eff) / v;
}

// Rotates a history vector into the plane normal to n, keeping its length (the contact plane
// turns with the bodies; the spring should neither grow nor vanish by that turn).
inline void rotate_into_plane(Vec3& h, const Vec3& n) {
  const double before = h.squaredNorm();
  const double c = n.dot(h);
  h -= c * n;
  // The projection removes x = c²/|h|² of |h|² (n is a unit vector), so the factor restoring the
  // length is √(before/after) = (1 − x)^(−1/2). The plane turns little per step: below x = 2^-54
  // the factor is 1 to within half an ulp, and below 2^-14 its series to x³ is exact to 2^-58,
  // which replaces a square root and a division (the longest latency of a contact) by one division.
  const double c2 = c * c;
  if (c2 <= 0x1p-54 * before) return;
  if (c2 <= 0x1p-14 * before) {
    const double x = c2 / before;
    h *= 1.0 + x * (0.5 + x * (0.375 + x * 0.3125));
  } else {
    const double after = h.squaredNorm();
    if (after > 0.0) h *= std::sqrt(before / after);
  }
}

// Mindlin no-slip spring on the accumulated displacement δ_t (EDEM), with Coulomb cap.
// On slip the spring is reset so that spring + dashpot equal the cap (so unloading is elastic).
// (plain_hertz_spring and plain_hertz_forces in src/dem/system.cpp write this law out per component, for vectorised loops.)
inline Vec3 mindlin_tangential(Vec3& spring, const Vec3& n, const Vec3& v_t, double dt, double s_t,
                               double eta_t, double f_max) {
  rotate_into_plane(spring, n);
  spring += v_t * dt;
  Vec3 f = -s_t * spring - eta_t * v_t;
  const double f2 = f.squaredNorm();
  if (f2 > f_max * f_max) {
    f *= f_max / std::sqrt(f2);
    if (s_t > 0.0) spring = -(f + eta_t * v_t) / s_t;
    else spring.setZero();
  }
  return f;
}

// Type A's moment on one body, μr·|F|·r [N·m], or 0 for a body that cannot turn.
inline double rolling_constant_moment(double mu_r, double load, double lever, double inv_inertia) {
  return inv_inertia == 0.0 ? 0.0 : mu_r * load * lever;
}

// Explicit type A torque on one body [N·m]: opposes the spin at the step's start, capped so that this
// contact alone cannot reverse it within the step.
inline Vec3 rolling_explicit_torque(const Vec3& w, double moment, double inv_inertia, double dt) {
  const double wn = w.norm();
  if (wn == 0.0 || inv_inertia == 0.0) return Vec3::Zero();
  return (-std::min(moment, wn / (inv_inertia * dt)) / wn) * w;
}

// Type A on a sphere's spin after a half-kick h [s] by the other torques: the moments' sum M [N·m]
// slows w* [rad/s] by h·M/I, and a spin it would reverse stops (I = 1/inv_inertia).
inline void rolling_friction_kick(double* w, double moment, double inv_inertia, double h) {
  const double wn = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  const double cut = h * inv_inertia * moment;
  const double keep = cut <= 0.0 ? 1.0 : (wn > cut ? 1.0 - cut / wn : 0.0);
  for (int c = 0; c < 3; ++c) w[c] *= keep;
}

// Type C torque on body i (body j receives the opposite) [N·m].
inline Vec3 rolling_epsd(Vec3& spring_torque, const Vec3& n, const Vec3& w_rel, double dt,
                         double k_r, double c_r, double m_max) {
  const Vec3 w_r = w_rel - n * n.dot(w_rel);
  rotate_into_plane(spring_torque, n);
  spring_torque -= k_r * dt * w_r;
  const double m2 = spring_torque.squaredNorm();
  if (m2 > m_max * m_max) {
    spring_torque *= m_max / std::sqrt(m2);
    return spring_torque;  // fully mobilised: plastic rolling, dashpot off (Ai's f = 0)
  }
  return spring_torque - c_r * w_r;
}

// Per-contact history, kept apart from the parameters.
struct ContactHistory {
  Vec3 tangential = Vec3::Zero();  // accumulated tangential displacement δ_t [m]
  Vec3 rolling = Vec3::Zero();     // type C spring torque [N·m]
  double jkr_root = 0.0;            // last scaled JKR root u (warm start; 0 = none)
  bool touched = false;            // hysteretic JKR: has this contact reached δ ≥ 0?
  // Velocity-dependent restitution: −2√(5/6)·β(e(v_impact)) of this contact, fixed at first touch
  // (negative = not yet set; unused when the pair's restitution does not depend on speed).
  double impact_damping_factor = -1.0;
};

// Geometry and kinematics of one contact. Inverse masses / inertias are 0 for walls, fixed
// or rotation-locked bodies; lever_j is 0 for a wall.
struct ContactInput {
  Vec3 n;            // unit normal from j to i
  double overlap;    // δ [m]
  double r_eff;      // R* [m]
  Vec3 v_rel;        // velocity of i's contact point relative to j's [m/s]
  Vec3 w_i, w_j;     // angular velocities [rad/s]
  double lever_i, lever_j;            // centre to contact point [m]
  double inv_mass_i, inv_mass_j;      // [1/kg]
  double inv_inertia_i, inv_inertia_j;  // [1/(kg·m²)]
  double dt;         // [s]
  // JKR length scale s_δ = (π²γ²R*/E*²)^(1/3) of this pair [m] (jkr::length_scale), a per-pair
  // constant the caller caches; 0 for hertz pairs. The release gap is δc = −1.1906·s_δ.
  double jkr_length = 0.0;
};

struct ContactOutput {
  Vec3 force = Vec3::Zero();         // on i; j receives −force
  Vec3 roll_torque_i = Vec3::Zero();
  Vec3 roll_torque_j = Vec3::Zero();
  double roll_moment_i = 0.0, roll_moment_j = 0.0;  // type A: μr·|F|·r of each body, applied by the kick [N·m]
  double normal_force = 0.0;         // elastic + damping, along n [N]
};

// The composed law: returns false (and clears the history) if the bodies do not interact.
// Always inlined: it is the body of the force loop, and a call per contact cost a third of the step.
[[gnu::always_inline]] inline bool evaluate_contact(const PairConstants& pc, const ContactInput& in, ContactHistory& h,
                             ContactOutput& out) {
  const PairParams& p = pc.params;
  const bool jkr = p.normal == NormalModel::jkr && p.surface_energy > 0.0;
  bool active;
  if (!jkr) {
    active = in.overlap > 0.0;
  } else {
    const double gap = jkr::scaled_gap_min * in.jkr_length;
    if (!p.jkr_hysteretic) active = in.overlap > gap;
    else {
      if (in.overlap >= 0.0) h.touched = true;
      active = h.touched && in.overlap > gap;
    }
  }
  if (!active) {
    h = ContactHistory{};
    return false;
  }
  const NormalResponse nr =
      jkr ? jkr::normal_scaled(in.overlap, in.r_eff, p.surface_energy, in.jkr_length, h.jkr_root)
          : hertz_normal(in.overlap, pc.e_star, in.r_eff);
  const double m_eff = effective_mass_from_inverse(in.inv_mass_i, in.inv_mass_j);
  const double s_n = 2.0 * pc.e_star * nr.contact_radius;
  const double s_t = 8.0 * pc.g_star * nr.contact_radius;
  const double vn = in.v_rel.dot(in.n);
  double damping = pc.damping_factor;
  if (p.restitution_velocity_exponent > 0.0) {
    if (h.impact_damping_factor < 0.0)
      h.impact_damping_factor = restitution_damping_factor(restitution_at_speed(p, std::abs(vn)));
    damping = h.impact_damping_factor;
  }
  const double eta_n = damping * std::sqrt(s_n * m_eff);
  const double fn = nr.force - eta_n * vn;
  const Vec3 v_t = in.v_rel - vn * in.n;
  const double eta_t = eta_n * pc.tangential_damping_ratio;  // √(S_t/S_n) = √(4G*/E*)
  const Vec3 ft = mindlin_tangential(h.tangential, in.n, v_t, in.dt, s_t, eta_t,
                                     p.static_friction * nr.friction_load);
  out.force = fn * in.n + ft;
  out.normal_force = fn;
  switch (p.rolling) {
    case RollingModel::none:
      out.roll_torque_i.setZero();
      out.roll_torque_j.setZero();
      break;
    case RollingModel::constant_torque:
      out.roll_torque_i.setZero();
      out.roll_torque_j.setZero();
      out.roll_moment_i = rolling_constant_moment(p.rolling_friction, nr.friction_load, in.lever_i, in.inv_inertia_i);
      out.roll_moment_j = rolling_constant_moment(p.rolling_friction, nr.friction_load, in.lever_j, in.inv_inertia_j);
      break;
    case RollingModel::constant_torque_explicit:
      out.roll_torque_i = rolling_explicit_torque(
          in.w_i, rolling_constant_moment(p.rolling_friction, nr.friction_load, in.lever_i, in.inv_inertia_i), in.inv_inertia_i, in.dt);
      out.roll_torque_j = rolling_explicit_torque(
          in.w_j, rolling_constant_moment(p.rolling_friction, nr.friction_load, in.lever_j, in.inv_inertia_j), in.inv_inertia_j, in.dt);
      break;
    case RollingModel::epsd: {
      // 1/(I + m r²) from inverses, so locked or fixed bodies contribute 0.
      auto inv_roll = [](double inv_i, double inv_m, double r) {
        const double d = inv_m + r * r * inv_i;
        return d > 0.0 ? inv_i * inv_m / d : 0.0;
      };
      const double inv_ir = inv_roll(in.inv_inertia_i, in.inv_mass_i, in.lever_i) +
                            inv_roll(in.inv_inertia_j, in.inv_mass_j, in.lever_j);
      if (inv_ir == 0.0) {
        out.roll_torque_i.setZero();
        out.roll_torque_j.setZero();
        break;
      }
      const double mu = p.rolling_friction;
      const double k_r = 2.25 * s_n * mu * mu * in.r_eff * in.r_eff;
      const double c_r = 2.0 * p.rolling_damping_ratio * std::sqrt(k_r / inv_ir);
      out.roll_torque_i = rolling_epsd(h.rolling, in.n, in.w_i - in.w_j, in.dt, k_r, c_r,
                                       mu * in.r_eff * nr.friction_load);
      out.roll_torque_j = -out.roll_torque_i;
      break;
    }
  }
  return true;
}

}  // namespace demcal::dem
