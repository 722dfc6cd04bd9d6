// Materials and per-pair interaction parameters of the contact law, with the effective (pair)
// quantities of Hertz–Mindlin: E = 2G(1+ν) [Pa], 1/E* = (1−ν1²)/E1 + (1−ν2²)/E2 [Pa],
// 1/G* = (2−ν1)/G1 + (2−ν2)/G2 [Pa], 1/R* = 1/R1 + 1/R2 [m], m* = m1·m2/(m1+m2) [kg],
// β = ln e / √(ln²e + π²) (damping ratio from the restitution coefficient e).
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace demcal::dem {

// The paper's Table 3 gives shear moduli, so G and ν are the inputs and E is derived.
struct Material {
  std::string name;
  double shear_modulus = 1e7;  // G [Pa]
  double poisson_ratio = 0.3;  // ν [-], in (−1, 0.5)
  double density = 1000.0;     // ρ [kg/m³]

  double youngs_modulus() const { return 2.0 * shear_modulus * (1.0 + poisson_ratio); }
  // A rigid wall material: G = E = ∞, so (1 − ν²)/E = (2 − ν)/G = 0 and a contact's E*, G* come
  // from the particle alone (the standard verification cases' rigid plane). Walls and meshes only.
  bool rigid() const { return shear_modulus == std::numeric_limits<double>::infinity(); }
  static Material rigid_wall(std::string name) { return {std::move(name), std::numeric_limits<double>::infinity(), 0.0, 1.0}; }
};

// Throws core::InputError naming `field` (e.g. "materials[1]") unless G > 0 (finite, or ∞ for a
// rigid material), ν in (−1, 0.5), ρ > 0.
void validate(const Material& m, std::string_view field);

enum class NormalModel { hertz, jkr };
// constant_torque = EDEM's "type A" (−μr·|Fn|·R·ω̂); epsd = Ai et al. 2011 "type C"
// elastic–plastic spring–dashpot.
// constant_torque_explicit: type A from the spin at the step's start (no static state; contact_law.hpp).
enum class RollingModel { none, constant_torque, epsd, constant_torque_explicit };

// Registry of config keywords: one table maps each slot keyword to its enum value.
NormalModel normal_model_from_keyword(std::string_view keyword);      // "hertz" | "jkr"
RollingModel rolling_model_from_keyword(std::string_view keyword);    // "none" | "type_a" | "type_c" | "type_a_explicit"
std::string_view keyword(NormalModel m);
std::string_view keyword(RollingModel m);

// Parameters of one material pair, as the paper calibrates them per pair.
struct PairParams {
  double restitution = 0.5;        // e [-], in (0, 1]
  double static_friction = 0.5;    // μs [-], ≥ 0
  double rolling_friction = 0.0;   // μr [-], ≥ 0 (dimensionless, torque = μr·|Fn|·R)
  double surface_energy = 0.0;     // γ [J/m²], ≥ 0 (used by jkr)
  NormalModel normal = NormalModel::hertz;
  RollingModel rolling = RollingModel::none;
  // false (EDEM): cohesion acts whenever the gap is below δc, on approach too.
  // true: cohesion only after first touch (δ > 0), released when the gap passes δc.
  bool jkr_hysteretic = false;
  double rolling_damping_ratio = 0.3;  // ηr of type C [-], in [0, 1]
  // Velocity-dependent restitution e(v) = min(1, e·(v/v_ref)^(−k)), v the normal approach speed at
  // first touch, v_ref = restitution_reference_speed: viscoelastic solids lose a larger share of
  // their energy in faster impacts (Kuwabara & Kono 1987; Brilliantov et al. 1996 find
  // 1 − e ∝ v^(1/5)). k = 0 (the default) is the constant e of EDEM's Hertz–Mindlin.
  double restitution_velocity_exponent = 0.0;  // k [-], in [0, 2]
};

inline constexpr double restitution_reference_speed = 1.0;  // v_ref [m/s]: e is the restitution at 1 m/s
// e(v) of PairParams::restitution_velocity_exponent [-].
inline double restitution_at_speed(const PairParams& p, double impact_speed) {
  if (p.restitution_velocity_exponent == 0.0 || !(impact_speed > 0.0)) return p.restitution;
  return std::min(1.0, p.restitution * std::pow(impact_speed / restitution_reference_speed, -p.restitution_velocity_exponent));
}

void validate(const PairParams& p, std::string_view field);

// Effective pair quantities. A wall is passed as infinite radius / mass.
double effective_youngs_modulus(const Material& a, const Material& b);
double effective_shear_modulus(const Material& a, const Material& b);
inline double effective_radius(double r1, double r2) {
  if (std::isinf(r2)) return r1;
  if (std::isinf(r1)) return r2;
  return r1 * r2 / (r1 + r2);
}
// From inverse masses so that fixed bodies (inverse mass 0) fall out naturally; two kinematic
// bodies get m* = 0, i.e. no damping between them (nothing to damp).
inline double effective_mass_from_inverse(double inv_m1, double inv_m2) {
  const double s = inv_m1 + inv_m2;
  return s > 0.0 ? 1.0 / s : 0.0;
}
inline double effective_mass(double m1, double m2) {
  return effective_mass_from_inverse(std::isinf(m1) ? 0.0 : 1.0 / m1, std::isinf(m2) ? 0.0 : 1.0 / m2);
}
// β = ln e / √(ln²e + π²) ∈ (−∞, 0]; 0 for e = 1.
double damping_ratio_beta(double restitution);
// −2√(5/6)·β(e) ≥ 0: the normal damping coefficient is this factor times √(S_n·m*).
inline double restitution_damping_factor(double restitution) {
  return -2.0 * std::sqrt(5.0 / 6.0) * damping_ratio_beta(restitution);
}

// Everything a contact kernel needs for one material pair, derived once.
struct PairConstants {
  PairParams params;
  double e_star = 0.0;          // E* [Pa]
  double g_star = 0.0;          // G* [Pa]
  double damping_factor = 0.0;  // −2√(5/6)·β ≥ 0, damping coefficient = factor·√(S·m*)
  double tangential_damping_ratio = 0.0;  // √(S_t/S_n) = √(4G*/E*)
  // JKR critical overlap (negative) δc = −jkr_gap_coefficient · R*^(1/3) [m]; 0 for hertz.
  double jkr_gap_coefficient = 0.0;
};

// Materials plus a symmetric table of pair parameters (every pair must be set before use).
class InteractionTable {
public:
  explicit InteractionTable(std::vector<Material> materials);

  // Sets the pair (i, j) and (j, i); validates the parameters.
  void set_pair(std::size_t i, std::size_t j, const PairParams& p);
  const PairConstants& pair(std::size_t i, std::size_t j) const {
    return pairs_[i * materials_.size() + j];
  }
  bool is_set(std::size_t i, std::size_t j) const { return set_[i * materials_.size() + j]; }
  const Material& material(std::size_t i) const { return materials_.at(i); }
  std::size_t size() const { return materials_.size(); }
  // Largest |δc|·R*^(−1/3) over all jkr pairs, so neighbour ranges can be sized.
  double max_jkr_gap_coefficient() const;

private:
  std::vector<Material> materials_;
  std::vector<PairConstants> pairs_;
  std::vector<char> set_;
};

}  // namespace demcal::dem
