// Campaign config parsing: campaign_from_json's strict checks of every stage before any run, and read_campaign.
#include <fmt/format.h>
#include <set>

#include "demcal/calib/campaign.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/doe/serialize.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/registry.hpp"
#include "demcal/stats/curve_fit.hpp"

namespace demcal::calib {

using core::InputError;
using nlohmann::json;

namespace {

using core::check_keys;
using core::required_number;
using core::required_text;

template <class T>
T get(const json& j, const std::string& key, const std::string& field, T fallback) {
  if (!j.contains(key)) return fallback;
  return core::get_as<T>(j.at(key), field + "." + key);
}

// Display units a measurement may be written in, and their SI factor.
Measurement measurement_from(const json& j, const std::string& field) {
  check_keys(j, field, {"value", "unit", "spread"});
  Measurement m;
  m.unit = required_text(j, "unit", field);
  const double to_si = core::display_unit_factor(m.unit, field + ".unit");
  m.per_si = 1 / to_si;
  m.value = required_number(j, "value", field) * to_si;
  m.spread = j.contains("spread") ? required_number(j, "spread", field) * to_si : 0;
  if (m.spread < 0) throw InputError(field + ".spread", "must be >= 0");
  return m;
}

core::Parameter parameter(const std::string& name, double value, const std::string& field) {
  return core::make_parameter(name, value, field);
}

using lab::swapped_pair_name;

void check_range_in_quantity(const doe::Factor& f, const std::string& field) {
  const core::Parameter lo = parameter(f.name, f.low, field + ".low");
  (void)lo;
  (void)parameter(f.name, f.high, field + ".high");
}

void adaptive_from(const json& s, CampaignConfig& c, std::set<std::string>& calibrated) {
  check_keys(s, "adaptive", {"test", "factors", "measured", "initial_runs", "center_points", "noise_sd", "batch", "budget",
                          "width", "candidates", "enabled"});
  AdaptiveStage& a = c.adaptive;
  a.enabled = get<bool>(s, "enabled", "adaptive", true);
  a.test = required_text(s, "test", "adaptive");
  if (!s.contains("factors")) throw InputError("adaptive.factors", "is required");
  a.factors = doe::factors_from_json(s["factors"], "adaptive.factors");
  for (std::size_t f = 0; f < a.factors.size(); ++f) {
    check_range_in_quantity(a.factors[f], fmt::format("adaptive.factors[{}]", f));
    calibrated.insert(a.factors[f].name);
  }
  if (!s.contains("measured")) throw InputError("adaptive.measured", "is required");
  a.measured = measurement_from(s["measured"], "adaptive.measured");
  a.budget = get<int>(s, "budget", "adaptive", 40);
  core::require_in_range("adaptive.budget", static_cast<long long>(a.budget), 3, 1000);
  const long long k = static_cast<long long>(a.factors.size());
  if (s.contains("noise_sd")) {
    a.noise_sd = get<double>(s, "noise_sd", "adaptive", 0.0);
    core::require_in_range("adaptive.noise_sd", *a.noise_sd, 0, 1e12);
  }
  a.center_points = get<int>(s, "center_points", "adaptive", 3);
  core::require_in_range("adaptive.center_points", static_cast<long long>(a.center_points), 0, 20);
  a.initial_runs = get<int>(s, "initial_runs", "adaptive", 0);
  if (a.initial_runs != 0) core::require_in_range("adaptive.initial_runs", static_cast<long long>(a.initial_runs), 2, a.budget - a.center_points);
  else if (2 * k + 2 + a.center_points > a.budget)
    throw InputError("adaptive.budget", fmt::format("must be at least the {} initial runs (2k + 2 for {} factors and {} centre points), or set "
                                                    "adaptive.initial_runs", 2 * k + 2 + a.center_points, k, a.center_points));
  if (a.initial_runs + a.center_points < 3 && a.initial_runs != 0)
    throw InputError("adaptive.initial_runs", "with center_points must make at least 3 runs (a Gaussian process needs 3 points)");
  a.batch = get<int>(s, "batch", "adaptive", 0);
  if (a.batch != 0) core::require_in_range("adaptive.batch", static_cast<long long>(a.batch), 1, a.budget);
  a.width = get<double>(s, "width", "adaptive", 0.1);
  core::require_in_range("adaptive.width", a.width, 1e-4, 2);
  a.candidates = get<int>(s, "candidates", "adaptive", 2000);
  core::require_in_range("adaptive.candidates", static_cast<long long>(a.candidates), 10, 100000);
  if (a.enabled && c.screening.enabled)
    throw InputError("adaptive", "replaces the screening chain (screening, steepest ascent, Box-Behnken): set \"screening\": {\"enabled\": false} "
                                 "or leave the screening out");
}

}  // namespace

CampaignConfig campaign_from_json(const json& j) {
  check_keys(j, "", {"schema", "name", "profile", "seed", "scaling_factor", "fixed", "tests", "identity_tests",
                     "single_factor", "screening", "steepest_ascent", "box_behnken", "joint", "adaptive", "verification", "jobs",
                     "reference"});
  CampaignConfig c;
  if (get<std::string>(j, "schema", "config", "") != campaign_schema)
    throw InputError("schema", fmt::format("must be \"{}\"", campaign_schema));
  c.name = get<std::string>(j, "name", "config", "campaign");
  core::require_file_name("name", c.name);
  c.profile = get<std::string>(j, "profile", "config", "quick");
  lab::RunOptions probe;
  probe.profile = c.profile;
  probe.validate();
  c.seed = get<std::uint64_t>(j, "seed", "config", 1);
  c.scaling_factor = get<double>(j, "scaling_factor", "config", 1.0);
  core::require_in_range("scaling_factor", c.scaling_factor, 1, 100);
  c.jobs = get<int>(j, "jobs", "config", 1);
  core::require_in_range("jobs", static_cast<long long>(c.jobs), 1, 256);

  if (!j.contains("fixed") || !j["fixed"].is_object()) throw InputError("fixed", "is required: an object name -> value (SI)");
  for (const auto& [name, value] : j["fixed"].items()) {
    if (!value.is_number()) throw InputError("fixed." + name, "must be a number (SI units)");
    c.fixed.push_back(parameter(name, value.get<double>(), "fixed." + name));
    c.fixed.back().source = "fixed";
    c.fixed.back().stage = "input: campaign config";
  }
  if (j.contains("tests")) {
    check_keys(j["tests"], "tests", std::set<std::string>(lab::virtual_test_names().begin(), lab::virtual_test_names().end()));
    for (const auto& [name, cfg] : j["tests"].items()) c.test_configs[name] = cfg;
  }
  if (j.contains("identity_tests")) {
    if (!j["identity_tests"].is_object()) throw InputError("identity_tests", "must be an object name -> IdentityTestConfig");
    for (const auto& [name, cfg] : j["identity_tests"].items()) c.identity_tests[name] = cfg;
  }

  std::set<std::string> calibrated;
  if (j.contains("single_factor")) {
    if (!j["single_factor"].is_array()) throw InputError("single_factor", "must be an array of stages");
    for (std::size_t k = 0; k < j["single_factor"].size(); ++k) {
      const std::string field = fmt::format("single_factor[{}]", k);
      const json& s = j["single_factor"][k];
      check_keys(s, field, {"test", "parameter", "values", "form", "replicates", "measured"});
      SingleFactorStage st;
      st.test = required_text(s, "test", field);
      st.parameter = required_text(s, "parameter", field);
      st.values = get<std::vector<double>>(s, "values", field, {});
      std::set<double> distinct(st.values.begin(), st.values.end());
      if (distinct.size() < 4) throw InputError(field + ".values", "needs at least 4 distinct values (a quadratic fit has 3 coefficients)");
      for (std::size_t v = 0; v < st.values.size(); ++v)
        (void)parameter(st.parameter, st.values[v], fmt::format("{}.values[{}]", field, v));
      st.form = get<std::string>(s, "form", field, "quadratic");
      (void)stats::parse_curve_form(st.form, field + ".form");
      st.replicates = get<int>(s, "replicates", field, 1);
      core::require_in_range(field + ".replicates", static_cast<long long>(st.replicates), 1, 100);
      if (!s.contains("measured")) throw InputError(field + ".measured", "is required");
      st.measured = measurement_from(s["measured"], field + ".measured");
      calibrated.insert(st.parameter);
      c.single_factor.push_back(st);
    }
  }
  if (j.contains("screening")) {
    const json& s = j["screening"];
    check_keys(s, "screening", {"test", "factors", "runs", "center_points", "alpha", "measured", "enabled", "replicates",
                                "effect_of_interest", "noise_sd", "power", "noise_replicates", "max_replicates"});
    c.screening.enabled = get<bool>(s, "enabled", "screening", true);
    c.screening.test = required_text(s, "test", "screening");
    if (!s.contains("factors")) throw InputError("screening.factors", "is required");
    c.screening.factors = doe::factors_from_json(s["factors"], "screening.factors");
    for (std::size_t f = 0; f < c.screening.factors.size(); ++f) {
      check_range_in_quantity(c.screening.factors[f], fmt::format("screening.factors[{}]", f));
      calibrated.insert(c.screening.factors[f].name);
    }
    c.screening.runs = get<int>(s, "runs", "screening", 12);
    c.screening.center_points = get<int>(s, "center_points", "screening", 1);
    c.screening.alpha = get<double>(s, "alpha", "screening", 0.05);
    core::require_in_range("screening.alpha", c.screening.alpha, 1e-6, 0.5);
    if (!s.contains("measured")) throw InputError("screening.measured", "is required");
    c.screening.measured = measurement_from(s["measured"], "screening.measured");
    ScreeningStage& sc = c.screening;
    sc.replicates = get<int>(s, "replicates", "screening", 1);
    core::require_in_range("screening.replicates", static_cast<long long>(sc.replicates), 1, 100);
    if (s.contains("effect_of_interest")) {
      sc.effect_of_interest = get<double>(s, "effect_of_interest", "screening", 0.0);
      core::require_in_range("screening.effect_of_interest", *sc.effect_of_interest, 1e-12, 1e12);
      if (s.contains("replicates"))
        throw InputError("screening.replicates", "give either replicates or effect_of_interest (which chooses them), not both");
    }
    if (s.contains("noise_sd")) {
      sc.noise_sd = get<double>(s, "noise_sd", "screening", 0.0);
      core::require_in_range("screening.noise_sd", *sc.noise_sd, 1e-12, 1e12);
    }
    for (const char* key : {"noise_sd", "power", "noise_replicates", "max_replicates"})
      if (s.contains(key) && !sc.effect_of_interest)
        throw InputError(fmt::format("screening.{}", key), "is used only with screening.effect_of_interest, which is not given");
    sc.power = get<double>(s, "power", "screening", 0.8);
    core::require_in_range("screening.power", sc.power, 0.05, 0.999);
    sc.noise_replicates = get<int>(s, "noise_replicates", "screening", 4);
    core::require_in_range("screening.noise_replicates", static_cast<long long>(sc.noise_replicates), 2, 100);
    sc.max_replicates = get<int>(s, "max_replicates", "screening", 8);
    core::require_in_range("screening.max_replicates", static_cast<long long>(sc.max_replicates), 1, 100);
  } else {
    c.screening.enabled = false;
  }
  if (j.contains("steepest_ascent")) {
    const json& s = j["steepest_ascent"];
    check_keys(s, "steepest_ascent", {"steps", "step", "enabled"});
    c.ascent.enabled = get<bool>(s, "enabled", "steepest_ascent", true);
    c.ascent.steps = get<int>(s, "steps", "steepest_ascent", 5);
    core::require_in_range("steepest_ascent.steps", static_cast<long long>(c.ascent.steps), 1, 50);
    c.ascent.step = get<double>(s, "step", "steepest_ascent", 0.4);
    core::require_in_range("steepest_ascent.step", c.ascent.step, 1e-3, 2);
  }
  if (j.contains("box_behnken")) {
    const json& s = j["box_behnken"];
    check_keys(s, "box_behnken", {"half_width", "center_points", "enabled"});
    c.box_behnken.enabled = get<bool>(s, "enabled", "box_behnken", true);
    c.box_behnken.half_width = get<double>(s, "half_width", "box_behnken", 0.4);
    core::require_in_range("box_behnken.half_width", c.box_behnken.half_width, 0.01, 1);
    c.box_behnken.center_points = get<int>(s, "center_points", "box_behnken", 5);
    core::require_in_range("box_behnken.center_points", static_cast<long long>(c.box_behnken.center_points), 1, 20);
  }
  if (j.contains("joint")) {
    const json& s = j["joint"];
    JointStage& js = c.joint;
    check_keys(s, "joint", {"tests", "factors", "design", "center_points", "enabled"});
    js.enabled = get<bool>(s, "enabled", "joint", true);
    if (!s.contains("tests") || !s["tests"].is_array() || s["tests"].empty())
      throw InputError("joint.tests", "is required: an array of {\"test\", \"measured\"}, one per response");
    std::set<std::string> seen;
    for (std::size_t k = 0; k < s["tests"].size(); ++k) {
      const std::string field = fmt::format("joint.tests[{}]", k);
      const json& t = s["tests"][k];
      check_keys(t, field, {"test", "measured"});
      JointResponse r;
      r.test = required_text(t, "test", field);
      if (!seen.insert(r.test).second) throw InputError(field + ".test", fmt::format("'{}' is listed twice", r.test));
      if (!t.contains("measured")) throw InputError(field + ".measured", "is required: the lab value this response is calibrated to");
      r.measured = measurement_from(t["measured"], field + ".measured");
      js.tests.push_back(r);
    }
    if (!s.contains("factors")) throw InputError("joint.factors", "is required");
    js.factors = doe::factors_from_json(s["factors"], "joint.factors");
    for (std::size_t f = 0; f < js.factors.size(); ++f) {
      check_range_in_quantity(js.factors[f], fmt::format("joint.factors[{}]", f));
      calibrated.insert(js.factors[f].name);
    }
    js.design = get<std::string>(s, "design", "joint", "box_behnken");
    if (js.design != "box_behnken" && js.design != "ccd")
      throw InputError("joint.design", fmt::format("'{}' is not a design; allowed: box_behnken (3-7 factors), ccd (2 or more)", js.design));
    if (js.factors.size() < 2)
      throw InputError("joint.factors", "needs at least 2 factors (one factor is a single_factor stage)");
    if (js.design == "box_behnken" && (js.factors.size() < 3 || js.factors.size() > 7))
      throw InputError("joint.design", fmt::format("box_behnken needs 3-7 factors, got {}; use \"ccd\"", js.factors.size()));
    js.center_points = get<int>(s, "center_points", "joint", 3);
    core::require_in_range("joint.center_points", static_cast<long long>(js.center_points), 1, 20);
    for (const auto& r : js.tests)
      if (r.measured.spread == 0 && js.center_points < 2)
        throw InputError("joint.center_points", fmt::format("must be >= 2 when a test's measured.spread is not stated ('{}'): "
                                                            "the spread then defaults to the scatter of the centre runs", r.test));
  }
  if (j.contains("adaptive")) adaptive_from(j["adaptive"], c, calibrated);
  if (j.contains("verification")) {
    const json& s = j["verification"];
    check_keys(s, "verification", {"replicates", "seed_offset"});
    c.verification.replicates = get<int>(s, "replicates", "verification", 5);
    core::require_in_range("verification.replicates", static_cast<long long>(c.verification.replicates), 1, 100);
    c.verification.seed_offset = get<std::uint64_t>(s, "seed_offset", "verification", 1000);
  }

  if (j.contains("reference")) {
    if (!j["reference"].is_object()) throw InputError("reference", "must be an object name -> printed value (a string)");
    for (const auto& [name, value] : j["reference"].items()) {
      if (!value.is_string()) throw InputError("reference." + name, "must be the printed value as a string, e.g. \"0.246\"");
      c.reference[name] = value.get<std::string>();
    }
  }
  // Every parameter a stage's test reads must be fixed or calibrated somewhere: say so now, not
  // after an hour of runs.
  std::set<std::string> known = calibrated;
  for (const auto& p : c.fixed) known.insert(p.name);
  std::vector<std::pair<std::string, std::string>> uses;  // (field, test)
  for (std::size_t k = 0; k < c.single_factor.size(); ++k) uses.push_back({fmt::format("single_factor[{}].test", k), c.single_factor[k].test});
  if (c.screening.enabled) uses.push_back({"screening.test", c.screening.test});
  if (c.adaptive.enabled) uses.push_back({"adaptive.test", c.adaptive.test});
  for (std::size_t k = 0; c.joint.enabled && k < c.joint.tests.size(); ++k) uses.push_back({fmt::format("joint.tests[{}].test", k), c.joint.tests[k].test});
  for (const auto& [field, test] : uses) {
    const bool identity = c.identity_tests.count(test) > 0;
    const json cfg = identity ? c.identity_tests.at(test) : (c.test_configs.count(test) ? c.test_configs.at(test) : json::object());
    const auto t = campaign_test_factory(c)(test, cfg);
    for (const auto& f : t->factors()) {
      if (!known.count(f) && !known.count(swapped_pair_name(f)))
        throw InputError(field, fmt::format("test '{}' needs parameter '{}', which is neither fixed nor calibrated", test, f));
    }
  }
  c.canonical_text = j.dump();
  return c;
}

CampaignConfig read_campaign(const std::string& path) {
  return campaign_from_json(core::read_json_file(path, "config"));
}

}  // namespace demcal::calib
