// Gas drag on a sphere: F_D = ½·C_D·ρ_g·A·|u − v|·(u − v) [N] (the paper's Eq. 13), A = π d²/4 [m²],
// Re = ρ_g·|u − v|·d/μ (Eq. 14), C_D(Re) of Eq. 15 (Stokes 24/Re, Allen 10/√Re, Newton 0.44).
//
// Eq. 15 selects the branch by the diameter criterion d ≤ 2.2·[μ²/(ρ(ρs−ρ))]^(1/3), ... which is
// not dimensionally consistent: the textbook criterion is K = d·[gρ(ρs−ρ)/μ²]^(1/3) with bounds
// 4.7, 43.7, 2355, and 2.2, 20.4, 1100 are those bounds divided by g^(1/3) = 2.141 (SI, g = 9.81).
// Both select the regime a particle settles in at its terminal velocity. A particle in general
// motion needs the branch of its own Reynolds number, so the law here switches where neighbouring
// branches meet (24/Re = 10/√Re at Re = 5.76; 10/√Re = 0.44 at Re = 516.5), which keeps C_D
// continuous and gives the same terminal regimes as the paper's criteria. Above Re ≈ 2·10⁵ (the
// drag crisis) 0.44 is kept; seeds and powder in this work stay below Re ≈ 10³.
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <string_view>

namespace demcal::dem {

// Air at 20 °C and 1 atm.
inline constexpr double air_density_20c = 1.205;      // [kg/m³]
inline constexpr double air_viscosity_20c = 1.81e-5;  // [Pa·s]
// What a test's config may set a gas's density [kg/m³] and viscosity [Pa·s] to.
inline constexpr double min_gas_density = 1e-3, max_gas_density = 1e4;
inline constexpr double min_gas_viscosity = 1e-7, max_gas_viscosity = 1;

namespace drag {
inline constexpr double stokes_allen_reynolds = 5.76;   // (24/10)²
inline constexpr double allen_newton_reynolds = 516.5;  // (10/0.44)²

// The paper's Eq. 15 as a function of the particle Reynolds number (Re > 0).
inline double paper_drag_coefficient(double reynolds) {
  if (reynolds <= stokes_allen_reynolds) return 24.0 / reynolds;
  if (reynolds <= allen_newton_reynolds) return 10.0 / std::sqrt(reynolds);
  return 0.44;
}
inline double reynolds_number(double slip_speed, double diameter, double gas_density, double gas_viscosity) {
  return gas_density * slip_speed * diameter / gas_viscosity;
}
}  // namespace drag

// Drag of still or moving air on free-flying bodies. factor multiplies C_D: a shape correction for
// non-spherical bodies (1 for a sphere; a seed's C_D exceeds its volume-equivalent sphere's).
struct AirDrag {
  bool enabled = false;
  double density = air_density_20c;      // ρ_g [kg/m³]
  double viscosity = air_viscosity_20c;  // μ [Pa·s]
  double factor = 1.0;                   // C_D multiplier [-]
  Eigen::Vector3d gas_velocity = Eigen::Vector3d::Zero();  // u [m/s]; zero: still air

