#include "demcal/lab/virtual_test.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "demcal/core/error.hpp"

namespace demcal::lab {

using core::InputError;
using nlohmann::json;

const Response& Responses::get(const std::string& name) const {
  for (const auto& r : values)
    if (r.name == name) return r;
  std::string known;
  for (const auto& r : values) known += (known.empty() ? "" : ", ") + r.name;
  throw InputError("responses." + name, "no such response; the run returned: " + (known.empty() ? "none" : known));
}

const std::vector<std::string>& run_profiles() {
  static const std::vector<std::string> profiles{"quick", "paper"};
  return profiles;
}

void RunOptions::validate() const {
  const auto& p = run_profiles();
  if (std::find(p.begin(), p.end(), profile) == p.end())
    throw InputError("profile", fmt::format("'{}' is not a profile; allowed: quick, paper", profile));
  if (!(max_particle_steps >= 1 && max_particle_steps <= 1e18))
    throw InputError("max_particle_steps", fmt::format("{} must be in [1, 1e18]", max_particle_steps));
}

void require_affordable(const std::string& what, double simulated_time, double time_step, double particles, double limit,
                        const std::string& field) {
  const double steps = simulated_time / time_step, work = steps * particles;
  if (work <= limit) return;  // a NaN estimate (0/0) is refused too
  throw InputError(field, fmt::format("the {} run would take up to {:.3g} steps of {:.3g} s for {:.4g} s simulated, with {:.0f} particles: "
                                      "{:.3g} particle-steps, above the limit {:.3g} (about {:.2g} h on one core). The materials' shear "
                                      "moduli and densities set the time step, the settings the simulated time and the particle count; "
                                      "raise the limit with --max-particle-steps if the run is meant",
                                      what, steps, time_step, simulated_time, particles, work, limit,
                                      limit / particle_steps_per_core_second / 3600));
}

std::vector<double> factor_values(const core::ParameterSet& params, const std::vector<std::string>& names) {
  std::vector<double> values;
  values.reserve(names.size());
  for (const auto& n : names) {
    bool found = false;
    for (const auto& p : params.parameters)
      if (p.name == n) {
        values.push_back(p.value);
        found = true;
        break;
      }
    if (!found) throw InputError("parameters." + n, "is required by the virtual test but missing from the parameter set");
  }
  return values;
}

Responses VirtualTest::run(const core::ParameterSet& params, const RunOptions& options) const {
  options.validate();
  const auto values = factor_values(params, factors());
  Responses out = evaluate(params, values, options);
  for (const auto& name : responses()) {
    const Response& r = out.get(name);
    if (!std::isfinite(r.value))
      throw InputError("responses." + name, fmt::format("test '{}' returned a non-finite value", this->name()));
  }
  return out;
}

void to_json(json& j, const Response& r) { j = json{{"name", r.name}, {"value", r.value}, {"unit", r.unit}}; }

void to_json(json& j, const Responses& r) {
  j = json{{"values", json::array()}, {"diagnostics", r.diagnostics}};
  for (const auto& v : r.values) j["values"].push_back(v);
}

void to_json(json& j, const RunOptions& o) {
  j = json{{"profile", o.profile}, {"seed", o.seed}, {"vtk_dir", o.vtk_dir}};
}

void from_json(const json& j, RunOptions& o) {
  if (!j.is_object()) throw InputError("run_options", "must be a JSON object");
  RunOptions r;
  for (const auto& [key, value] : j.items()) {
    try {
      if (key == "profile") r.profile = value.get<std::string>();
      else if (key == "seed") {
        if (!value.is_number_integer() || (!value.is_number_unsigned() && value.get<std::int64_t>() < 0))
          throw InputError("run_options.seed", "must be an integer in [0, 2^64 - 1]");
        r.seed = value.get<std::uint64_t>();
      }
      else if (key == "vtk_dir") r.vtk_dir = value.get<std::string>();
      else throw InputError("run_options." + key, "unknown key; allowed keys: profile, seed, vtk_dir");
    } catch (const json::exception&) {
      throw InputError("run_options." + key, fmt::format("has the wrong type ({})", value.type_name()));
    }
  }
  r.validate();
  o = std::move(r);
}

}  // namespace demcal::lab
