#include "demcal/lab/pot_flow_test.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <numbers>

#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/dem/gas_flow.hpp"

namespace demcal::lab {

using Vec3 = Eigen::Vector3d;
using json = nlohmann::json;

namespace {
constexpr double pressure_plane_offset = 2.5e-3;  // [m] from the distributor and the screen
constexpr double centre_step = 2.5e-3, radial_step = 1e-3;  // [m]
constexpr int chunks = 100;  // advance() calls per run: the averaging's and the progress line's grain
constexpr double reported_heights[3] = {0.060, 0.140, 0.180};  // [m] above the distributor

struct Averaged {
  std::vector<Vec3> velocity;
  std::vector<double> k;
};

// The time-averaged field at x (trilinear over the fluid cells around it), or nothing outside the gas.
bool sample(const dem::GasFlow& gas, const Averaged& mean, const Vec3& x, Vec3& u, double& k) {
  const dem::CellStencil st = gas.stencil(x);
  if (st.count == 0) return false;
  u = Vec3::Zero();
  k = 0;
  for (int e = 0; e < st.count; ++e) {
    u += st.entries[e].weight * mean.velocity[st.entries[e].cell];
    k += st.entries[e].weight * mean.k[st.entries[e].cell];
  }
  return true;
}

// A radial line at height z: u_z, u_r and k averaged over the rays ±x, ±y, from the axis to the wall.
json radial_line(const dem::GasFlow& gas, const Averaged& mean, const CoatingPot& pot, double z) {
  json r_mm = json::array(), uz = json::array(), ur = json::array(), kk = json::array();
  const double wall = pot.radius_at(z);
  for (int i = 0; i * radial_step <= wall + 1e-12; ++i) {
    const double r = i * radial_step;
    Vec3 sum_u = Vec3::Zero();
    double sum_r = 0, sum_k = 0;
    int n = 0;
    for (int ray = 0; ray < 4; ++ray) {
      const double angle = ray * std::numbers::pi / 2;
      const Vec3 dir(std::cos(angle), std::sin(angle), 0);
      Vec3 u;
      double k;
      if (!sample(gas, mean, Vec3(0, 0, z) + r * dir, u, k)) continue;
      sum_u += u;
      sum_r += u.dot(dir);
      sum_k += k;
      ++n;
    }
    r_mm.push_back(r * 1e3);
    uz.push_back(n ? json(sum_u.z() / n) : json());
    ur.push_back(n ? json(sum_r / n) : json());
    kk.push_back(n ? json(sum_k / n) : json());
  }
  return json{{"z_mm", (z - pot.bottom()) * 1e3}, {"r_mm", r_mm}, {"u_z", uz}, {"u_r", ur}, {"k", kk}};
}
}  // namespace

PotFlowTest::PotFlowTest(PotFlowConfig c) : config_(std::move(c)) {
  if (config_.pot.profile.size() < 2) throw core::InputError("pot-flow.geometry", "is required: a coating-pot file or object");
  core::require_in_range("pot-flow.inlet_velocity", config_.inlet_velocity, 0.1, 50.0);
}

Responses PotFlowTest::evaluate(const core::ParameterSet&, const std::vector<double>&, const RunOptions& o) const {
  const auto clock = std::chrono::steady_clock::now();
  const CoatingPot& pot = config_.pot;
  const double u_in = config_.inlet_velocity, height = pot.top() - pot.bottom();
  dem::GasFlow gas = make_pot_gas(pot, u_in, config_.gas);
  const double duration = config_.flow_through_times * height / u_in, chunk = duration / chunks;
  const int averaged_chunks = std::max(1, static_cast<int>(std::lround(config_.average_fraction * chunks)));
  Averaged mean{std::vector<Vec3>(gas.cell_count(), Vec3::Zero()), std::vector<double>(gas.cell_count(), 0.0)};
  double pressure_drop = 0;
  for (int i = 0; i < chunks; ++i) {
    gas.advance(chunk);
    if (i >= chunks - averaged_chunks) {
      for (std::size_t c = 0; c < gas.cell_count(); ++c) {
        mean.velocity[c] += gas.mean_cell_velocity_of_last_advance(c) / averaged_chunks;
        mean.k[c] += gas.turbulent_kinetic_energy(c) / averaged_chunks;
      }
      pressure_drop += gas.pressure_drop(2, pot.bottom() + pressure_plane_offset, pot.top() - pressure_plane_offset) / averaged_chunks;
    }
    if (config_.progress && (i + 1) % 10 == 0)
      std::fprintf(stderr, "demcal: pot-flow %.3g m/s: %d %% (t = %.3f s, %ld gas steps)\n", u_in, i + 1, gas.time(), gas.steps());
  }

  json centre{{"z_mm", json::array()}, {"u_z", json::array()}, {"u_r", json::array()}, {"k", json::array()}};
  for (int i = 0; pot.bottom() + i * centre_step <= pot.top() + 1e-12; ++i) {
    const double z = pot.bottom() + i * centre_step;
    Vec3 u;
    double k;
    const bool inside = sample(gas, mean, Vec3(0, 0, z), u, k);
    centre["z_mm"].push_back((z - pot.bottom()) * 1e3);
    centre["u_z"].push_back(inside ? json(u.z()) : json());
    centre["u_r"].push_back(inside ? json(0.0) : json());
    centre["k"].push_back(inside ? json(k) : json());
  }
  Responses out;
  out.values.push_back({"pressure_drop", pressure_drop, "Pa"});
  json& d = out.diagnostics;
  for (double z : reported_heights) {
    Vec3 u;
    double k;
    if (!sample(gas, mean, Vec3(0, 0, pot.bottom() + z), u, k))
      throw core::InputError("pot-flow.geometry", fmt::format("the pot has no gas at {} mm on its axis", z * 1e3));
    out.values.push_back({fmt::format("centre_velocity_z{:03.0f}", z * 1e3), u.z(), "m/s"});
    d[fmt::format("radial_z{:03.0f}", z * 1e3)] = radial_line(gas, mean, pot, pot.bottom() + z);
  }
  d["centre"] = centre;
  d["seed"] = o.seed;
  d["inlet_velocity_m_per_s"] = u_in;
  d["gas"] = describe(config_.gas, pot);
  d["gas_cells"] = gas.cell_count();
  d["gas_steps"] = gas.steps();
  d["pressure_factorizations"] = gas.pressure_factorizations();
  d["simulated_time_s"] = duration;
  d["averaged_over_s"] = chunk * averaged_chunks;
  d["pot"] = pot.name;
  d["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  return out;
}

void from_json(const json& j, PotFlowConfig& c) {
  if (!j.is_object()) throw core::InputError("pot-flow", "must be a JSON object");
  json numbers = j;
  if (j.contains("geometry")) {
    const json& g = j["geometry"];
    c.pot = g.is_string() ? read_coating_pot(g.get<std::string>()) : coating_pot_from_json(g);
    numbers.erase("geometry");
  }
  if (j.contains("progress")) {
    c.progress = core::get_as<bool>(j["progress"], "pot-flow.progress");
    numbers.erase("progress");
  }
  read_pot_gas_keys(j, numbers, "pot-flow", c.gas);
  core::read_number_fields(numbers, "pot-flow",
                           {{"inlet_velocity", &c.inlet_velocity, 0.1, 50, 1},
                            {"flow_through_times", &c.flow_through_times, 0.1, 100, 1},
                            {"average_fraction", &c.average_fraction, 0.01, 1, 1}});
}

}  // namespace demcal::lab
