// The interface of a virtual lab test: parameters in, named responses with units and diagnostics out.
// y = f(θ; options), θ the core::ParameterSet entries named by factors(), y the responses() in SI units.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/core/parameter_set.hpp"

namespace demcal::lab {

struct Response {
  std::string name;   // "rebound_height"
  double value = 0;   // SI (m, rad, ...), or "-" for dimensionless
  std::string unit;   // SI unit symbol as written in parameter sets: "m", "rad", "-"
};

struct Responses {
  std::vector<Response> values;
  // Free-form facts about the run (particle count, simulated time, seed, why it stopped): for the
  // user and the log, never read by a calibration.
  nlohmann::json diagnostics = nlohmann::json::object();

  const Response& get(const std::string& name) const;  // InputError naming the response if absent
  double value(const std::string& name) const { return get(name).value; }
};

// The fidelity profiles every test offers: "quick" (documented reductions) and "paper".
const std::vector<std::string>& run_profiles();

// A run's cost is bounded before it starts: W = (T/Δt)·N particle-steps for at most T simulated
// seconds at time step Δt with N particles. The default is about 1.6 h of one core at the kernel's
// ~1.7·10⁷ particle-steps/s; a paper-profile repose run needs ~3·10⁹.
inline constexpr double default_max_particle_steps = 1e11;
// One core's throughput of the kernel on a settled bed (`demcal bench`), for the hours a limit stands for.
inline constexpr double particle_steps_per_core_second = 1.7e7;

struct RunOptions {
  std::string profile = "quick";
  std::uint64_t seed = 1;   // every random choice of a run derives from this
  std::string vtk_dir;      // empty: write no VTK snapshots
  double max_particle_steps = default_max_particle_steps;  // W above this is refused before the run

  // InputError("profile", ...) unless profile is in run_profiles(); max_particle_steps in [1, 1e18].
  void validate() const;
};

// InputError naming `field`, with the estimate and what sets it, when a run of `what` simulating up
// to `simulated_time` [s] at `time_step` [s] with `particles` would exceed `limit` particle-steps.
void require_affordable(const std::string& what, double simulated_time, double time_step, double particles, double limit,
                        const std::string& field = "max_particle_steps");
// The same against options.max_particle_steps.
inline void require_affordable(const std::string& test, double simulated_time, double time_step, double particles,
                               const RunOptions& options) {
  require_affordable(test, simulated_time, time_step, particles, options.max_particle_steps);
}

// A virtual lab test. Callers use run(); implementations override evaluate(). The split keeps the
// checks every test needs (valid options, every factor present, every declared response returned
// and finite) in one place instead of in each test.
class VirtualTest {
public:
  virtual ~VirtualTest() = default;
  virtual std::string name() const = 0;
  // Parameter names of core::ParameterSet the responses depend on, e.g. "seed-powder.restitution".
  virtual std::vector<std::string> factors() const = 0;
  // Parameters read only when present: the effects of lab/effects.hpp this test's physics has, and
  // the environment conditions they depend on. Absent, the test is the model without the effect.
  virtual std::vector<std::string> optional_factors() const { return {}; }
  virtual std::vector<std::string> responses() const = 0;

  // Validates options, reads nothing but the factors, checks the result against responses().
  Responses run(const core::ParameterSet& params, const RunOptions& options) const;

protected:
  // `factor_values` holds params.get(factors()[i]).value, already checked to exist.
  virtual Responses evaluate(const core::ParameterSet& params, const std::vector<double>& factor_values,
                             const RunOptions& options) const = 0;
};

// The values of `names` in `params`, in order; InputError naming the first missing parameter.
std::vector<double> factor_values(const core::ParameterSet& params, const std::vector<std::string>& names);

void to_json(nlohmann::json& j, const Response& r);
void to_json(nlohmann::json& j, const Responses& r);
void to_json(nlohmann::json& j, const RunOptions& o);
// Unknown keys and a profile outside run_profiles() are InputErrors naming the field.
void from_json(const nlohmann::json& j, RunOptions& o);

}  // namespace demcal::lab
