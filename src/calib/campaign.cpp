#include "demcal/calib/campaign.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>

#include "demcal/calib/inversion.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/core/quantity.hpp"
#include "demcal/core/version.hpp"
#include "demcal/doe/design.hpp"
#include "demcal/doe/factorial.hpp"
#include "demcal/doe/path.hpp"
#include "demcal/doe/response_surface.hpp"
#include "demcal/doe/serialize.hpp"
#include "demcal/lab/identity_test.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/registry.hpp"
#include "demcal/stats/anova.hpp"
#include "demcal/stats/distributions.hpp"
#include "demcal/stats/sample_summary.hpp"
#include "demcal/stats/curve_fit.hpp"
#include "demcal/stats/response_model.hpp"
#include "demcal/stats/uncertainty.hpp"

namespace demcal::calib {

using core::InputError;
using nlohmann::json;

namespace {

// ------------------------------------------------------------------------------------------ parsing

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

}  // namespace

TestFactory campaign_test_factory(const CampaignConfig& config) {
  const auto identity = config.identity_tests;
  return [identity](const std::string& test, const json& cfg) -> std::unique_ptr<lab::VirtualTest> {
    if (identity.count(test)) {
      auto c = cfg.get<lab::IdentityTestConfig>();
      c.name = test;
      return std::make_unique<lab::IdentityTest>(c);
    }
    return lab::make_virtual_test(test, cfg);
  };
}

std::vector<lab::Responses> run_plainly(const std::vector<RunRequest>& requests, const TestFactory& factory) {
  std::vector<lab::Responses> out;
  out.reserve(requests.size());
  for (const auto& r : requests) out.push_back(execute_run(factory, r).responses);
  return out;
}

CampaignConfig campaign_from_json(const json& j) {
  check_keys(j, "", {"schema", "name", "profile", "seed", "scaling_factor", "fixed", "tests", "identity_tests",
                     "single_factor", "screening", "steepest_ascent", "box_behnken", "joint", "verification", "jobs", "reference"});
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
    check_keys(s, "screening", {"test", "factors", "runs", "center_points", "alpha", "measured", "enabled"});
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

// ------------------------------------------------------------------------------------------ running

namespace {

std::string fixed(double v, int digits = 4) { return fmt::format("{:.{}g}", v, digits); }

core::ReportTable anova_table(const stats::AnovaTable& qa, std::string title) {
  core::ReportTable qt{std::move(title), {"source", "SS", "df", "MS", "F", "p"}, {}};
  auto add_row = [&](const stats::AnovaRow& r) {
    qt.rows.push_back({r.source, fixed(r.ss), std::to_string(r.df), fixed(r.ms), std::isfinite(r.f) ? fixed(r.f) : "",
                       std::isfinite(r.p) ? fixed(r.p, 3) : ""});
  };
  add_row(qa.model);
  for (const auto& r : qa.terms) add_row(r);
  add_row(qa.residual);
  if (qa.lack_of_fit) add_row(*qa.lack_of_fit);
  if (qa.pure_error) add_row(*qa.pure_error);
  add_row(qa.total);
  return qt;
}

std::string fit_quality(const stats::AnovaTable& qa) {
  const std::string lof = qa.lack_of_fit ? fmt::format("lack of fit p = {:.3g} ({})", qa.lack_of_fit->p,
                                                       qa.lack_of_fit->p < 0.05 ? "significant: the quadratic misses structure" : "not significant")
                                         : "no lack-of-fit test (no replicated points)";
  return fmt::format("R^2 = {:.4f}, adjusted {:.4f}, predicted {:.4f}; {}.", qa.r2, qa.adj_r2, qa.pred_r2, lof);
}

std::vector<double> to_vector(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

// What a response-surface figure needs (io/campaign_figures.cpp draws it): the quadratic in coded
// units, its box, the design points with their responses, fitted values and residuals, the
// calibrated point and the measured value.
json surface_summary(const stats::FittedModel& quad, const doe::Coding& c, const Eigen::VectorXd& calibrated_coded,
                     double measured, const std::string& test, const std::string& response, const std::string& unit) {
  json s{{"test", test}, {"response", response}, {"unit", unit}, {"model", "quadratic"}, {"factors", c.names()},
         {"measured", measured}, {"coefficients", to_vector(quad.coefficients)}, {"y", to_vector(quad.y)},
         {"fitted", to_vector(quad.fitted)}, {"residuals", to_vector(quad.residuals)},
         {"calibrated_coded", to_vector(calibrated_coded)}, {"calibrated", to_vector(c.point_to_natural(calibrated_coded))}};
  for (std::size_t f = 0; f < c.size(); ++f) {
    s["low"].push_back(c.factor(f).low);
    s["high"].push_back(c.factor(f).high);
  }
  s["design_coded"] = json::array();
  for (Eigen::Index r = 0; r < quad.x.rows(); ++r) s["design_coded"].push_back(to_vector(quad.x.row(r).transpose()));
  return s;
}

// The inverse-prediction uncertainty of x̂ (k factors) from one fitted response of slope 1 × k.
stats::InverseUncertainty one_response_uncertainty(const Eigen::VectorXd& x, const Eigen::RowVectorXd& slope, double sigma, double se, int df) {
  return stats::inverse_uncertainty(x, Eigen::MatrixXd(slope), {{sigma, se, df}});
}

core::Interval confidence_interval(const stats::InverseUncertainty& u, Eigen::Index i, const std::string& how) {
  return {u.low[i], u.high[i], fmt::format("95% confidence ({}; coverage factor {:.3g})", how, u.coverage_factor)};
}

struct Chain {
  const CampaignConfig& config;
  const BatchRunner& runner;
  const std::function<void(const std::string&, const std::string&)>& progress;
  core::ParameterSet current;
  CampaignResult result;
  std::set<std::uint64_t> seeds;

  void say(const std::string& stage, const std::string& message) const {
    if (progress) progress(stage, message);
  }

  std::map<std::string, std::vector<std::string>> factor_cache;
  const std::vector<std::string>& factors_of(const std::string& test, const json& cfg) {
    auto it = factor_cache.find(test);
    if (it == factor_cache.end()) {
      const auto t = campaign_test_factory(config)(test, cfg);
      std::vector<std::string> names = t->factors();
      lab::append_unique(names, t->optional_factors());  // effects the user switched on in the fixed set
      it = factor_cache.emplace(test, std::move(names)).first;
    }
    return it->second;
  }

  RunRequest request(const std::string& test, const core::ParameterSet& params, std::uint64_t seed) {
    RunRequest r;
    r.test = test;
    r.config = config.identity_tests.count(test) ? config.identity_tests.at(test)
                                                 : (config.test_configs.count(test) ? config.test_configs.at(test) : json::object());
    // Only what the test reads goes into the request, so that a run's key (and its stored result)
    // does not change with parameters the test never sees, e.g. the seed pair for the repose test.
    r.params = params;
    const auto& names = factors_of(test, r.config);
    std::erase_if(r.params.parameters, [&](const core::Parameter& p) {
      return std::find(names.begin(), names.end(), p.name) == names.end() &&
             std::find(names.begin(), names.end(), swapped_pair_name(p.name)) == names.end();
    });
    r.options.profile = config.profile;
    r.options.seed = seed;
    seeds.insert(seed);
    return r;
  }

  std::string response_of(const std::string& test) {
    const RunRequest r = request(test, current, config.seed);
    return campaign_test_factory(config)(r.test, r.config)->responses().front();
  }

  void set(const std::string& name, double value, const std::string& stage, double low, double high,
           std::optional<double> uncertainty = {}, std::optional<core::Interval> interval = {}) {
    core::Parameter p = parameter(name, value, name);
    p.source = "calibrated";
    p.stage = stage;
    p.low = low;
    p.high = high;
    p.uncertainty = uncertainty;
    p.interval = interval;
    current.set(p);
  }

  // Responses in display units of the measurement.
  std::vector<double> run_batch(const std::vector<RunRequest>& reqs, const std::string& response, double per_si) {
    const auto out = runner(reqs);
    std::vector<double> y;
    for (const auto& r : out) y.push_back(r.value(response) * per_si);
    return y;
  }

  void single_factor(const SingleFactorStage& st) {
    const std::string stage = "single-factor " + st.parameter;
    say(stage, fmt::format("{} runs of {}", st.values.size() * st.replicates, st.test));
    const std::string response = response_of(st.test);
    std::vector<RunRequest> reqs;
    for (double v : st.values)
      for (int r = 0; r < st.replicates; ++r) {
        core::ParameterSet s = current;
        set_into(s, st.parameter, v);
        reqs.push_back(request(st.test, s, config.seed + static_cast<std::uint64_t>(r)));
      }
    const auto y_all = run_batch(reqs, response, st.measured.per_si);
    Eigen::VectorXd x(static_cast<Eigen::Index>(st.values.size())), y(x.size());
    core::ReportTable table{fmt::format("{} sweep of {} ({} replicate(s) per value)", st.test, st.parameter, st.replicates),
                            {st.parameter, fmt::format("{} ({})", response, st.measured.unit)}, {}};
    json runs = json::array();
    for (std::size_t k = 0; k < st.values.size(); ++k) {
      double mean = 0;
      for (int r = 0; r < st.replicates; ++r) mean += y_all[k * st.replicates + r] / st.replicates;
      x[static_cast<Eigen::Index>(k)] = st.values[k];
      y[static_cast<Eigen::Index>(k)] = mean;
      table.rows.push_back({fixed(st.values[k]), fixed(mean)});
      runs.push_back({{"x", st.values[k]}, {"y", mean}});
    }
    const auto form = stats::parse_curve_form(st.form, "form");
    const stats::CurveFit fit = stats::fit_curve(x, y, form);
    const double target = st.measured.value * st.measured.per_si;
    const auto roots = stats::invert_curve(fit, target);
    const double lo = x.minCoeff(), hi = x.maxCoeff(), mid = 0.5 * (lo + hi);
    double chosen = mid;
    std::string how, uncertainty_note;
    std::optional<double> u_x;
    std::optional<core::Interval> interval;
    if (!roots.empty()) {
      chosen = *std::min_element(roots.begin(), roots.end(), [&](double a, double b) { return std::abs(a - mid) < std::abs(b - mid); });
      how = fmt::format("{} = {} inverts the fit to the measured {} {}", st.parameter, fixed(chosen), fixed(target), st.measured.unit);
      const double sigma = st.measured.spread * st.measured.per_si, se = fit.prediction_se(chosen);
      const auto u = one_response_uncertainty(Eigen::VectorXd::Constant(1, chosen), Eigen::RowVectorXd::Constant(1, fit.derivative(chosen)),
                                              sigma, se, fit.df_residual);
      if (u.identifiable) {
        u_x = u.standard_uncertainty[0];
        interval = confidence_interval(u, 0, "inverse prediction from the curve fit");
        uncertainty_note = fmt::format("Uncertainty: u = sqrt(sigma_y^2 + se_fit^2)/|f'| = sqrt({}^2 + {}^2)/{} = {}; 95 % interval [{}, {}] "
                                       "(t with {} effective df){}{}.", fixed(sigma, 3), fixed(std::isfinite(se) ? se : 0.0, 3),
                                       fixed(std::abs(fit.derivative(chosen)), 4), fixed(*u_x, 3), fixed(interval->low), fixed(interval->high),
                                       std::isfinite(u.dof) ? fixed(u.dof, 3) : "infinite",
                                       sigma == 0 ? "; the measured spread is not stated, so only the fit's error enters" : "",
                                       u.fit_error_known ? "" : "; the fit has no residual df, so its error is unknown and left out");
      } else {
        uncertainty_note = "Uncertainty: the fit is flat at the solution (f' = 0): no interval.";
      }
    } else {
      Eigen::Index best = 0;
      (y.array() - target).abs().minCoeff(&best);
      chosen = x[best];
      how = fmt::format("the measured {} {} is NOT reached by the fit inside [{}, {}]; kept the swept value with the closest "
                        "response, {} = {}", fixed(target), st.measured.unit, fixed(lo), fixed(hi), st.parameter, fixed(chosen));
    }
    set(st.parameter, chosen, fmt::format("single-factor sweep of {} ({} fit)", st.test, stats::to_string(form)), lo, hi, u_x, interval);
    core::ReportSection sec{stage, {}, {table}, {fmt::format("Fit: {} (R^2 = {:.4f}).", fit.equation(), fit.r2), how}};
    if (!uncertainty_note.empty()) sec.notes.push_back(uncertainty_note);
    result.report.sections.push_back(sec);
    result.summary["single_factor"].push_back({{"test", st.test},
                                               {"parameter", st.parameter},
                                               {"response", response},
                                               {"unit", st.measured.unit},
                                               {"runs", runs},
                                               {"fit", fit.equation()},
                                               {"coefficients", std::vector<double>(fit.coefficients.data(), fit.coefficients.data() + fit.coefficients.size())},
                                               {"form", stats::to_string(form)},
                                               {"r2", fit.r2},
                                               {"measured", target},
                                               {"reached", !roots.empty()},
                                               {"calibrated", chosen},
                                               {"uncertainty", u_x ? json(*u_x) : json(nullptr)},
                                               {"interval", interval ? json::array({interval->low, interval->high}) : json(nullptr)}});
    say(stage, how);
  }

  static void set_into(core::ParameterSet& s, const std::string& name, double value) {
    core::Parameter p = parameter(name, value, name);
    p.source = "calibrated";
    p.stage = "design run";
    s.set(p);
  }

  std::vector<RunRequest> design_requests(const std::string& test, const doe::Coding& coding, const Eigen::MatrixXd& natural) {
    // Distinct points share the seed (common random numbers sharpen the comparison between them);
    // a repeated point (the centre runs) takes the next seed each time, so that replicates measure
    // the run-to-run scatter that pure error and lack of fit are made of.
    std::vector<RunRequest> reqs;
    std::map<std::vector<double>, std::uint64_t> repeats;
    for (Eigen::Index r = 0; r < natural.rows(); ++r) {
      core::ParameterSet s = current;
      std::vector<double> point;
      for (std::size_t f = 0; f < coding.size(); ++f) {
        point.push_back(natural(r, static_cast<Eigen::Index>(f)));
        set_into(s, coding.factor(f).name, point.back());
      }
      reqs.push_back(request(test, s, config.seed + repeats[point]++));
    }
    return reqs;
  }

  // Which runs of a design share seeds, for the report: a reader comparing two points needs to know that
  // their difference is not the pour's noise, and that the repeats' spread is.
  static std::string seed_note(const std::vector<RunRequest>& reqs) {
    std::set<std::uint64_t> seeds;
    for (const auto& r : reqs) seeds.insert(r.options.seed);
    if (seeds.size() == 1)
      return fmt::format("Seeds: all {} runs use seed {} (common random numbers: differences between points are not "
                         "seed-to-seed noise).", reqs.size(), *seeds.begin());
    return fmt::format("Seeds: distinct design points share seed {} (common random numbers); a point run again takes "
                       "the next seed each time ({}..{}), so the spread of the repeats is seed-to-seed noise (pure error).",
                       *seeds.begin(), *std::next(seeds.begin()), *seeds.rbegin());
  }

  void screening_and_surface() {
    const ScreeningStage& sc = config.screening;
    const doe::Coding coding(sc.factors);
    const std::string response = response_of(sc.test);
    const double per_si = sc.measured.per_si, target = sc.measured.value * per_si;
    // Start from the centre of every screened range.
    for (std::size_t f = 0; f < coding.size(); ++f)
      set(coding.factor(f).name, coding.centre(f), "screening centre", coding.factor(f).low, coding.factor(f).high);

    // Stage 2: Plackett–Burman.
    const doe::Design pb = doe::plackett_burman(coding, sc.runs, sc.center_points);
    say("screening", fmt::format("{} Plackett-Burman runs of {}", pb.runs(), sc.test));
    const auto pb_requests = design_requests(sc.test, coding, pb.natural());
    const auto y_pb = run_batch(pb_requests, response, per_si);
    const Eigen::VectorXd ypb = Eigen::Map<const Eigen::VectorXd>(y_pb.data(), static_cast<Eigen::Index>(y_pb.size()));
    const auto names = coding.names();
    const auto fm = stats::fit(stats::ResponseModel::of_order(names, stats::ModelOrder::linear), pb.coded(), ypb);
    const auto a = stats::anova(fm);
    std::vector<std::size_t> significant;
    core::ReportTable runs_table{"Plackett-Burman runs", {}, {}};
    runs_table.header.push_back("run");
    for (const auto& n : names) runs_table.header.push_back(n);
    runs_table.header.push_back(fmt::format("{} ({})", response, sc.measured.unit));
    const Eigen::MatrixXd nat = pb.natural();
    for (Eigen::Index r = 0; r < nat.rows(); ++r) {
      std::vector<std::string> row{std::to_string(r + 1)};
      for (Eigen::Index f = 0; f < nat.cols(); ++f) row.push_back(fixed(nat(r, f)));
      row.push_back(fixed(ypb[r]));
      runs_table.rows.push_back(row);
    }
    core::ReportTable effects{"Screening ANOVA (first-order model, coded units)", {"factor", "effect (2b)", "F", "p", "significant"}, {}};
    json eff = json::array();
    Eigen::VectorXd b(static_cast<Eigen::Index>(coding.size()));
    for (std::size_t f = 0; f < coding.size(); ++f) {
      const double coef = fm.coefficient(stats::Term{{static_cast<int>(f)}, false});
      b[static_cast<Eigen::Index>(f)] = coef;
      const auto& row = a.terms[f];
      const bool sig = std::isfinite(row.p) && row.p < sc.alpha;
      if (sig) significant.push_back(f);
      effects.rows.push_back({names[f], fixed(2 * coef), fixed(row.f), fixed(row.p, 3), sig ? "yes" : "no"});
      eff.push_back({{"factor", names[f]}, {"effect", 2 * coef}, {"p", std::isfinite(row.p) ? json(row.p) : json(nullptr)}, {"significant", sig}});
    }
    std::sort(significant.begin(), significant.end(), [&](std::size_t i, std::size_t j) { return std::abs(b[static_cast<Eigen::Index>(i)]) > std::abs(b[static_cast<Eigen::Index>(j)]); });
    std::string sig_names;
    for (auto f : significant) sig_names += (sig_names.empty() ? "" : " > ") + names[f];
    result.report.sections.push_back({"Plackett-Burman screening", {}, {runs_table, effects},
                                      {fmt::format("Significant at alpha = {} (by |effect|): {}. R^2 = {:.4f}; the others stay at "
                                                   "the centre of their ranges.", sc.alpha, sig_names.empty() ? "none" : sig_names, a.r2),
                                       seed_note(pb_requests)}});
    // Significance limits on |effect| for the Pareto chart: the ANOVA's (t on the residual df, the
    // design orthogonal so every effect has the same standard error) and Lenth's, which needs none.
    const double se_effect = 2 * fm.standard_errors[fm.model.find_term(stats::Term{{0}, false})];
    const double t_limit = fm.df_residual > 0 && std::isfinite(se_effect) ? stats::t_quantile(1 - sc.alpha / 2, fm.df_residual) * se_effect
                                                                          : std::numeric_limits<double>::quiet_NaN();
    const auto lenth = stats::lenth_analysis(fm);
    result.summary["screening"] = {{"effects", eff}, {"significant", json::array()}, {"r2", a.r2}, {"y", y_pb},
                                   {"response", response}, {"unit", sc.measured.unit}, {"alpha", sc.alpha},
                                   {"t_limit", std::isfinite(t_limit) ? json(t_limit) : json(nullptr)},
                                   {"lenth_me", std::isfinite(lenth.margin_of_error) ? json(lenth.margin_of_error) : json(nullptr)}};
    for (auto f : significant) result.summary["screening"]["significant"].push_back(names[f]);
    say("screening", "significant: " + (sig_names.empty() ? std::string("none") : sig_names));
    if (significant.empty()) {
      result.report.sections.back().notes.push_back("No factor is significant: the chain stops after screening; the "
                                                    "parameters stay at the centre of their ranges.");
      return;
    }

    // Stage 3: steepest ascent (or descent) towards the measured value from the centre.
    std::vector<std::string> moving;
    for (auto f : significant) moving.push_back(names[f]);
    Eigen::VectorXd best_coded = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(coding.size()));
    if (config.ascent.enabled) {
      doe::SteepestPathOptions po;
      po.ascent = fm.coefficients[0] < target;  // b0 = predicted centre response
      po.step = config.ascent.step;
      po.n_steps = config.ascent.steps;
      po.moving = moving;
      const doe::Design path = doe::steepest_path(coding, b, po);
      say("steepest ascent", fmt::format("{} runs along the path", path.runs()));
      const auto path_requests = design_requests(sc.test, coding, path.natural());
      const auto y_path = run_batch(path_requests, response, per_si);
      Eigen::Index best = 0;
      double gap = INFINITY;
      core::ReportTable t{fmt::format("Steepest {} path (coded step {} on the largest effect)", po.ascent ? "ascent" : "descent", po.step), {"step"}, {}};
      for (auto f : significant) t.header.push_back(names[f]);
      t.header.push_back(fmt::format("{} ({})", response, sc.measured.unit));
      const Eigen::MatrixXd pn = path.natural();
      for (Eigen::Index r = 0; r < pn.rows(); ++r) {
        std::vector<std::string> row{std::to_string(r)};
        for (auto f : significant) row.push_back(fixed(pn(r, static_cast<Eigen::Index>(f))));
        row.push_back(fixed(y_path[static_cast<std::size_t>(r)]));
        t.rows.push_back(row);
        if (std::abs(y_path[static_cast<std::size_t>(r)] - target) < gap) {
          gap = std::abs(y_path[static_cast<std::size_t>(r)] - target);
          best = r;
        }
      }
      best_coded = path.coded().row(best).transpose();
      result.report.sections.push_back({"Steepest ascent", {}, {t}, {fmt::format("Step {} is closest to the measured {} {}.", best, fixed(target), sc.measured.unit), seed_note(path_requests)}});
      result.summary["ascent"] = {{"y", y_path}, {"best_step", best}};
    }

    // Stage 4: Box–Behnken (CCD for two factors) about the best point, inside the screened ranges.
    if (!config.box_behnken.enabled) return;
    std::vector<doe::Factor> local;
    for (auto f : significant) {
      const double hw = config.box_behnken.half_width;
      const double c = std::clamp(best_coded[static_cast<Eigen::Index>(f)], -1 + hw, 1 - hw);
      doe::Factor lf = coding.factor(f);
      lf.low = coding.to_natural(f, c - hw);
      lf.high = coding.to_natural(f, c + hw);
      local.push_back(lf);
    }
    const doe::Coding lc(local);
    // Box–Behnken needs three factors; two get a face-centred central composite, one a five-level line
    // (−1, −½, ½, 1 and the centre runs), each enough for a quadratic with lack of fit.
    auto one_factor_surface = [&] {
      Eigen::MatrixXd pts(4, 1);
      pts << -1, -0.5, 0.5, 1;
      return doe::with_center_points("five-level line", lc, pts, config.box_behnken.center_points);
    };
    const doe::Design surface = local.size() >= 3   ? doe::box_behnken(lc, config.box_behnken.center_points)
                                : local.size() == 2 ? doe::central_composite(lc, doe::CcdType::face_centred, config.box_behnken.center_points)
                                                    : one_factor_surface();
    // Non-significant factors at their centres; significant ones set per run.
    say("response surface", fmt::format("{} {} runs", surface.runs(), surface.kind()));
    const auto surface_requests = design_requests(sc.test, lc, surface.natural());
    const auto y_s = run_batch(surface_requests, response, per_si);
    const Eigen::VectorXd ys = Eigen::Map<const Eigen::VectorXd>(y_s.data(), static_cast<Eigen::Index>(y_s.size()));
    const auto quad = stats::fit(stats::ResponseModel::of_order(lc.names(), stats::ModelOrder::quadratic), surface.coded(), ys);
    const auto qa = stats::anova(quad);
    result.report.sections.push_back({"Response surface (" + surface.kind() + ")", {}, {anova_table(qa, "Response-surface ANOVA (quadratic, coded units)")},
                                      {fit_quality(qa), seed_note(surface_requests)}});

    // Stage 5: inversion to the measured value.
    InversionOptions io;
    io.seed = config.seed;
    io.tolerance = std::max(1e-6, 1e-3 * std::abs(target));
    ResponseTarget rt = model_target(response, quad, target);
    rt.spread = sc.measured.spread * per_si;
    const InversionResult inv = invert({rt}, static_cast<int>(lc.size()), io);
    const Eigen::VectorXd chosen = lc.point_to_natural(inv.chosen);
    // One factor: a point with a confidence interval; several: a surface of solutions, whose band
    // within the measurement and fit uncertainty gives each factor's range.
    std::optional<stats::InverseUncertainty> point;
    SolutionBand band;
    if (lc.size() == 1 && inv.target_reached)
      point = one_response_uncertainty(chosen, quad.gradient(inv.chosen).transpose() / lc.half_range(0), rt.spread,
                                       quad.prediction_se(inv.chosen), quad.df_residual);
    else if (inv.target_reached)
      band = solution_band({rt}, inv, static_cast<int>(lc.size()), io);
    core::ReportTable it{"Inversion to the measured value", {"factor", "calibrated", "solution set min", "solution set max", "u", "interval"}, {}};
    for (std::size_t f = 0; f < lc.size(); ++f) {
      const Eigen::Index fi = static_cast<Eigen::Index>(f);
      std::optional<double> u;
      std::optional<core::Interval> iv;
      if (point && point->identifiable) {
        u = point->standard_uncertainty[0];
        iv = confidence_interval(*point, 0, "inverse prediction from the response surface");
      } else if (band.points > 0) {
        iv = core::Interval{lc.to_natural(f, band.min[fi]), lc.to_natural(f, band.max[fi]),
                            "solution-set range (band |y - y*| <= 1.96 sqrt(sigma^2 + se^2); not a confidence interval)"};
      }
      set(lc.factor(f).name, chosen[fi], "response-surface inversion (" + inv.rule + ")", lc.factor(f).low, lc.factor(f).high, u, iv);
      const bool has_set = inv.solution_min.size() == static_cast<Eigen::Index>(lc.size());
      it.rows.push_back({lc.factor(f).name, fixed(chosen[fi]), has_set ? fixed(lc.to_natural(f, inv.solution_min[fi])) : "",
                         has_set ? fixed(lc.to_natural(f, inv.solution_max[fi])) : "", u ? fixed(*u, 3) : "",
                         iv ? fmt::format("[{}, {}]", fixed(iv->low), fixed(iv->high)) : ""});
    }
    std::vector<std::string> notes{inv.target_reached ? fmt::format("Predicted {} {} at the chosen point (target {}); {} solutions sampled.",
                                                                    fixed(inv.predicted.front()), sc.measured.unit, fixed(target), inv.solution_set.size())
                                                      : fmt::format("The target {} {} is NOT reached inside the surface's box; the best fit predicts {}.",
                                                                    fixed(target), sc.measured.unit, fixed(inv.predicted.front()))};
    if (point) notes.push_back("Interval: one factor, so the inverse is a point; u = sqrt(sigma_y^2 + se_fit^2)/|dy/dx| at the solution, "
                               "95 % interval with a t coverage factor (Welch-Satterthwaite df).");
    if (band.points > 0)
      notes.push_back(fmt::format("Interval: the inverse is a surface of solutions, so each factor's interval is its range over the {} sampled "
                                  "points of the box whose prediction is within 1.96 sqrt(sigma^2 + se_fit^2) of the measured value "
                                  "(sigma = {} {}{}); a range over a solution set, not a confidence interval. Joint calibration of "
                                  "several responses makes it a point.", band.points, fixed(rt.spread, 3), sc.measured.unit,
                                  rt.spread == 0 ? ", not stated: only the fit's error widens the band" : ""));
    result.report.sections.push_back({"Inversion", {}, {it}, notes});
    result.summary["inversion"] = {{"reached", inv.target_reached}, {"predicted", inv.predicted.front()}};
    result.summary["surface"] = surface_summary(quad, lc, inv.chosen, target, sc.test, response, sc.measured.unit);
    result.summary["surface"]["r2"] = qa.r2;
    result.summary["surface"]["kind"] = surface.kind();
  }

  void joint() {
    const JointStage& js = config.joint;
    const doe::Coding coding(js.factors);
    const doe::Design design = js.design == "ccd" ? doe::central_composite(coding, doe::CcdType::face_centred, js.center_points)
                                                  : doe::box_behnken(coding, js.center_points);
    say("joint", fmt::format("{} {} points x {} tests", design.runs(), design.kind(), js.tests.size()));
    const std::size_t k = coding.size(), m = js.tests.size();
    core::ReportSection sec{fmt::format("Joint calibration of {} responses ({}, {} points)", m, design.kind(), design.runs()), {}, {}, {}};
    core::ReportTable runs{"Joint design runs", {"run"}, {}};
    for (const auto& n : coding.names()) runs.header.push_back(n);
    const Eigen::MatrixXd nat = design.natural();
    for (Eigen::Index r = 0; r < nat.rows(); ++r) {
      runs.rows.push_back({std::to_string(r + 1)});
      for (Eigen::Index f = 0; f < nat.cols(); ++f) runs.rows.back().push_back(fixed(nat(r, f)));
    }
    std::vector<stats::FittedModel> fits;
    std::vector<ResponseTarget> targets;
    std::vector<std::string> responses;
    for (std::size_t t = 0; t < m; ++t) {
      const JointResponse& jr = js.tests[t];
      const std::string response = response_of(jr.test);
      const double per_si = jr.measured.per_si, target = jr.measured.value * per_si;
      const auto y = run_batch(design_requests(jr.test, coding, nat), response, per_si);
      const Eigen::VectorXd yv = Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(y.size()));
      runs.header.push_back(fmt::format("{} ({})", response, jr.measured.unit));
      for (std::size_t r = 0; r < y.size(); ++r) runs.rows[r].push_back(fixed(y[r]));
      fits.push_back(stats::fit(stats::ResponseModel::of_order(coding.names(), stats::ModelOrder::quadratic), design.coded(), yv));
      const auto qa = stats::anova(fits.back());
      sec.tables.push_back(anova_table(qa, fmt::format("{}: {} ANOVA (quadratic, coded units)", jr.test, response)));
      // σ_k weights the responses against each other and sets the intervals. Unstated, it is the
      // scatter of the centre runs: a lab value cannot be known better than the test repeats.
      double sigma = jr.measured.spread * per_si;
      std::string sigma_how = "measured spread";
      if (sigma == 0) {
        std::vector<double> centre;
        for (Eigen::Index r = 0; r < design.coded().rows(); ++r)
          if (design.coded().row(r).cwiseAbs().maxCoeff() < 1e-12) centre.push_back(y[static_cast<std::size_t>(r)]);
        double mean = 0, ss = 0;
        for (double v : centre) mean += v / static_cast<double>(centre.size());
        for (double v : centre) ss += (v - mean) * (v - mean);
        sigma = centre.size() > 1 ? std::sqrt(ss / static_cast<double>(centre.size() - 1)) : 0.0;
        sigma_how = fmt::format("not stated: sd of the {} centre runs", centre.size());
        if (!(sigma > 0))
          throw InputError(fmt::format("joint.tests[{}].measured.spread", t),
                           fmt::format("is not stated and the centre runs of '{}' do not scatter; state the lab measurement's spread", jr.test));
      }
      sec.notes.push_back(fmt::format("{} ({}): {} Measured {} {}, sigma = {} {} ({}).", jr.test, response, fit_quality(qa), fixed(target),
                                      jr.measured.unit, fixed(sigma, 3), jr.measured.unit, sigma_how));
      targets.push_back(model_target(response, fits.back(), target, 1 / (sigma * sigma)));
      targets.back().spread = sigma;
      responses.push_back(response);
    }
    sec.tables.insert(sec.tables.begin(), runs);

    // x̂ = argmin Σ_k ((ŷ_k − y*_k)/σ_k)²: invert()'s weighted misfit with w_k = 1/σ_k² has the same
    // minimiser. Its tolerance is 1 % of σ per response, so "reached" means every response is matched.
    double w_sum = 0;
    for (const auto& t : targets) w_sum += t.weight;
    InversionOptions io;
    io.seed = config.seed;
    io.tolerance = 0.01 * std::sqrt(static_cast<double>(m) / w_sum);
    const InversionResult inv = invert(targets, static_cast<int>(k), io);
    const Eigen::VectorXd x_nat = coding.point_to_natural(inv.chosen);
    Eigen::MatrixXd J(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(k));
    std::vector<stats::ResponseUncertainty> ru;
    double chi2 = 0;
    for (std::size_t t = 0; t < m; ++t) {
      const Eigen::VectorXd g = fits[t].gradient(inv.chosen);
      for (std::size_t f = 0; f < k; ++f) J(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(f)) = g[static_cast<Eigen::Index>(f)] / coding.half_range(f);
      ru.push_back({targets[t].spread, fits[t].prediction_se(inv.chosen), fits[t].df_residual});
      chi2 += std::pow((targets[t].predict(inv.chosen) - targets[t].target) / targets[t].spread, 2);
    }
    const stats::InverseUncertainty u = stats::inverse_uncertainty(x_nat, J, ru);
    const SolutionBand band = u.identifiable ? SolutionBand{} : solution_band(targets, inv, static_cast<int>(k), io);
    core::ReportTable ct{"Joint calibration", {"factor", "calibrated", "u", "95 % interval"}, {}};
    json jf = json::array();
    for (std::size_t f = 0; f < k; ++f) {
      const Eigen::Index fi = static_cast<Eigen::Index>(f);
      std::optional<double> uf;
      std::optional<core::Interval> iv;
      if (u.identifiable) {
        uf = u.standard_uncertainty[fi];
        iv = confidence_interval(u, fi, "joint fit, (J^T W J)^-1");
      } else if (band.points > 0) {
        iv = core::Interval{coding.to_natural(f, band.min[fi]), coding.to_natural(f, band.max[fi]),
                            "solution-set range (not unique; band |y_k - y*_k| <= 1.96 sqrt(sigma_k^2 + se_k^2); not a confidence interval)"};
      }
      set(coding.factor(f).name, x_nat[fi], fmt::format("joint calibration to {} responses", m), coding.factor(f).low, coding.factor(f).high, uf, iv);
      ct.rows.push_back({coding.factor(f).name, fixed(x_nat[fi]), uf ? fixed(*uf, 3) : "",
                         iv ? fmt::format("[{}, {}]{}", fixed(iv->low), fixed(iv->high), u.identifiable ? "" : " (range)") : ""});
      jf.push_back({{"name", coding.factor(f).name}, {"calibrated", x_nat[fi]}, {"uncertainty", uf ? json(*uf) : json(nullptr)},
                    {"interval", iv ? json::array({iv->low, iv->high}) : json(nullptr)}, {"interval_kind", iv ? json(iv->kind) : json(nullptr)}});
    }
    sec.tables.push_back(ct);
    std::string predicted;
    for (std::size_t t = 0; t < m; ++t)
      predicted += fmt::format("{}{} {} (measured {})", t ? ", " : "", responses[t], fixed(inv.predicted[t]), fixed(targets[t].target));
    sec.notes.push_back(fmt::format("Calibrated point minimises sum_k ((y_k(x) - y*_k)/sigma_k)^2 over the design box (NLopt, {} starts): "
                                    "chi^2 = {:.3g} with {} responses and {} factors; predicted {}.", io.solution_samples + 1, chi2, m, k, predicted));
    if (u.identifiable)
      sec.notes.push_back(fmt::format("Intervals: Cov(x) = (J^T W J)^-1, J the Jacobian of the fitted responses at the optimum (natural units), "
                                      "W = diag(1/(sigma_k^2 + se_k^2)); x +- {:.3g} u ({}).", u.coverage_factor,
                                      u.dof > 1e6 ? std::string("normal: the fit's error is negligible") : fixed(u.dof, 3) + " Welch-Satterthwaite df"));
    else
      sec.notes.push_back(fmt::format("The solution is NOT unique: J^T W J has rank {} < {} factors (fewer independent responses than factors), "
                                      "so the inverse is still a set of solutions. The point shown is the solution closest to the design centre; "
                                      "each interval is the factor's range over {} sampled points of the box within the measurement and fit "
                                      "uncertainty of every response, not a confidence interval.", u.rank, k, band.points));
    result.report.sections.push_back(sec);
    json jr = json::array();
    for (std::size_t t = 0; t < m; ++t) {
      jr.push_back(surface_summary(fits[t], coding, inv.chosen, targets[t].target, js.tests[t].test, responses[t], js.tests[t].measured.unit));
      jr.back()["sigma"] = targets[t].spread;
      jr.back()["r2"] = stats::anova(fits[t]).r2;
    }
    result.summary["joint"] = {{"design", design.kind()}, {"factors", jf}, {"responses", jr}, {"identifiable", u.identifiable},
                               {"rank", u.rank}, {"chi2", chi2}, {"reached", inv.target_reached}};
    say("joint", u.identifiable ? "calibrated point with intervals" : "solution is not unique (a set)");
  }

  struct Verified {
    double mean = 0, sd = 0, error = 0, ci_low = 0, ci_high = 0, z = 0;
    bool consistent = false;
    std::vector<double> y;
  };

  // The runs' mean with its 95 % t interval, and whether it agrees with the measurement: z = (ȳ − y_m) /
  // √(se² + s_m²) against ±1.96, the measurement's spread s_m counting as the uncertainty of its value.
  Verified verify(const std::string& test, const Measurement& m) {
    const VerificationStage& v = config.verification;
    const std::string response = response_of(test);
    std::vector<RunRequest> reqs;
    for (int r = 0; r < v.replicates; ++r) reqs.push_back(request(test, current, config.seed + v.seed_offset + static_cast<std::uint64_t>(r)));
    say("verification", fmt::format("{} runs of {} with new seeds", reqs.size(), test));
    Verified out;
    out.y = run_batch(reqs, response, m.per_si);
    const double target = m.value * m.per_si, spread = m.spread * m.per_si;
    double se = 0;
    if (out.y.size() >= 2) {
      const stats::SampleSummary sm = stats::summarize_sample(out.y);
      out.mean = sm.mean, out.sd = sm.sd, se = sm.se, out.ci_low = sm.ci_low, out.ci_high = sm.ci_high;
    } else {
      out.mean = out.ci_low = out.ci_high = out.y.front();
    }
    out.error = std::abs(out.mean - target) / std::abs(target);
    const double u = std::sqrt(se * se + spread * spread);
    out.z = u > 0 ? (out.mean - target) / u : std::numeric_limits<double>::quiet_NaN();
    out.consistent = std::isfinite(out.z) && std::abs(out.z) < 1.96;
    core::ReportTable t{"Verification runs", {"seed", fmt::format("{} ({})", response, m.unit)}, {}};
    for (std::size_t r = 0; r < out.y.size(); ++r) t.rows.push_back({std::to_string(reqs[r].options.seed), fixed(out.y[r])});
    const std::string verdict =
        !std::isfinite(out.z) ? "with one run and no stated spread, consistency is not tested"
        : out.consistent      ? fmt::format("consistent with the measurement (z = {:.2f}, |z| < 1.96)", out.z)
                              : fmt::format("NOT consistent with the measurement (z = {:.2f}, |z| >= 1.96)", out.z);
    result.report.sections.push_back(
        {"Verification: " + test, {}, {t},
         {fmt::format("Mean {} {} (sd {}, 95 % interval {} to {}, {} runs) against the measured {} ± {} {}: relative error {:.2f} %, {}.",
                      fixed(out.mean), m.unit, fixed(out.sd, 3), fixed(out.ci_low), fixed(out.ci_high), out.y.size(), fixed(target),
                      fixed(spread, 3), m.unit, 100 * out.error, verdict)}});
    say("verification", fmt::format("{}: mean {} ± {} {}, error {:.2f} %", test, fixed(out.mean), fixed(out.sd, 3), m.unit, 100 * out.error));
    return out;
  }

  // The chain's main response (screening, else the last sweep, else the first joint test) sets the
  // campaign's verification figures; every other joint response is verified beside it.
  void verify_all() {
    std::vector<std::pair<std::string, Measurement>> checks;
    if (config.screening.enabled) checks.push_back({config.screening.test, config.screening.measured});
    else if (!config.single_factor.empty()) checks.push_back({config.single_factor.back().test, config.single_factor.back().measured});
    if (config.joint.enabled)
      for (const auto& jr : config.joint.tests)
        if (checks.empty() || jr.test != checks.front().first) checks.push_back({jr.test, jr.measured});
    for (std::size_t c = 0; c < checks.size(); ++c) {
      const Verified v = verify(checks[c].first, checks[c].second);
      const double target = checks[c].second.value * checks[c].second.per_si;
      const Measurement& m = checks[c].second;
      const json j{{"test", checks[c].first}, {"response", response_of(checks[c].first)}, {"unit", m.unit}, {"y", v.y}, {"mean", v.mean},
                   {"sd", v.sd}, {"ci95", {v.ci_low, v.ci_high}}, {"measured", target}, {"measured_spread", m.spread * m.per_si},
                   {"z", std::isfinite(v.z) ? json(v.z) : json(nullptr)}, {"consistent", v.consistent}, {"relative_error", v.error}};
      if (c == 0) {
        result.verification_mean = v.mean, result.verification_sd = v.sd, result.verification_error = v.error;
        result.summary["verification"] = j;
      } else {
        result.summary["verification_other"].push_back(j);
      }
    }
  }

  // One table of every calibrated parameter with its uncertainty and interval.
  void calibrated_table() {
    core::ReportTable t{"Calibrated parameters", {"parameter", "value", "unit", "u", "interval", "interval kind", "stage"}, {}};
    for (const auto& p : current.parameters) {
      if (p.source != "calibrated") continue;
      t.rows.push_back({p.name, fixed(p.value), p.unit, p.uncertainty ? fixed(*p.uncertainty, 3) : "",
                        p.interval ? fmt::format("[{}, {}]", fixed(p.interval->low), fixed(p.interval->high)) : "",
                        p.interval ? p.interval->kind : "", p.stage});
    }
    result.report.sections.push_back({"Calibrated parameters", {}, {t},
                                      {"u is one standard uncertainty (first order: measurement spread and the fit's standard error at the "
                                       "solution, propagated through the fitted response's slope); a confidence interval is the estimate "
                                       "+- t u; a solution-set range is where the parameter may lie on a surface of solutions and is not a "
                                       "confidence interval. Parameters without either were not found by inverting a fit."}});
  }
};

}  // namespace

CampaignResult run_campaign(const CampaignConfig& config, const BatchRunner& runner,
                            const std::function<void(const std::string&, const std::string&)>& progress) {
  Chain chain{config, runner, progress, {}, {}, {}};
  chain.current.scaling_factor = config.scaling_factor;
  for (const auto& p : config.fixed) chain.current.set(p);
  // Swept parameters start at the middle of their sweep until their own stage calibrates them.
  for (const auto& st : config.single_factor) {
    const auto [lo, hi] = std::minmax_element(st.values.begin(), st.values.end());
    chain.set(st.parameter, 0.5 * (*lo + *hi), "sweep centre (before calibration)", *lo, *hi);
  }
  chain.result.report.title = fmt::format("demcal calibration campaign '{}' ({} profile, seed {})", config.name, config.profile, config.seed);
  for (const auto& st : config.single_factor) chain.single_factor(st);
  if (config.screening.enabled) chain.screening_and_surface();
  if (config.joint.enabled) chain.joint();
  chain.verify_all();
  chain.calibrated_table();

  if (!config.reference.empty()) {
    core::ReportSection sec{"Calibrated parameters beside the reference", {}, {}, {}};
    for (const auto& [name, printed] : config.reference) {
      bool found = false;
      for (const auto& p : chain.current.parameters)
        if (p.name == name) {
          sec.comparisons.push_back(core::compare(name, p.value, printed, p.unit, p.stage));
          found = true;
        }
      if (!found) sec.notes.push_back("reference " + name + " = " + printed + ": no such parameter in the set");
    }
    chain.result.report.sections.push_back(sec);
  }
  core::ParameterSet& out = chain.current;
  out.provenance.demcal_version = demcal::version;
  out.provenance.config_hash = core::content_hash(config.canonical_text);
  out.provenance.seeds.assign(chain.seeds.begin(), chain.seeds.end());
  out.provenance.inputs = {"campaign config '" + config.name + "'"};
  out.provenance.notes = fmt::format("demcal calibrate, {} profile; verification: mean {:.6g} ± {:.3g}, relative error {:.4f}",
                                     config.profile, chain.result.verification_mean, chain.result.verification_sd,
                                     chain.result.verification_error);
  chain.result.parameters = out;
  chain.result.summary["parameters"] = out;
  return chain.result;
}

}  // namespace demcal::calib
