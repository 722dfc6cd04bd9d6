#include "demcal/calib/synth.hpp"

#include <cmath>
#include <fmt/format.h>
#include <fstream>

#include "demcal/calib/loop.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/lab/identity_test.hpp"
#include "demcal/lab/registry.hpp"

namespace demcal::calib {

using core::InputError;
using nlohmann::json;

TruthConfig truth_config_from_json(const json& j) {
  core::check_keys(j, "", {"schema", "profile", "seed", "parameters", "tests", "units", "conditions", "noise", "notes"});
  if (core::required_text(j, "schema", "truth") != truth_schema) throw InputError("schema", fmt::format("must be \"{}\"", truth_schema));
  TruthConfig t;
  read_run_settings(j, t.profile, t.seed);
  if (!j.contains("parameters")) throw InputError("parameters", "is required: an object of name: SI value");
  t.parameters = parameters_from_object(j["parameters"], "parameters");
  if (j.contains("tests")) t.test_configs = test_configs_from(j["tests"], "tests");
  if (j.contains("units"))
    for (const auto& [name, u] : j["units"].items()) {
      t.units[name] = core::get_as<std::string>(u, "units." + name);
      core::display_unit_factor(t.units[name], "units." + name);
    }
  if (!j.contains("conditions") || !j["conditions"].is_array() || j["conditions"].empty())
    throw InputError("conditions", "is required: a non-empty array of {test, grid, replicates}");
  for (std::size_t k = 0; k < j["conditions"].size(); ++k) {
    const json& c = j["conditions"][k];
    const std::string f = fmt::format("conditions[{}]", k);
    core::check_keys(c, f, {"test", "grid", "replicates", "offset"});
    TruthConditions tc;
    tc.test = core::required_text(c, "test", f);
    lab::make_virtual_test(tc.test, t.test_configs.count(tc.test) ? t.test_configs.at(tc.test) : json::object());
    if (c.contains("grid")) {
      if (!c["grid"].is_object()) throw InputError(f + ".grid", "must be an object of condition: [values]");
      for (const auto& [name, vals] : c["grid"].items()) {
        if (!vals.is_array() || vals.empty()) throw InputError(f + ".grid." + name, "must be a non-empty array of numbers");
        for (std::size_t v = 0; v < vals.size(); ++v)
          tc.grid[name].push_back(core::get_as<double>(vals[v], fmt::format("{}.grid.{}[{}]", f, name, v)));
      }
    }
    double combinations = 1;
    for (const auto& [name, values] : tc.grid) combinations *= static_cast<double>(values.size());
    if (combinations > max_truth_runs)
      throw InputError(f + ".grid", fmt::format("has {:.0f} combinations, each a DEM run; at most {:.0f}", combinations, max_truth_runs));
    if (c.contains("replicates")) {
      const long long r = core::get_as<long long>(c["replicates"], f + ".replicates");
      core::require_in_range(f + ".replicates", r, 1, 1000);
      tc.replicates = static_cast<int>(r);
    }
    if (c.contains("offset")) {
      tc.offset = core::get_as<double>(c["offset"], f + ".offset");
      core::require_in_range(f + ".offset", tc.offset, -1e9, 1e9);
    }
    t.conditions.push_back(tc);
  }
  if (j.contains("noise")) {
    const json& n = j["noise"];
    core::check_keys(n, "noise", {"relative", "absolute", "seed"});
    if (n.contains("relative")) t.relative_noise = core::required_number(n, "relative", "noise");
    if (n.contains("absolute")) t.absolute_noise = core::required_number(n, "absolute", "noise");
    core::require_in_range("noise.relative", t.relative_noise, 0, 1);
    core::require_in_range("noise.absolute", t.absolute_noise, 0, 1e9);
    if (n.contains("seed")) t.noise_seed = core::get_as<std::uint64_t>(n["seed"], "noise.seed");
  }
  if (t.relative_noise == 0 && t.absolute_noise == 0)
    throw InputError("noise", "needs relative > 0 or absolute > 0: measurements without uncertainty cannot be fitted by chi2");
  return t;
}

TruthConfig read_truth_config(const std::string& path) {
  return truth_config_from_json(core::read_json_file(path, "truth"));
}

MeasurementData synthesize(const TruthConfig& truth, const BatchRunner& runner) {
  MeasurementData d;
  d.units = truth.units;
  d.source = "demcal synth";
  LoopConfig routing;  // only the parts record_request reads
  routing.profile = truth.profile;
  routing.seed = truth.seed;
  routing.test_configs = truth.test_configs;
  core::ParameterSet params;
  for (const auto& p : truth.parameters) params.set(p);
  std::vector<RunRequest> reqs;
  std::vector<std::string> responses;
  std::vector<double> offsets;  // per record, in the response's display unit
  for (const auto& tc : truth.conditions) {
    // Every combination of the grid, the first condition varying slowest.
    std::vector<std::map<std::string, double>> combos{{}};
    for (const auto& [name, values] : tc.grid) {
      std::vector<std::map<std::string, double>> next;
      for (const auto& c : combos)
        for (double v : values) {
          auto m = c;
          m[name] = v / per_si(d, name);
          next.push_back(m);
        }
      combos = std::move(next);
    }
    const auto test = lab::make_virtual_test(tc.test, truth.test_configs.count(tc.test) ? truth.test_configs.at(tc.test) : json::object());
    for (const auto& c : combos) {
      MeasurementRecord r;
      r.test = tc.test;
      r.conditions = c;
      r.replicates.resize(static_cast<std::size_t>(tc.replicates));
      d.records.push_back(r);
      reqs.push_back(record_request(routing, r, params));
      responses.push_back(test->responses().front());
      offsets.push_back(tc.offset);
    }
  }
  const auto out = runner(reqs);
  std::size_t counter = 0;
  for (std::size_t i = 0; i < d.records.size(); ++i) {
    auto& r = d.records[i];
    const double y = out[i].value(responses[i]);
    const double abs_si = truth.absolute_noise / per_si(d, responses[i]);
    const double offset_si = offsets[i] / per_si(d, responses[i]);
    const double sd = std::sqrt(std::pow(truth.relative_noise * y, 2) + abs_si * abs_si);
    double mean = 0;
    for (auto& rep : r.replicates) {
      const double z1 = lab::standard_normal(truth.noise_seed * 0x9E3779B97F4A7C15ULL + 2 * counter);
      const double z2 = lab::standard_normal(truth.noise_seed * 0x9E3779B97F4A7C15ULL + 2 * counter + 1);
      ++counter;
      rep = y * (1 + truth.relative_noise * z1) + abs_si * z2 + offset_si;
      mean += rep / static_cast<double>(r.replicates.size());
    }
    r.value = mean;
    r.uncertainty = sd / std::sqrt(static_cast<double>(r.replicates.size()));
  }
  return d;
}

}  // namespace demcal::calib
