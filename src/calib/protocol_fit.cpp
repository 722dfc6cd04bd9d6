#include "demcal/calib/protocol_fit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>

#include "demcal/calib/replicates.hpp"
#include "demcal/core/error.hpp"
#include "demcal/lab/registry.hpp"
#include "demcal/stats/distributions.hpp"
#include "demcal/stats/sample_summary.hpp"

namespace demcal::calib {

using core::InputError;

namespace {

TestFactory factory_or_default(const TestFactory& factory) {
  if (factory) return factory;
  return [](const std::string& test, const nlohmann::json& config) { return lab::make_virtual_test(test, config); };
}

// The config with the setting at `value`: a top-level key, or a JSON pointer when it starts with '/'.
nlohmann::json with_setting(nlohmann::json config, const std::string& key, double value) {
  if (!config.is_object()) throw InputError("--config", "must be a JSON object to take --protocol " + key);
  if (key.front() != '/') {
    config[key] = value;
    return config;
  }
  try {
    config[nlohmann::json::json_pointer(key)] = value;
  } catch (const nlohmann::json::exception& e) {
    throw InputError("--protocol", fmt::format("'{}' is not a usable JSON pointer into the config: {}", key, e.what()));
  }
  return config;
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// The range and the grid size, then the test built with the setting at both ends of the range, so a key its
// config refuses stops before any run.
std::unique_ptr<lab::VirtualTest> check_setting(const TestFactory& make, const ProtocolSweep& s) {
  if (s.protocol.empty()) throw InputError("--protocol", "give the config key to infer, e.g. drop_height");
  if (!std::isfinite(s.low) || !std::isfinite(s.high) || !(s.low < s.high))
    throw InputError("--range", fmt::format("[{}, {}] must be two finite numbers LO < HI", s.low, s.high));
  core::require_in_range("--points", static_cast<long long>(s.points), 3LL, static_cast<long long>(max_protocol_points));
  auto test = make(s.base.test, s.base.config);  // a bad test name or config keeps its own error
  for (double value : {s.low, s.high}) {
    try {
      test = make(s.base.test, with_setting(s.base.config, s.protocol, value));
    } catch (const InputError& e) {
      throw InputError("--protocol", fmt::format("{} = {:g} is refused by the {} test's config ({}: {}); --protocol must "
                                                 "name a numeric setting the test's --config accepts, in its unit",
                                                 s.protocol, value, s.base.test, e.field(), e.problem()));
    }
  }
  return test;
}

void check_sweep(const ProtocolSweep& s, const lab::VirtualTest& test) {
  if (s.values.size() < 2) throw InputError("--values", "needs at least 2 values of the swept parameter (m − 1 ≥ 1 df)");
  auto factors = test.factors();
  for (const auto& f : test.optional_factors()) factors.push_back(f);
  if (std::find(factors.begin(), factors.end(), s.parameter) == factors.end())
    throw InputError("--parameter", fmt::format("the {} test does not read '{}'; it reads {}", s.base.test, s.parameter, joined(factors)));
  const auto& params = s.base.params.parameters;
  if (std::none_of(params.begin(), params.end(), [&](const core::Parameter& p) { return p.name == s.parameter; }))
    throw InputError("--parameter", fmt::format("'{}' is not in the parameter set", s.parameter));
  for (double x : s.values) (void)core::make_parameter(s.parameter, x, "--values");
  for (std::size_t i = 0; i < s.values.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (s.values[i] == s.values[k]) throw InputError("--values", fmt::format("{:g} is given twice", s.values[i]));
  const auto responses = test.responses();
  if (std::find(responses.begin(), responses.end(), s.response) == responses.end())
    throw InputError("--response", fmt::format("the {} test has no response '{}'; it has {}", s.base.test, s.response, joined(responses)));
}

void check_cost(const ProtocolSweep& s, const ProtocolGridOptions& o) {
  core::require_in_range("--replicates", static_cast<long long>(o.replicates), 2LL, static_cast<long long>(max_replicates));
  const long runs = static_cast<long>(s.points) * static_cast<long>(s.values.size()) * o.replicates;
  if (runs > o.max_runs)
    throw InputError("--max-runs", fmt::format("--points {} × {} --values × --replicates {} = {} runs exceed the limit of {}; "
                                               "lower --points, --replicates or the number of --values, or raise --max-runs",
                                               s.points, s.values.size(), o.replicates, runs, o.max_runs));
}

core::ParameterSet with_value(const core::ParameterSet& base, const std::string& name, double x) {
  core::ParameterSet s = base;
  core::Parameter p = base.get(name);
  p.value = x;
  p.source = "fixed";
  p.stage = "protocol-fit sweep value";
  s.set(p);
  return s;
}

}  // namespace

ProtocolGrid run_protocol_grid(const ProtocolSweep& sweep, const ProtocolGridOptions& options) {
  const TestFactory make = factory_or_default(options.factory);
  ProtocolGrid grid;
  grid.sweep = sweep;
  const auto test = check_setting(make, sweep);
  if (grid.sweep.response.empty()) grid.sweep.response = test->responses().front();
  check_sweep(grid.sweep, *test);
  check_cost(grid.sweep, options);
  ReplicateOptions ro;
  ro.replicates = options.replicates;
  ro.jobs = options.jobs;
  ro.store_path = options.store_path;
  ro.factory = options.factory;
  const auto start = std::chrono::steady_clock::now();
  const int K = sweep.points;
  for (int k = 0; k < K; ++k) {
    const double p = sweep.low + (sweep.high - sweep.low) * k / (K - 1);
    grid.protocol_values.push_back(p);
    RunRequest request = sweep.base;
    request.config = with_setting(sweep.base.config, sweep.protocol, p);
    grid.runs.emplace_back();
    for (double x : sweep.values) {
      request.params = with_value(sweep.base.params, sweep.parameter, x);
      const ReplicateSet set = run_replicates(request, ro);
      const auto r = std::find_if(set.responses.begin(), set.responses.end(),
                                  [&](const ResponseReplicates& rr) { return rr.name == grid.sweep.response; });
      grid.unit = r->unit;
      grid.seeds = set.seeds;
      grid.runs.back().push_back(r->values);
    }
    grid.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (options.progress) options.progress({k + 1, K, p, grid.wall_seconds});
  }
  return grid;
}

void check_reference(const ProtocolReference& reference, std::size_t values) {
  if (reference.y.size() != values)
    throw InputError("--reference", fmt::format("has {} values; needs one per --values entry ({})", reference.y.size(), values));
  for (double y : reference.y)
    if (!std::isfinite(y)) throw InputError("--reference", fmt::format("{} is not a finite number", y));
  if (reference.sd.size() > 1 && reference.sd.size() != values)
    throw InputError("--reference-sd", fmt::format("has {} values; give one for all or one per --values entry ({})",
                                                   reference.sd.size(), values));
  for (double sd : reference.sd)
    if (!std::isfinite(sd) || sd < 0) throw InputError("--reference-sd", fmt::format("{} must be a finite sd ≥ 0", sd));
}

void check_fit_options(const ProtocolFitOptions& options, int points) {
  core::require_in_range("--degree", static_cast<long long>(options.degree), 1LL, 3LL);
  if (points < options.degree + 1)
    throw InputError("--degree", fmt::format("a polynomial of degree {} needs --points ≥ {}; the grid has {}", options.degree,
                                             options.degree + 1, points));
  if (!(options.level > 0 && options.level < 1)) throw InputError("level", fmt::format("{} must lie in (0, 1)", options.level));
  if (!(options.alpha > 0 && options.alpha < 1)) throw InputError("alpha", fmt::format("{} must lie in (0, 1)", options.alpha));
  core::require_in_range("scan_points", static_cast<long long>(options.scan_points), 11LL, 100001LL);
}

namespace {

Eigen::VectorXd basis(double u, int degree) {
  Eigen::VectorXd v(degree + 1);
  v[0] = 1;
  for (int d = 1; d <= degree; ++d) v[d] = v[d - 1] * u;
  return v;
}

// The seeds' polynomials in u at x_i and the variance terms of the header (X: K × (d + 1), A = (XᵀX)⁻¹Xᵀ).
ProtocolSmoothing smooth(const std::vector<std::vector<std::vector<double>>>& runs, std::size_t i, const Eigen::MatrixXd& X,
                         const Eigen::MatrixXd& A) {
  const auto K = X.rows(), dof = X.cols();
  const auto N = static_cast<Eigen::Index>(runs[0][i].size());
  Eigen::MatrixXd Y(K, N);
  for (Eigen::Index k = 0; k < K; ++k)
    for (Eigen::Index j = 0; j < N; ++j) Y(k, j) = runs[static_cast<std::size_t>(k)][i][static_cast<std::size_t>(j)];
  const Eigen::MatrixXd C = A * Y;
  ProtocolSmoothing s;
  s.coefficients = C.rowwise().mean();
  const Eigen::MatrixXd D = C.colwise() - s.coefficients;
  s.coefficient_cov = D * D.transpose() / static_cast<double>(N - 1);
  const Eigen::MatrixXd within = Y.colwise() - Y.rowwise().mean();
  s.pooled_sd = std::sqrt(within.squaredNorm() / static_cast<double>(K * (N - 1)));
  const Eigen::MatrixXd E = Y - X * C;
  const Eigen::VectorXd mean_residual = E.rowwise().mean();
  const double noise = (E.colwise() - mean_residual).squaredNorm() / static_cast<double>(N * (N - 1));
  const double misfit = mean_residual.squaredNorm();
  const auto lof_df = static_cast<double>(K - dof);
  s.largest_residual = mean_residual.cwiseAbs().maxCoeff();
  s.misfit_sd = lof_df > 0 ? std::sqrt(std::max(0.0, misfit - noise) / lof_df) : 0.0;
  // Without replicate noise (a deterministic test) there is nothing to test the misfit against; it still enters B.
  s.lack_of_fit_p = lof_df > 0 && noise > 0 ? stats::f_upper_tail(misfit / noise, lof_df, lof_df * static_cast<double>(N - 1))
                                            : std::nan("");
  return s;
}

// The minimum of f on [a, b] by golden section (f unimodal there: the bracket is one scan step either side).
double golden_minimum(const std::function<double(double)>& f, double a, double b) {
  const double r = (std::sqrt(5.0) - 1) / 2;
  double c = b - r * (b - a), d = a + r * (b - a), fc = f(c), fd = f(d);
  for (int it = 0; it < 80 && b - a > 1e-12 * (std::abs(a) + std::abs(b) + 1e-300); ++it) {
    if (fc < fd) {
      b = d, d = c, fd = fc, c = b - r * (b - a), fc = f(c);
    } else {
      a = c, c = d, fc = fd, d = a + r * (b - a), fd = f(d);
    }
  }
  return fc < fd ? c : d;
}

// The p between `outside` and `inside` where f crosses `level` (f(outside) > level ≥ f(inside)), by bisection.
double crossing(const std::function<double(double)>& f, double outside, double inside, double level) {
  for (int it = 0; it < 60; ++it) {
    const double mid = (outside + inside) / 2;
    (f(mid) > level ? outside : inside) = mid;
  }
  return inside;
}

void locate_best_and_interval(ProtocolFit& fit, double lo, double hi, int scan_points) {
  const auto chi2 = [&fit](double p) { return fit.chi2(p); };
  for (int s = 0; s < scan_points; ++s) {
    fit.scan_p.push_back(lo + (hi - lo) * s / (scan_points - 1));
    fit.scan_chi2.push_back(chi2(fit.scan_p.back()));
  }
  const auto n = fit.scan_p.size();
  const auto at = static_cast<std::size_t>(std::min_element(fit.scan_chi2.begin(), fit.scan_chi2.end()) - fit.scan_chi2.begin());
  const double refined = golden_minimum(chi2, fit.scan_p[at > 0 ? at - 1 : 0], fit.scan_p[std::min(at + 1, n - 1)]);
  fit.best = chi2(refined) < fit.scan_chi2[at] ? refined : fit.scan_p[at];
  fit.chi2_min = chi2(fit.best);
  const double level = fit.chi2_min + stats::chi2_quantile(fit.level, 1);
  std::size_t first = n, last = 0;
  for (std::size_t s = 0; s < n; ++s)
    if (fit.scan_chi2[s] <= level) first = std::min(first, s), last = s;
  for (std::size_t s = first; s <= last; ++s) fit.disjoint = fit.disjoint || fit.scan_chi2[s] > level;
  fit.open_low = first == 0;
  fit.open_high = last == n - 1;
  fit.low = fit.open_low ? lo : crossing(chi2, fit.scan_p[first - 1], std::min(fit.scan_p[first], fit.best), level);
  fit.high = fit.open_high ? hi : crossing(chi2, fit.scan_p[last + 1], std::max(fit.scan_p[last], fit.best), level);
}

}  // namespace

std::vector<ProtocolCurvePoint> ProtocolFit::curve_at(double p) const {
  const double u = (p - p_mid) / p_half;
  const Eigen::VectorXd v = basis(u, degree);
  const double leverage = v.dot(xtx_inverse * v);
  std::vector<ProtocolCurvePoint> out;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const ProtocolSmoothing& s = smoothing[i];
    const double seeds = v.dot(s.coefficient_cov * v), independent = s.pooled_sd * s.pooled_sd * leverage;
    const double variance = std::max(seeds, independent) / replicates + s.misfit_sd * s.misfit_sd;
    out.push_back({x[i], v.dot(s.coefficients), std::sqrt(variance), reference[i], reference_sd[i]});
  }
  return out;
}

double ProtocolFit::chi2(double p) const {
  double sum = 0;
  for (const auto& c : curve_at(p)) sum += c.miss() * c.miss() / (c.model_sd * c.model_sd + c.reference_sd * c.reference_sd);
  return sum;
}

ProtocolFit fit_protocol(const ProtocolGrid& grid, const ProtocolReference& reference, const ProtocolFitOptions& options) {
  const ProtocolSweep& sweep = grid.sweep;
  const std::size_t m = sweep.values.size();
  check_reference(reference, m);
  const auto K = static_cast<Eigen::Index>(grid.protocol_values.size());
  check_fit_options(options, static_cast<int>(K));
  ProtocolFit fit;
  fit.degree = options.degree;
  fit.replicates = static_cast<int>(grid.seeds.size());
  fit.level = options.level;
  fit.alpha = options.alpha;
  fit.p_mid = (sweep.low + sweep.high) / 2;
  fit.p_half = (sweep.high - sweep.low) / 2;
  Eigen::MatrixXd X(K, options.degree + 1);
  for (Eigen::Index k = 0; k < K; ++k)
    X.row(k) = basis((grid.protocol_values[static_cast<std::size_t>(k)] - fit.p_mid) / fit.p_half, options.degree).transpose();
  fit.xtx_inverse = (X.transpose() * X).inverse();
  const Eigen::MatrixXd A = fit.xtx_inverse * X.transpose();
  fit.x = sweep.values;
  fit.reference = reference.y;
  fit.reference_exact = reference.sd.empty();
  for (std::size_t i = 0; i < m; ++i) {
    fit.reference_sd.push_back(reference.sd.empty() ? 0.0 : reference.sd.size() == 1 ? reference.sd[0] : reference.sd[i]);
    fit.smoothing.push_back(smooth(grid.runs, i, X, A));
    if (fit.smoothing.back().pooled_sd == 0 && fit.reference_sd.back() == 0)
      throw InputError("--reference-sd", fmt::format(
          "demcal's {} replicates at {} = {:g} do not vary (a deterministic test), so there is no noise to weigh the misses "
          "by; state the reference's own sd with --reference-sd (one value, or one per --values entry, in the reference's unit)",
          fit.replicates, sweep.parameter, sweep.values[i]));
  }
  locate_best_and_interval(fit, sweep.low, sweep.high, options.scan_points);
  fit.df = static_cast<int>(m) - 1;
  fit.p_value = stats::chi2_upper_tail(fit.chi2_min, fit.df);
  fit.inadequate_smoothing = m;
  for (std::size_t i = 0; i < m && fit.inadequate_smoothing == m; ++i) {
    const ProtocolSmoothing& sm = fit.smoothing[i];
    const double noise_variance = sm.pooled_sd * sm.pooled_sd / fit.replicates + fit.reference_sd[i] * fit.reference_sd[i];
    if (sm.misfit_sd * sm.misfit_sd > noise_variance) fit.inadequate_smoothing = i;
  }
  fit.reproduces = fit.p_value >= fit.alpha && fit.inadequate_smoothing == m;
  fit.curve = fit.curve_at(fit.best);
  for (std::size_t i = 1; i < m; ++i)
    if (std::abs(fit.curve[i].miss()) > std::abs(fit.curve[fit.largest_miss].miss())) fit.largest_miss = i;
  return fit;
}

namespace {

std::string notes(const ProtocolGrid& grid, const ProtocolFit& fit, double per_si, const std::string& unit) {
  const ProtocolSweep& s = grid.sweep;
  std::string out;
  const double range = s.high - s.low;
  if (fit.best - s.low < 1e-6 * range || s.high - fit.best < 1e-6 * range)
    out += fmt::format("\nThe best value lies at the end of the range: χ² still falls beyond it (widen --range).");
  if (fit.open_low || fit.open_high)
    out += fmt::format("\nThe interval is open: it reaches the range's {} end, so the data do not bound {} there within [{:g}, {:g}].",
                       fit.open_low && fit.open_high ? "low and high" : fit.open_low ? "low" : "high", s.protocol, s.low, s.high);
  if (fit.disjoint)
    out += fmt::format("\nThe values within Δχ² are not one stretch of {}: another part of the range fits as well; the hull is given.",
                       s.protocol);
  for (std::size_t i = 0; i < fit.x.size(); ++i)
    if (fit.smoothing[i].lack_of_fit_p < fit.alpha)
      out += fmt::format("\nAt {} = {:g} the degree-{} polynomial in {} misses demcal's grid means beyond their noise (largest "
                         "residual {:.3g} {}, p = {:.3g}); its misfit sd {:.3g} {} is part of the model's sd.",
                         s.parameter, fit.x[i], fit.degree, s.protocol, fit.smoothing[i].largest_residual * per_si, unit,
                         fit.smoothing[i].lack_of_fit_p, fit.smoothing[i].misfit_sd * per_si, unit);
  if (fit.reference_exact)
    out += "\nNo --reference-sd: the reference is taken as exact, and the misses are weighed by demcal's noise alone.";
  return out;
}

}  // namespace

std::string protocol_verdict(const ProtocolGrid& grid, const ProtocolFit& fit, double per_si, const std::string& unit) {
  const ProtocolSweep& s = grid.sweep;
  const ProtocolCurvePoint& worst = fit.curve[fit.largest_miss];
  const std::string miss = fmt::format("the largest miss is {:+.3g} {} at {} = {:g} (demcal {:.4g} ± {:.2g}, reference {:.4g}{})",
                                       worst.miss() * per_si, unit, s.parameter, worst.x, worst.model * per_si,
                                       worst.model_sd * per_si, worst.reference * per_si,
                                       worst.reference_sd > 0 ? fmt::format(" ± {:.2g}", worst.reference_sd * per_si) : "");
  std::string out;
  if (fit.reproduces)
    out = fmt::format("{} = {:.4g} ({:g} % interval {:.4g} … {:.4g}) reproduces the curve within its noise: χ² = {:.3g} on {} df, "
                      "p = {:.3g}; {}.",
                      s.protocol, fit.best, fit.level * 100, fit.low, fit.high, fit.chi2_min, fit.df, fit.p_value, miss);
  else if (fit.p_value >= fit.alpha) {
    const std::size_t i = fit.inadequate_smoothing;
    const ProtocolSmoothing& sm = fit.smoothing[i];
    out = fmt::format("Undecided: χ² = {:.3g} on {} df (p = {:.3g}) at {} = {:.4g} is small only because the degree-{} polynomial "
                      "in {} does not follow demcal's response: at {} = {:g} it misses the grid by up to {:.3g} {} (misfit sd "
                      "{:.3g} {}, against a noise sd of {:.3g} {}), and that misfit fills the model's sd. Narrow --range, or raise "
                      "--points or --degree; {}.",
                      fit.chi2_min, fit.df, fit.p_value, s.protocol, fit.best, fit.degree, s.protocol, s.parameter, fit.x[i],
                      sm.largest_residual * per_si, unit, sm.misfit_sd * per_si, unit,
                      std::sqrt(sm.pooled_sd * sm.pooled_sd / fit.replicates + fit.reference_sd[i] * fit.reference_sd[i]) * per_si,
                      unit, miss);
  } else
    out = fmt::format("No value of {} in [{:g}, {:g}] reproduces the curve: residual χ² {:.3g} on {} df (p = {:.3g}) at the best "
                      "value {:.4g}; {}.",
                      s.protocol, s.low, s.high, fit.chi2_min, fit.df, fit.p_value, fit.best, miss);
  return out + notes(grid, fit, per_si, unit);
}

nlohmann::json to_json(const ProtocolGrid& grid, const ProtocolFit& fit) {
  const ProtocolSweep& s = grid.sweep;
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t k = 0; k < grid.protocol_values.size(); ++k) {
    nlohmann::json mean = nlohmann::json::array(), se = nlohmann::json::array();
    for (const auto& values : grid.runs[k]) {
      const stats::SampleSummary summary = stats::summarize_sample(values);
      mean.push_back(summary.mean);
      se.push_back(summary.se);
    }
    rows.push_back({{"protocol_value", grid.protocol_values[k]}, {"mean", mean}, {"se", se}});
  }
  nlohmann::json smoothing = nlohmann::json::array(), curve = nlohmann::json::array();
  for (const auto& sm : fit.smoothing)
    smoothing.push_back({{"pooled_sd", sm.pooled_sd}, {"misfit_sd", sm.misfit_sd}, {"largest_residual", sm.largest_residual},
                         {"lack_of_fit_p", std::isnan(sm.lack_of_fit_p) ? nlohmann::json(nullptr) : nlohmann::json(sm.lack_of_fit_p)}});
  for (const auto& c : fit.curve)
    curve.push_back({{"x", c.x}, {"model", c.model}, {"model_sd", c.model_sd}, {"reference", c.reference},
                     {"reference_sd", c.reference_sd}, {"miss", c.miss()}});
  return {{"test", s.base.test}, {"parameter", s.parameter}, {"values", s.values}, {"response", s.response}, {"unit", grid.unit},
          {"protocol", s.protocol}, {"range", {s.low, s.high}}, {"points", grid.protocol_values.size()}, {"seeds", grid.seeds},
          {"profile", s.base.options.profile}, {"wall_seconds", grid.wall_seconds}, {"grid", rows},
          {"degree", fit.degree}, {"smoothing", smoothing},
          {"best", {{"value", fit.best}, {"interval", {fit.low, fit.high}}, {"open_low", fit.open_low},
                    {"open_high", fit.open_high}, {"disjoint", fit.disjoint}, {"level", fit.level}}},
          {"chi2", fit.chi2_min}, {"df", fit.df}, {"p_value", fit.p_value}, {"alpha", fit.alpha}, {"reproduces", fit.reproduces},
          {"smoothing_adequate", fit.inadequate_smoothing == fit.x.size()},
          {"reference_exact", fit.reference_exact}, {"curve", curve}};
}

}  // namespace demcal::calib
