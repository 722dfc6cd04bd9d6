// The loop's config (demcal.loop/1): strict parse, and how a record's conditions reach the model.
#include <fmt/format.h>
#include <numbers>
#include <optional>

#include "demcal/calib/loop.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/core/quantity.hpp"
#include "demcal/lab/effects.hpp"
#include "demcal/lab/registry.hpp"

namespace demcal::calib {

using core::InputError;
using nlohmann::json;

namespace {

FreeParameter free_parameter_from(const json& j, const std::string& field) {
  core::check_keys(j, field, {"name", "low", "high", "start"});
  FreeParameter f;
  f.name = core::required_text(j, "name", field);
  f.low = core::required_number(j, "low", field);
  f.high = core::required_number(j, "high", field);
  if (!(f.low < f.high)) throw InputError(field, fmt::format("low {} must be below high {}", f.low, f.high));
  core::make_parameter(f.name, f.low, field + ".low");
  core::make_parameter(f.name, f.high, field + ".high");
  f.start = j.contains("start") ? core::required_number(j, "start", field) : 0.5 * (f.low + f.high);
  core::require_in_range(field + ".start", f.start, f.low, f.high);
  return f;
}

bool is_environment_condition(const std::string& name) {
  for (const auto& k : core::quantity_kinds())
    if (k.name == name) return true;
  return false;
}

// The test's config with the condition set, or nullopt when the test has no such key.
std::optional<json> config_with(const LoopConfig& config, const std::string& test, const std::string& name, double si) {
  json cfg = config.test_configs.count(test) ? config.test_configs.at(test) : json::object();
  cfg[name] = name.find("_deg") != std::string::npos ? si * 180 / std::numbers::pi : si;
  try {
    lab::make_virtual_test(test, cfg);
  } catch (const InputError& e) {
    const std::string f = e.field();
    if (f.size() >= name.size() && f.compare(f.size() - name.size(), name.size(), name) == 0 &&
        std::string(e.what()).find("unknown key") != std::string::npos)
      return std::nullopt;
    throw;
  }
  return cfg;
}

}  // namespace

void read_run_settings(const json& j, std::string& profile, std::uint64_t& seed) {
  if (j.contains("profile")) {
    profile = core::required_text(j, "profile", "config");
    lab::RunOptions o;
    o.profile = profile;
    o.validate();
  }
  if (j.contains("seed")) seed = core::get_as<std::uint64_t>(j["seed"], "seed");
}

std::vector<core::Parameter> parameters_from_object(const json& j, const std::string& field) {
  if (!j.is_object()) throw InputError(field, "must be an object of name: value (SI)");
  std::vector<core::Parameter> out;
  for (const auto& [name, v] : j.items()) {
    if (!v.is_number()) throw InputError(field + "." + name, "must be a number (SI)");
    out.push_back(core::make_parameter(name, v.get<double>(), field + "." + name));
  }
  return out;
}

std::map<std::string, json> test_configs_from(const json& j, const std::string& field) {
  if (!j.is_object()) throw InputError(field, "must be an object of test name: config");
  std::map<std::string, json> out;
  for (const auto& [name, cfg] : j.items()) {
    lab::make_virtual_test(name, cfg);  // validates the name and the config
    out[name] = cfg;
  }
  return out;
}

LoopConfig loop_config_from_json(const json& j) {
  core::check_keys(j, "", {"schema", "name", "profile", "seed", "fixed", "tests", "calibrate", "candidates", "alpha",
                           "structure_alpha", "min_aic_gain", "max_heldout_ratio", "max_effects", "max_evaluations", "heldout_evaluations", "jobs", "notes"});
  if (core::required_text(j, "schema", "loop") != loop_schema) throw InputError("schema", fmt::format("must be \"{}\"", loop_schema));
  LoopConfig c;
  c.canonical_text = j.dump();
  c.name = j.contains("name") ? core::required_text(j, "name", "loop") : "loop";
  core::require_file_name("name", c.name);
  read_run_settings(j, c.profile, c.seed);
  if (j.contains("fixed")) {
    c.fixed = parameters_from_object(j["fixed"], "fixed");
    for (auto& p : c.fixed) p.source = "fixed";
  }
  if (j.contains("tests")) c.test_configs = test_configs_from(j["tests"], "tests");
  if (!j.contains("calibrate") || !j["calibrate"].is_array() || j["calibrate"].empty())
    throw InputError("calibrate", "is required: a non-empty array of {name, low, high[, start]}");
  for (std::size_t k = 0; k < j["calibrate"].size(); ++k)
    c.calibrate.push_back(free_parameter_from(j["calibrate"][k], fmt::format("calibrate[{}]", k)));
  if (j.contains("candidates")) {
    if (!j["candidates"].is_array()) throw InputError("candidates", "must be an array of effect names");
    for (std::size_t k = 0; k < j["candidates"].size(); ++k) {
      const std::string f = fmt::format("candidates[{}]", k);
      const std::string e = core::get_as<std::string>(j["candidates"][k], f);
      lab::find_effect(e, f);
      c.candidates.push_back(e);
    }
  } else {
    for (const auto& e : lab::effect_library()) c.candidates.push_back(e.name);
  }
  auto num = [&](const char* key, double& target, double lo, double hi) {
    if (!j.contains(key)) return;
    target = core::required_number(j, key, "loop");
    core::require_in_range(key, target, lo, hi);
  };
  auto integer = [&](const char* key, int& target, long long lo, long long hi) {
    if (!j.contains(key)) return;
    const long long v = core::get_as<long long>(j[key], key);
    core::require_in_range(key, v, lo, hi);
    target = static_cast<int>(v);
  };
  num("alpha", c.alpha, 1e-6, 0.5);
  num("structure_alpha", c.structure_alpha, 1e-6, 0.5);
  num("min_aic_gain", c.min_aic_gain, 0, 1e6);
  num("max_heldout_ratio", c.max_heldout_ratio, 0.01, 1);
  integer("max_effects", c.max_effects, 0, 10);
  integer("max_evaluations", c.max_evaluations, 5, 100000);
  integer("heldout_evaluations", c.heldout_evaluations, 3, 100000);
  integer("jobs", c.jobs, 1, 256);
  for (const auto& f : c.calibrate)
    for (const auto& p : c.fixed)
      if (p.name == f.name) throw InputError("fixed." + p.name, "is also in calibrate; a parameter is either fixed or calibrated");
  return c;
}

LoopConfig read_loop_config(const std::string& path) {
  return loop_config_from_json(core::read_json_file(path, "config"));
}

RunRequest record_request(const LoopConfig& config, const MeasurementRecord& record, const core::ParameterSet& params) {
  RunRequest r;
  r.test = record.test;
  r.config = config.test_configs.count(record.test) ? config.test_configs.at(record.test) : json::object();
  r.params = params;
  for (const auto& [name, v] : record.conditions) {
    if (is_environment_condition(name)) {
      r.params.set(core::make_parameter(std::string(lab::environment_scope) + "." + name, v, "conditions." + name));
    } else if (auto cfg = config_with(config, record.test, name, v)) {
      r.config[name] = (*cfg)[name];
    }
  }
  r.options.profile = config.profile;
  r.options.seed = config.seed;
  return r;
}

std::vector<std::string> unmodelled_conditions(const LoopConfig& config, const std::string& test, const std::vector<std::string>& names) {
  std::vector<std::string> out;
  for (const auto& n : names)
    if (!is_environment_condition(n) && !config_with(config, test, n, 1.0)) out.push_back(n);
  return out;
}

}  // namespace demcal::calib