  // F_D on a body of volume-equivalent diameter d moving at v [N].
  Eigen::Vector3d force(const Eigen::Vector3d& v, double diameter) const {
    const Eigen::Vector3d slip = gas_velocity - v;
    const double s = slip.norm();
    if (s == 0.0) return Eigen::Vector3d::Zero();
    const double cd = factor * drag::paper_drag_coefficient(drag::reynolds_number(s, diameter, density, viscosity));
    const double area = 0.25 * std::numbers::pi * diameter * diameter;
    return (0.5 * cd * density * area * s) * slip;
  }
};

// Drag laws for gas–particle coupling: one particle's momentum-exchange coefficient K_p [kg/s] with
// F_D = K_p·(u − v) [N], in gas of voidage ε_g (ε_s = 1 − ε_g), Re = ρ_g·|u − v|·d/μ.
//  - paper:             K_p = ½·C_D(Re)·ρ_g·A·|u − v| with Eq. 15's C_D; voidage ignored (dilute).
//  - schiller_naumann:  the same with C_D = 24/Re·(1 + 0.15·Re^0.687) for Re < 1000, else 0.44.
//  - gidaspow (Eq. 16): β [kg/(m³·s)] from Ergun for ε_g ≤ 0.8,
//        β = 150·ε_s²·μ/(ε_g·d²) + 1.75·ε_s·ρ_g·|u − v|/d,
//    and from Wen–Yu for ε_g > 0.8,
//        β = ¾·C_D(ε_g·Re)·ε_s·ε_g·ρ_g·|u − v|/d·ε_g^(−2.65)   (Schiller–Naumann C_D at ε_g·Re),
//    and per particle K_p = V_p·β/ε_s, which for ε_g → 1 is ½·C_D·ρ_g·A·|u − v| (Eq. 13). The paper
//    prints the Wen–Yu factor as ε_s^(−2.65) and calls β a force; Gidaspow (1994) and Wen & Yu (1966)
//    have ε_g^(−2.65) (ε_s^(−2.65) would make the drag infinite in dilute flow). The switch at
//    ε_g = 0.8 is discontinuous, as published.
// Shape (volume-equivalent diameter d, sphericity ψ = surface of the equal-volume sphere / surface):
//  - haider_levenspiel (1989): C_D = 24/Re·(1 + b₁·Re^b₂) + b₃·Re/(b₄ + Re),
//        b₁ = exp(2.3288 − 6.4581ψ + 2.4486ψ²), b₂ = 0.0964 + 0.5565ψ,
//        b₃ = exp(4.905 − 13.8944ψ + 18.4222ψ² − 10.2599ψ³), b₄ = exp(1.4681 + 12.2584ψ − 20.7322ψ² + 15.8855ψ³);
//    It replaces the sphere's C_D in the chosen correlation; Ergun's branch uses ψ·d. (Ganser's 1993
//    correlation is not offered: its constants could not be checked against the source here.)
// Coarse graining (Sakai & Koshizuka 2009): a parcel of diameter d stands for h³ particles of
// diameter d/h at the same slip and voidage, so K_p(d; h) = h³·K_p(d/h). Its mass is h³ times the
// original's, so its suspension velocity is the original particle's, not that of a particle of
// diameter d (contact forces scale as h², Table 2; drag per parcel must not).
enum class DragCorrelation { paper, schiller_naumann, gidaspow };
enum class ShapeCorrection { none, haider_levenspiel };

namespace drag {
inline constexpr double gidaspow_dense_voidage = 0.8;  // Ergun below, Wen–Yu above
double schiller_naumann_coefficient(double reynolds);
double haider_levenspiel_coefficient(double reynolds, double sphericity);
}  // namespace drag

struct DragLaw {
  DragCorrelation correlation = DragCorrelation::gidaspow;
  ShapeCorrection shape = ShapeCorrection::none;
  double sphericity = 1.0;                // ψ in (0, 1]
  double density = air_density_20c;       // ρ_g [kg/m³]
  double viscosity = air_viscosity_20c;   // μ [Pa·s]

  // Single-particle C_D(Re) of this law's correlation and shape (Re > 0).
  double single_particle_coefficient(double reynolds) const;
  // K_p [kg/s] for volume-equivalent diameter d [m], slip speed s ≥ 0 [m/s], voidage ε_g in (0, 1],
  // coarse-grain factor h ≥ 1. At s = 0 the limit (Stokes, 3πμd, or Ergun's viscous term) is returned.
  double coefficient(double slip_speed, double diameter, double voidage, double coarse_grain = 1.0) const;
  Eigen::Vector3d force(const Eigen::Vector3d& slip, double diameter, double voidage, double coarse_grain = 1.0) const {
    return coefficient(slip.norm(), diameter, voidage, coarse_grain) * slip;
  }
};
std::string_view keyword(DragCorrelation c);
std::string_view keyword(ShapeCorrection s);
DragCorrelation drag_correlation_from_keyword(std::string_view kw, std::string_view field);  // paper|schiller_naumann|gidaspow
ShapeCorrection shape_correction_from_keyword(std::string_view kw, std::string_view field);  // none|haider_levenspiel

// Terminal (suspension) speed of one particle or parcel in still, particle-free gas [m/s]: the root of
// K_p(v)·v = (ρ_s − ρ_g)·V·g with V the parcel's volume; the gas speed at which it hovers in a tube.
double terminal_velocity(const DragLaw& law, double diameter, double particle_density, double coarse_grain = 1.0,
                         double g = 9.81);
// Throws core::InputError naming `field` unless density > 0, viscosity > 0 and 0 < ψ ≤ 1.
void validate(const DragLaw& law, std::string_view field);

// Terminal settling speed of a sphere under this law in still gas [m/s]: the root of
// ½·C_D(Re(v))·ρ_g·A·v² = (ρ_s − ρ_g)·V·g, found by bisection (C_D·v² rises monotonically with v).
double terminal_velocity(const AirDrag& air, double diameter, double particle_density, double g = 9.81);

// Throws core::InputError naming `field` unless density > 0, viscosity > 0 and factor in (0, 100].
void validate(const AirDrag& air, std::string_view field);

}  // namespace demcal::dem
