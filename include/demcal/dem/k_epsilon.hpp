// The standard k–ε turbulence model (Launder & Spalding 1974) for the volume-averaged gas, its
// standard wall functions and its inlet conditions:
//   ∂(αρk)/∂t + ∇·(αρuk) = ∇·(α(μ + μ_t/σ_k)∇k) + α(G_k − ρε) + S_k                   [W/m³]
//   ∂(αρε)/∂t + ∇·(αρuε) = ∇·(α(μ + μ_t/σ_ε)∇ε) + α(ε/k)(C₁G_k − C₂ρε) + S_ε          [W/(m³·s)]
//   μ_t = ρ C_μ k²/ε [Pa·s],  G_k = μ_t · 2 S:S,  S = ½(∇u + ∇uᵀ) [1/s]
// α voidage [-], k turbulent kinetic energy [m²/s²], ε its dissipation rate [m²/s³]; constants
// C_μ 0.09, C₁ 1.44, C₂ 1.92, σ_k 1.0, σ_ε 1.3.
//
// Wall functions (Launder & Spalding), in a cell whose centre lies y_P from a wall [m]:
//   u* = C_μ^¼ k_P^½,  y* = ρ u* y_P/μ;  τ_w = ρ κ u* U_P / ln(E y*) for y* > 11.225, else μ U_P/y_P,
//   G_k = τ_w²/(κ ρ u* y_P),  ε_P = C_μ^¾ k_P^{3/2}/(κ y_P),  no flux of k through the wall;
// κ 0.4187, E 9.793 (the constants Fluent and the paper's model use).
//
// Particle terms: Chen & Wood (1985), S_k = −2Kk and S_ε = −2Kε with K the momentum-exchange
// coefficient [kg/(m³·s)] — their form in the limit τ_p ≫ k/ε, which holds here (seeds and parcels
// relax in u_t/g ≈ 0.1–0.6 s, the pot's eddies turn over in 0.01–0.1 s): heavy particles do not
// follow the eddies, so drag damps the gas's fluctuations. Off (S = 0) is the paper's
// Fluent–EDEM coupling, which carries no turbulence modulation unless one is enabled.
//
// Inlet: k = 3/2 (I U)², ε = C_μ^¾ k^{3/2}/ℓ for intensity I [-] and length scale ℓ [m].
#pragma once
#include <algorithm>
#include <cmath>
#include <string_view>

namespace demcal::dem {

namespace k_epsilon {
inline constexpr double c_mu = 0.09;
inline constexpr double c1 = 1.44;
inline constexpr double c2 = 1.92;
inline constexpr double sigma_k = 1.0;
inline constexpr double sigma_epsilon = 1.3;
inline constexpr double kappa = 0.4187;
inline constexpr double wall_e = 9.793;
inline constexpr double log_layer_start = 11.225;  // y* where the linear and log laws meet

inline double eddy_viscosity(double density, double k, double epsilon) { return density * c_mu * k * k / epsilon; }
inline double inlet_k(double intensity, double speed) { return 1.5 * (intensity * speed) * (intensity * speed); }
inline double inlet_epsilon(double k, double length_scale) { return std::pow(c_mu, 0.75) * std::pow(k, 1.5) / length_scale; }

// Friction velocity of the wall functions from the near-wall k [m/s].
inline double wall_friction_velocity(double k) { return std::pow(c_mu, 0.25) * std::sqrt(std::max(k, 0.0)); }
// The viscosity μ_w that turns the wall-function shear into τ_w = μ_w·U_P/y_P, so the wall enters
// the momentum equation as a no-slip wall with this viscosity [Pa·s].
inline double wall_viscosity(double density, double viscosity, double k, double wall_distance) {
  const double u_star = wall_friction_velocity(k);
  const double y_star = density * u_star * wall_distance / viscosity;
  if (y_star <= log_layer_start) return viscosity;
  return density * kappa * u_star * wall_distance / std::log(wall_e * y_star);
}
inline double wall_epsilon(double k, double wall_distance) {
  return std::pow(c_mu, 0.75) * std::pow(std::max(k, 0.0), 1.5) / (kappa * wall_distance);
}
// Production in the wall cell from the wall shear τ_w [Pa]; 0 in the viscous sublayer.
inline double wall_production(double density, double viscosity, double k, double wall_distance, double shear) {
  const double u_star = wall_friction_velocity(k);
  if (density * u_star * wall_distance / viscosity <= log_layer_start || u_star <= 0.0) return 0.0;
  return shear * shear / (kappa * density * u_star * wall_distance);
}

// Homogeneous decay without production, dk/dt = −ε, dε/dt = −C₂ε²/k, solved exactly:
//   k(t) = k₀ (1 + t/T)^(−n),  n = 1/(C₂ − 1),  T = n k₀/ε₀.
inline double decay_k(double k0, double epsilon0, double t) {
  const double n = 1.0 / (c2 - 1.0), period = n * k0 / epsilon0;
  return k0 * std::pow(1.0 + t / period, -n);
}
}  // namespace k_epsilon

enum class GasTurbulence { laminar, k_epsilon };
enum class ParticleTurbulence { none, chen_wood };

struct TurbulenceOptions {
  GasTurbulence model = GasTurbulence::laminar;
  ParticleTurbulence particle_terms = ParticleTurbulence::none;
  double inlet_intensity = 0.05;    // I [-]
  double inlet_length_scale = 0.0;  // ℓ [m]; must be set (> 0) when k–ε runs with an inlet
};

const char* keyword(GasTurbulence model);
const char* keyword(ParticleTurbulence terms);
// Parsers for config files; InputError naming `field` and the allowed keywords.
GasTurbulence gas_turbulence_from(std::string_view text, std::string_view field);
ParticleTurbulence particle_turbulence_from(std::string_view text, std::string_view field);

}  // namespace demcal::dem
