// The gas solver's k–ε part: inlet values, the eddy and wall viscosities, and one explicit step of
// the k and ε transport equations (k_epsilon.hpp).
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "demcal/core/error.hpp"
#include "demcal/dem/gas_flow.hpp"
#include "demcal/dem/system.hpp"

namespace demcal::dem {

using core::InputError;

namespace {
// Floors that keep k and ε positive through round-off; far below any flow's values.
constexpr double k_floor = 1e-14;           // [m²/s²]
constexpr double dissipation_floor = 1e-14; // [m²/s³]
// μ_t/μ is capped as Fluent caps its turbulent viscosity ratio.
constexpr double max_viscosity_ratio = 1e5;
}  // namespace

const char* keyword(GasTurbulence model) { return model == GasTurbulence::k_epsilon ? "k-epsilon" : "laminar"; }
const char* keyword(ParticleTurbulence terms) { return terms == ParticleTurbulence::chen_wood ? "chen-wood" : "none"; }

GasTurbulence gas_turbulence_from(std::string_view text, std::string_view field) {
  if (text == "laminar") return GasTurbulence::laminar;
  if (text == "k-epsilon") return GasTurbulence::k_epsilon;
  throw InputError(std::string(field), fmt::format("must be \"laminar\" or \"k-epsilon\", got \"{}\"", text));
}

ParticleTurbulence particle_turbulence_from(std::string_view text, std::string_view field) {
  if (text == "none") return ParticleTurbulence::none;
  if (text == "chen-wood") return ParticleTurbulence::chen_wood;
  throw InputError(std::string(field), fmt::format("must be \"none\" or \"chen-wood\", got \"{}\"", text));
}

void GasFlow::set_turbulence(double k, double epsilon) {
  if (!turbulent()) throw InputError("gas.turbulence.model", "set_turbulence needs the k-epsilon model");
  if (!(std::isfinite(k) && k > 0.0)) throw InputError("gas.turbulence.k", fmt::format("must be a positive energy [m²/s²], got {}", k));
  if (!(std::isfinite(epsilon) && epsilon > 0.0))
    throw InputError("gas.turbulence.epsilon", fmt::format("must be a positive dissipation rate [m²/s³], got {}", epsilon));
  require_classified();
  k_.assign(voidage_.size(), k);
  dissipation_.assign(voidage_.size(), epsilon);
  turbulence_set_ = true;
  refresh_viscosity();
}

void GasFlow::initialise_turbulence() {
  const TurbulenceOptions& t = options_.turbulence;
  long first_inlet = -1;
  for (int id = 0; id < 6; ++id) {
    if (boundary_[id].kind != GasBoundaryKind::inlet) continue;
    if (!(t.inlet_length_scale > 0.0))
      throw InputError("gas.turbulence.inlet_length_scale",
                       fmt::format("must be a positive length [m] when k–ε runs with an inlet, got {}", t.inlet_length_scale));
    inlet_k_[id] = std::max(k_floor, k_epsilon::inlet_k(t.inlet_intensity, boundary_[id].velocity.norm()));
    inlet_dissipation_[id] = std::max(dissipation_floor, k_epsilon::inlet_epsilon(inlet_k_[id], t.inlet_length_scale));
    if (first_inlet < 0) first_inlet = id;
  }
  if (!turbulence_set_ && first_inlet >= 0) {
    k_.assign(voidage_.size(), inlet_k_[first_inlet]);
    dissipation_.assign(voidage_.size(), inlet_dissipation_[first_inlet]);
  }
  if (!k_.empty()) refresh_viscosity();
}

void GasFlow::refresh_viscosity() {
  const double rho = options_.density, mu = options_.viscosity, wall_distance = 0.5 * grid_.cell_size;
  max_mu_eff_ = mu;
  for (std::size_t c = 0; c < voidage_.size(); ++c) {
    if (solid_[c]) continue;
    const double mu_t = std::min(k_epsilon::eddy_viscosity(rho, k_[c], dissipation_[c]), max_viscosity_ratio * mu);
    mu_eff_[c] = mu + mu_t;
    mu_wall_[c] = wall_sides_[c] ? k_epsilon::wall_viscosity(rho, mu, k_[c], wall_distance) : mu_eff_[c];
    max_mu_eff_ = std::max({max_mu_eff_, mu_eff_[c], mu_wall_[c]});
  }
}

double GasFlow::ghost_cell_velocity(std::size_t c, int a, int b, int side) const {
  const std::size_t f = cell_face(c, b, side);
  const double own = 0.5 * (u_[a][cell_face(c, a, -1)] + u_[a][cell_face(c, a, 1)]);
  switch (face_type_[b][f]) {
    case FaceType::free: {
      const auto nb = static_cast<std::size_t>(neighbour_cell(c, b, side));
      return 0.5 * (u_[a][cell_face(nb, a, -1)] + u_[a][cell_face(nb, a, 1)]);
    }
    case FaceType::inlet: return 2.0 * boundary_[2 * b + (side > 0 ? 1 : 0)].velocity[a] - own;
    case FaceType::outlet: return own;
    default: return -own;  // no slip half a cell away
  }
}

double GasFlow::production(std::size_t c) const {
  const double h = grid_.cell_size;
  double g[3][3];  // g[a][b] = ∂u_a/∂x_b
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      g[a][b] = a == b ? (u_[a][cell_face(c, a, 1)] - u_[a][cell_face(c, a, -1)]) / h
                       : (ghost_cell_velocity(c, a, b, 1) - ghost_cell_velocity(c, a, b, -1)) / (2.0 * h);
  double strain = 0.0;  // 2 S:S
  for (int a = 0; a < 3; ++a) {
    strain += 2.0 * g[a][a] * g[a][a];
    for (int b = a + 1; b < 3; ++b) strain += (g[a][b] + g[b][a]) * (g[a][b] + g[b][a]);
  }
  return (mu_eff_[c] - options_.viscosity) * strain;
}

double GasFlow::wall_cell_production(std::size_t c) const {
  const double wall_distance = 0.5 * grid_.cell_size;
  const Vec3 u = cell_velocity(c);
  double total = 0.0;
  for (int a = 0; a < 3; ++a)
    for (int side : {0, 1}) {
      if (!(wall_sides_[c] & (1u << (2 * a + side)))) continue;
      Vec3 tangential = u;
      tangential[a] = 0.0;
      const double shear = mu_wall_[c] * tangential.norm() / wall_distance;
      total += k_epsilon::wall_production(options_.density, options_.viscosity, k_[c], wall_distance, shear);
    }
  return total;
}

void GasFlow::update_turbulence(double dt) {
  const double rho = options_.density, mu = options_.viscosity, h = grid_.cell_size, area = h * h, volume = h * h * h;
  const bool particle_terms = options_.turbulence.particle_terms == ParticleTurbulence::chen_wood;
  std::vector<double> k_new(k_.size()), e_new(dissipation_.size());
  for (std::size_t c = 0; c < voidage_.size(); ++c) {
    if (solid_[c]) {
      k_new[c] = k_[c];
      e_new[c] = dissipation_[c];
      continue;
    }
    const double mu_t = mu_eff_[c] - mu;
    double rhs_k = previous_voidage_[c] * rho * volume * k_[c];
    double rhs_e = previous_voidage_[c] * rho * volume * dissipation_[c];
    for (int a = 0; a < 3; ++a)
      for (int side : {-1, 1}) {
        const std::size_t f = cell_face(c, a, side);
        const FaceType t = face_type_[a][f];
        if (t != FaceType::free && t != FaceType::inlet && t != FaceType::outlet) continue;  // walls: no flux
        const double eps_f = face_voidage(a, f);
        const double flux = side * rho * eps_f * u_[a][f] * area;  // outward mass flux [kg/s]
        double k_out = k_[c], e_out = dissipation_[c], mu_t_face = mu_t, distance = h;
        if (t == FaceType::free) {
          const auto nb = static_cast<std::size_t>(neighbour_cell(c, a, side));
          k_out = k_[nb];
          e_out = dissipation_[nb];
          mu_t_face = 0.5 * (mu_t + mu_eff_[nb] - mu);
        } else if (t == FaceType::inlet) {
          const int id = 2 * a + (side > 0 ? 1 : 0);
          k_out = inlet_k_[id];
          e_out = inlet_dissipation_[id];
          distance = 0.5 * h;
        }
        const bool outflow = flux > 0.0;
        rhs_k -= dt * flux * (outflow ? k_[c] : k_out);
        rhs_e -= dt * flux * (outflow ? dissipation_[c] : e_out);
        if (t == FaceType::outlet) continue;  // zero gradient: no diffusion
        rhs_k += dt * eps_f * (mu + mu_t_face / k_epsilon::sigma_k) * (k_out - k_[c]) * area / distance;
        rhs_e += dt * eps_f * (mu + mu_t_face / k_epsilon::sigma_epsilon) * (e_out - dissipation_[c]) * area / distance;
      }
    const double alpha = voidage_[c];
    const double generation = wall_sides_[c] ? wall_cell_production(c) : production(c);
    const double rate = dissipation_[c] / k_[c];  // 1/s
    const double damping = particle_terms ? 2.0 * exchange_k_[c] : 0.0;
    k_new[c] = (rhs_k + dt * volume * alpha * generation) / (alpha * rho * volume + dt * volume * (alpha * rho * rate + damping));
    e_new[c] = (rhs_e + dt * volume * alpha * k_epsilon::c1 * rate * generation) /
               (alpha * rho * volume + dt * volume * (alpha * k_epsilon::c2 * rho * rate + damping));
    k_new[c] = std::max(k_floor, k_new[c]);
    e_new[c] = std::max(dissipation_floor, wall_sides_[c] ? k_epsilon::wall_epsilon(k_new[c], 0.5 * h) : e_new[c]);
    if (!std::isfinite(k_new[c]) || !std::isfinite(e_new[c]))
      throw InstabilityError(fmt::format("gas.turbulence: k or ε in cell {} is not finite at t = {} s", c, time_));
  }
  k_ = std::move(k_new);
  dissipation_ = std::move(e_new);
  refresh_viscosity();
}

}  // namespace demcal::dem
