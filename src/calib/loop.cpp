#include "demcal/calib/loop.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <set>

#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/core/quantity.hpp"
#include "demcal/lab/effects.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/registry.hpp"
#include "demcal/stats/distributions.hpp"
#include "demcal/stats/residual_structure.hpp"
#include "loop_internal.hpp"

namespace demcal::calib {

using core::InputError;
using detail::pval;
using nlohmann::json;

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
// A fit stops when a step lowers χ² by less than this, or after this many rejected steps in a row:
// far below the χ² differences the loop's decisions rest on (a parameter's 1σ is Δχ² = 1, an effect is
// adopted for ΔAIC ≤ −10), while each further step costs a run per condition, and a seed clump's
// response is rough at the scale of Δχ² ~ 0.1 (where its landings change contact order).
constexpr double chi2_tolerance = 0.1;
constexpr int max_rejected_steps = 6;  // λ grows 4× per rejection, to 4096× in all

// ------------------------------------------------------------------------------------ the problem

struct Problem {
  const LoopConfig& config;
  const MeasurementData& data;
  const BatchRunner& runner;
  std::vector<std::size_t> group_of;             // record → group (distinct test + conditions)
  std::vector<std::size_t> group_record;         // group → a representative record
  std::vector<std::string> response_of;          // record → response name
  std::vector<std::string> tests;                // distinct tests in record order
  int evaluations = 0;
  int runs_made = 0, runs_reused = 0;
  // Every run made, by group and parameter values: a refit or a candidate that comes back to a
  // point already run (the full fit's estimate, its Jacobian's steps) reuses the result.
  std::map<std::string, lab::Responses> runs;

  Problem(const LoopConfig& c, const MeasurementData& d, const BatchRunner& r) : config(c), data(d), runner(r) {
    std::map<std::string, std::size_t> key_to_group;
    for (std::size_t i = 0; i < d.records.size(); ++i) {
      const auto& rec = d.records[i];
      if (std::find(tests.begin(), tests.end(), rec.test) == tests.end()) tests.push_back(rec.test);
      const std::string key = json{{"t", rec.test}, {"c", rec.conditions}}.dump();
      auto [it, fresh] = key_to_group.emplace(key, group_record.size());
      if (fresh) group_record.push_back(i);
      group_of.push_back(it->second);
      const auto t = lab::make_virtual_test(rec.test, c.test_configs.count(rec.test) ? c.test_configs.at(rec.test) : json::object());
      const auto responses = t->responses();
      const std::string resp = rec.response.empty() ? responses.front() : rec.response;
      if (std::find(responses.begin(), responses.end(), resp) == responses.end())
        throw InputError(fmt::format("records[{}].response", i), fmt::format("test '{}' has no response '{}'", rec.test, resp));
      response_of.push_back(resp);
    }
  }

  core::ParameterSet params_at(const std::vector<FreeParameter>& free, const std::vector<double>& theta) const {
    core::ParameterSet p;
    for (const auto& f : config.fixed) p.set(f);
    for (std::size_t j = 0; j < free.size(); ++j) p.set(core::make_parameter(free[j].name, theta[j], "parameters." + free[j].name));
    return p;
  }

  // Predictions of every record whose group is in `groups` (others NaN).
  std::vector<double> predict(const std::vector<FreeParameter>& free, const std::vector<double>& theta,
                              const std::vector<std::size_t>& groups) {
    const core::ParameterSet p = params_at(free, theta);
    std::string point;
    for (std::size_t j = 0; j < free.size(); ++j) point += fmt::format("{}={:.17g};", free[j].name, theta[j]);
    std::vector<RunRequest> reqs;
    std::vector<std::string> keys;
    for (std::size_t g : groups) {
      std::string key = fmt::format("{}|{}", g, point);
      if (runs.count(key)) {
        ++runs_reused;
        continue;
      }
      reqs.push_back(record_request(config, data.records[group_record[g]], p));
      keys.push_back(std::move(key));
    }
    if (!reqs.empty()) {
      const auto out = runner(reqs);
      for (std::size_t a = 0; a < keys.size(); ++a) runs.emplace(keys[a], lab::Responses{out[a].values, {}});
      runs_made += static_cast<int>(reqs.size());
    }
    ++evaluations;
    std::vector<double> y(data.records.size(), nan);
    for (std::size_t i = 0; i < data.records.size(); ++i)
      if (std::find(groups.begin(), groups.end(), group_of[i]) != groups.end())
        y[i] = runs.at(fmt::format("{}|{}", group_of[i], point)).value(response_of[i]);
    return y;
  }

  // "rebound at drop_height 0.05" (SI), for reports.
  std::string describe(std::size_t g) const {
    const auto& rec = data.records[group_record[g]];
    std::vector<std::string> c;
    for (const auto& [name, v] : rec.conditions) c.push_back(fmt::format("{} {:.4g}", name, v));
    return c.empty() ? rec.test : fmt::format("{} at {}", rec.test, fmt::join(c, ", "));
  }

  std::vector<std::size_t> all_groups() const {
    std::vector<std::size_t> g(group_record.size());
    for (std::size_t k = 0; k < g.size(); ++k) g[k] = k;
    return g;
  }

  double chi2(const std::vector<double>& y) const {
    double s = 0;
    for (std::size_t i = 0; i < y.size(); ++i)
      if (!std::isnan(y[i])) s += std::pow((data.records[i].value - y[i]) / data.records[i].uncertainty, 2);
    return s;
  }

  // Standardized residuals of the records in `groups` (others skipped), in record order.
  Eigen::VectorXd residuals(const std::vector<double>& y) const {
    std::vector<double> r;
    for (std::size_t i = 0; i < y.size(); ++i)
      if (!std::isnan(y[i])) r.push_back((data.records[i].value - y[i]) / data.records[i].uncertainty);
    return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
  }

  // Least squares over the box by Levenberg–Marquardt in coded units u ∈ [0, 1]^k, with a forward-
  // difference Jacobian (k model evaluations per iteration) and steps clipped to the box: the
  // problem is a sum of squares of smooth responses, which Gauss–Newton solves in a few iterations
  // where a derivative-free method spends its budget crawling along the valley between correlated
  // parameters (restitution and an effect that also removes energy). Returns θ (SI).
  // The last Jacobian of the standardized residuals (∂r/∂θ, SI) goes to *jacobian when given.
  std::vector<double> fit(const std::vector<FreeParameter>& free, const std::vector<double>& start,
                          const std::vector<std::size_t>& groups, int max_evals, Eigen::MatrixXd* jacobian = nullptr) {
    const std::size_t k = free.size();
    if (k == 0) return {};
    auto theta_of = [&](const Eigen::VectorXd& u) {
      std::vector<double> t(k);
      for (std::size_t j = 0; j < k; ++j) t[j] = free[j].low + std::clamp(u(static_cast<Eigen::Index>(j)), 0.0, 1.0) * (free[j].high - free[j].low);
      return t;
    };
    Eigen::VectorXd u(static_cast<Eigen::Index>(k));
    for (std::size_t j = 0; j < k; ++j) u(static_cast<Eigen::Index>(j)) = std::clamp((start[j] - free[j].low) / (free[j].high - free[j].low), 0.0, 1.0);
    int evals = 0;
    auto eval = [&](const Eigen::VectorXd& x) {
      ++evals;
      return residuals(predict(free, theta_of(x), groups));
    };
    Eigen::VectorXd r = eval(u);
    double chi2 = r.squaredNorm(), lambda = 1e-3;
    // 2 % of each range: a DEM response is smooth only above the scale of its time discretization
    // (the phase of an impact within a step moves the rebound by ~0.1 %), so a finer difference
    // would differentiate that noise.
    constexpr double h = 0.02;
    while (evals + static_cast<int>(k) + 1 <= max_evals) {
      Eigen::MatrixXd J(r.size(), static_cast<Eigen::Index>(k));
      for (std::size_t j = 0; j < k; ++j) {
        Eigen::VectorXd x = u;
        const Eigen::Index jj = static_cast<Eigen::Index>(j);
        const double step = x(jj) + h <= 1.0 ? h : -h;  // stay inside the box
        x(jj) += step;
        J.col(jj) = (eval(x) - r) / step;
      }
      if (jacobian) {
        *jacobian = J;
        for (std::size_t j = 0; j < k; ++j) jacobian->col(static_cast<Eigen::Index>(j)) /= free[j].high - free[j].low;
      }
      const Eigen::MatrixXd A = J.transpose() * J;
      const Eigen::VectorXd g = J.transpose() * r;
      bool improved = false;
      for (int rejected = 0; rejected < max_rejected_steps && evals < max_evals; ++rejected) {
        Eigen::MatrixXd M = A;
        M.diagonal() += lambda * (A.diagonal().array() + 1e-12).matrix();
        const Eigen::VectorXd x = (u - M.ldlt().solve(g)).cwiseMax(0.0).cwiseMin(1.0);
        // Converged when the linear model promises less than the tolerance: a smaller step would
        // promise even less, and each costs a run per condition.
        if ((x - u).norm() < 1e-7 || chi2 - (r + J * (x - u)).squaredNorm() < chi2_tolerance) break;
        const Eigen::VectorXd rx = eval(x);
        const double cx = rx.squaredNorm();
        if (cx < chi2) {
          improved = (chi2 - cx) > chi2_tolerance && (x - u).norm() > 1e-6;
          u = x, r = rx, chi2 = cx;
          lambda = std::max(1e-7, lambda / 3);
          break;
        }
        lambda *= 4;
      }
      if (!improved) break;
    }
    return theta_of(u);
  }
};

void analyse(Problem& pr, ModelFit& m, double alpha, double structure_alpha) {
  const auto& recs = pr.data.records;
  const std::size_t n = recs.size();
  m.n = static_cast<int>(n);
  m.k = static_cast<int>(m.free.size());
  m.residual.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) m.residual[i] = (recs[i].value - m.predicted[i]) / recs[i].uncertainty;
  m.chi2 = pr.chi2(m.predicted);
  m.aic = m.chi2 + 2.0 * m.k;
  m.bic = m.chi2 + m.k * std::log(static_cast<double>(n));
  const double dof = static_cast<double>(m.n - m.k);
  m.chi2_p = dof > 0 ? stats::chi2_upper_tail(m.chi2, dof) : nan;
  // Lack of fit against replicates, when every record has them.
  bool all_reps = true;
  double ss_pe = 0, ss_lof = 0, df_pe = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (recs[i].replicates.size() < 2) all_reps = false;
    for (double y : recs[i].replicates) ss_pe += std::pow(y - recs[i].value, 2);
    df_pe += static_cast<double>(recs[i].replicates.size()) - 1;
    ss_lof += static_cast<double>(recs[i].replicates.size()) * std::pow(recs[i].value - m.predicted[i], 2);
  }
  if (all_reps && dof > 0 && df_pe > 0 && ss_pe > 0) {
    m.lof_f = (ss_lof / dof) / (ss_pe / df_pe);
    m.lof_p = stats::f_upper_tail(m.lof_f, dof, df_pe);
  }
  // Structure.
  m.structure.clear();
  std::vector<double> ps;
  for (const auto& test : pr.tests) {
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < n; ++i)
      if (recs[i].test == test) idx.push_back(i);
    Eigen::VectorXd r(static_cast<Eigen::Index>(idx.size())), yhat(r.size());
    for (std::size_t a = 0; a < idx.size(); ++a) r(static_cast<Eigen::Index>(a)) = m.residual[idx[a]], yhat(static_cast<Eigen::Index>(a)) = m.predicted[idx[a]];
    std::vector<std::pair<std::string, Eigen::VectorXd>> covariates;
    for (const auto& [name, v] : recs[idx.front()].conditions) {
      Eigen::VectorXd x(r.size());
      for (std::size_t a = 0; a < idx.size(); ++a) x(static_cast<Eigen::Index>(a)) = recs[idx[a]].conditions.at(name);
      covariates.emplace_back(name, x);
    }
    covariates.emplace_back("prediction", yhat);
    for (const auto& [name, x] : covariates) {
      const stats::TermTest lt = stats::linear_trend(x, r, 1.0);
      if (!std::isnan(lt.p)) m.structure.push_back({test, name, "trend", lt.estimate, lt.statistic, lt.p, 1, false});
      if (name == "prediction") continue;  // curvature against the prediction repeats the condition's
      const stats::TermTest ct = stats::curvature(x, r, 1.0);
      if (!std::isnan(ct.p)) m.structure.push_back({test, name, "curvature", ct.estimate, ct.statistic, ct.p, 1, false});
    }
  }
  if (pr.tests.size() >= 2) {
    std::vector<int> grp;
    Eigen::VectorXd r(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) {
      grp.push_back(static_cast<int>(std::find(pr.tests.begin(), pr.tests.end(), recs[i].test) - pr.tests.begin()));
      r(static_cast<Eigen::Index>(i)) = m.residual[i];
    }
    const stats::TermTest g = stats::group_difference(grp, r, 1.0);
    if (!std::isnan(g.p)) m.structure.push_back({"all", "test", "between tests", g.estimate, g.statistic, g.p, 1, false});
  }
  for (const auto& s : m.structure) ps.push_back(s.p);
  const auto adj = stats::holm_adjust(ps);
  bool any = false;
  for (std::size_t s = 0; s < m.structure.size(); ++s) {
    m.structure[s].p_adjusted = adj[s];
    m.structure[s].significant = adj[s] < structure_alpha;
    any = any || m.structure[s].significant;
  }
  const bool chi2_ok = std::isnan(m.chi2_p) || m.chi2_p >= alpha;
  const bool lof_ok = m.lof_p < 0 || m.lof_p >= alpha;
  m.consistent_with_noise = chi2_ok && lof_ok && !any;
}

// Fit, uncertainty (from the Jacobian of the standardized residuals), residual analysis.
ModelFit fit_model(Problem& pr, std::vector<FreeParameter> free, std::vector<std::string> effects, std::vector<double> start) {
  ModelFit m;
  m.free = std::move(free);
  m.effects = std::move(effects);
  const int before = pr.evaluations;
  const auto all = pr.all_groups();
  // The fit's last Jacobian (forward differences of 2 % of each range, at the estimate or one
  // sub-tolerance step from it) gives the standard errors; central differences only when the fit
  // made none (its budget ended first).
  Eigen::MatrixXd J;
  m.estimate = pr.fit(m.free, start, all, pr.config.max_evaluations, &J);
  m.predicted = pr.predict(m.free, m.estimate, all);
  const std::size_t k = m.free.size(), n = pr.data.records.size();
  if (J.rows() != static_cast<Eigen::Index>(n) || J.cols() != static_cast<Eigen::Index>(k)) {
    J.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(k));
    for (std::size_t j = 0; j < k; ++j) {
      const double h = 0.02 * (m.free[j].high - m.free[j].low);
      std::vector<double> up = m.estimate, dn = m.estimate;
      up[j] = std::min(m.free[j].high, up[j] + h);
      dn[j] = std::max(m.free[j].low, dn[j] - h);
      const auto yu = pr.predict(m.free, up, all), yd = pr.predict(m.free, dn, all);
      for (std::size_t i = 0; i < n; ++i)
        J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = -(yu[i] - yd[i]) / (up[j] - dn[j]) / pr.data.records[i].uncertainty;
    }
  }
  m.jacobian = J;
  m.standard_error.assign(k, nan);
  if (k > 0) {
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(JtJ);
    if (lu.isInvertible()) {
      const Eigen::MatrixXd cov = lu.inverse();
      for (std::size_t j = 0; j < k; ++j) m.standard_error[j] = std::sqrt(std::max(0.0, cov(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j))));
    }
  }
  analyse(pr, m, pr.config.alpha, pr.config.structure_alpha);
  m.evaluations = pr.evaluations - before;
  return m;
}

// Leave one condition (group) out: refit on the rest from the full estimate, predict the group.
// The refit takes Gauss–Newton steps with the full fit's Jacobian (its rows of the rest): dropping
// one condition of several barely changes a smooth response's derivatives, so a refit costs a few
// runs of the rest, not a fresh Jacobian per step. The first step from an interior optimum uses its
// zero gradient, J_restᵀ r_rest = −J_gᵀ r_g, so that it rests on the group's own term rather than on a
// cancellation an approximate Jacobian gets wrong. A step that promises more than the tolerance is
// checked by a run of the rest.
void heldout(Problem& pr, ModelFit& m) {
  const std::size_t groups = pr.group_record.size(), n = pr.data.records.size(), k = m.free.size();
  m.heldout_predicted.assign(n, nan);
  m.heldout_residual.assign(n, nan);
  m.heldout_chi2 = 0;
  m.heldout_unmoved.clear();
  if (groups < 2) return;
  bool interior = true;
  for (std::size_t j = 0; j < k; ++j) interior = interior && m.estimate[j] > m.free[j].low && m.estimate[j] < m.free[j].high;
  for (std::size_t g = 0; g < groups; ++g) {
    std::vector<std::size_t> rest, rows;
    for (std::size_t h = 0; h < groups; ++h)
      if (h != g) rest.push_back(h);
    for (std::size_t i = 0; i < n; ++i)
      if (pr.group_of[i] != g) rows.push_back(i);
    Eigen::MatrixXd J(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(k));
    for (std::size_t a = 0; a < rows.size(); ++a) J.row(static_cast<Eigen::Index>(a)) = m.jacobian.row(static_cast<Eigen::Index>(rows[a]));
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(J);
    auto rest_residuals = [&](const std::vector<double>& y) {
      Eigen::VectorXd r(static_cast<Eigen::Index>(rows.size()));
      for (std::size_t a = 0; a < rows.size(); ++a) r(static_cast<Eigen::Index>(a)) = (pr.data.records[rows[a]].value - y[rows[a]]) / pr.data.records[rows[a]].uncertainty;
      return r;
    };
    Eigen::VectorXd own_gradient = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(k));
    for (std::size_t i = 0; i < n; ++i)
      if (pr.group_of[i] == g) own_gradient += m.jacobian.row(static_cast<Eigen::Index>(i)).transpose() * m.residual[i];
    std::vector<double> theta = m.estimate;
    Eigen::VectorXd r = rest_residuals(m.predicted);
    double chi2 = r.squaredNorm();
    for (int evals = 0, step_count = 0; k > 0 && evals < pr.config.heldout_evaluations; ++step_count) {
      // Damped a little (Levenberg's λ = 1 % of each diagonal): a direction the rest barely determines
      // (parameters correlated over fewer conditions) must not send the refit far off on a tiny gradient.
      Eigen::MatrixXd A = J.transpose() * J;
      A.diagonal() *= 1.01;
      const Eigen::VectorXd gradient = step_count == 0 && interior ? Eigen::VectorXd(-own_gradient) : Eigen::VectorXd(J.transpose() * r);
      const Eigen::VectorXd delta = -A.ldlt().solve(gradient);
      std::vector<double> trial = theta;
      Eigen::VectorXd step(static_cast<Eigen::Index>(k));
      for (std::size_t j = 0; j < k; ++j) {
        trial[j] = std::clamp(theta[j] + delta(static_cast<Eigen::Index>(j)), m.free[j].low, m.free[j].high);
        step(static_cast<Eigen::Index>(j)) = trial[j] - theta[j];
      }
      if (trial == theta) break;
      const double promised = chi2 - (r + J * step).squaredNorm();
      if (promised < chi2_tolerance) {
        theta = trial;
        break;
      }
      ++evals;
      const Eigen::VectorXd rt = rest_residuals(pr.predict(m.free, trial, rest));
      if (rt.squaredNorm() >= chi2) {
        // Within the response's roughness (2 % of χ²) the linear model is still the best estimate;
        // beyond it, the Jacobian misled and the rest is refitted by Levenberg–Marquardt.
        theta = rt.squaredNorm() - chi2 < 0.02 * chi2 ? trial : pr.fit(m.free, theta, rest, pr.config.heldout_evaluations);
        break;
      }
      theta = trial, r = rt, chi2 = rt.squaredNorm();
    }
    // The rest would move (its gradient is not zero) but the refit could not (a bound, or a rough response).
    if (k > 0 && theta == m.estimate && own_gradient.norm() > 0) m.heldout_unmoved.push_back(pr.describe(g));
    const auto y = pr.predict(m.free, theta, {g});
    for (std::size_t i = 0; i < n; ++i)
      if (pr.group_of[i] == g) {
        m.heldout_predicted[i] = y[i];
        m.heldout_residual[i] = (pr.data.records[i].value - y[i]) / pr.data.records[i].uncertainty;
        m.heldout_chi2 += m.heldout_residual[i] * m.heldout_residual[i];
      }
  }
}

const StructureFinding* strongest(const ModelFit& m) {
  const StructureFinding* best = nullptr;
  for (const auto& s : m.structure)
    if (s.significant && (!best || s.p < best->p)) best = &s;
  return best;
}

// Candidate `name` added to the current model and fitted, scored against it; nullopt when the model
// already has the mechanism's parameter (declared or fixed).
std::optional<CandidateScore> try_candidate(Problem& pr, const ModelFit& current, const std::string& name, const StructureFinding* flagged,
                                            const std::function<void(const std::string&)>& say) {
  const LoopConfig& config = pr.config;
  const lab::Effect& eff = lab::find_effect(name, "candidates");
  bool clash = false;
  std::vector<FreeParameter> free = current.free;
  std::vector<double> st = current.estimate;
  for (const auto& p : eff.parameters) {
    for (const auto& f : free) clash = clash || f.name == p.name || lab::swapped_pair_name(f.name) == p.name;
    for (const auto& f : config.fixed) clash = clash || f.name == p.name || lab::swapped_pair_name(f.name) == p.name;
    free.push_back({p.name, p.low, p.high, p.start, eff.name});
    st.push_back(p.absent.value_or(p.start));  // the declared fit plus the effect at zero, where it has one
  }
  if (clash) return std::nullopt;  // the declared model already has this mechanism's parameter
  say(fmt::format("trying effect {}", name));
  CandidateScore c;
  c.effect = name;
  auto effects = current.effects;
  effects.push_back(name);
  c.fit = fit_model(pr, free, effects, st);
  auto refit_from = [&](const std::vector<double>& start) {  // a second local fit; the better one stays
    ModelFit other = fit_model(pr, free, effects, start);
    if (other.chi2 < c.fit.chi2) c.fit = std::move(other);
  };
  // A response with a threshold (a sliding angle barely moved by a weak cohesion) has no slope at
  // the effect's zero: a fit that never left it is repeated from the library's weak start.
  bool stuck = true;
  for (std::size_t j = current.free.size(); j < free.size(); ++j) stuck = stuck && c.fit.estimate[j] == st[j];
  if (stuck) {
    std::vector<double> weak = st;
    for (std::size_t j = current.free.size(); j < free.size(); ++j) weak[j] = free[j].start;
    if (weak != st) refit_from(weak);
  }
  // Also from the config's starting point of the declared parameters when the current estimate
  // sits on a bound, where the missing mechanism may have pushed it: a local fit keeps the better one.
  std::vector<double> from_config = st;
  bool on_bound = false;
  for (std::size_t j = 0; j < config.calibrate.size(); ++j) {
    from_config[j] = config.calibrate[j].start;
    on_bound = on_bound || st[j] <= free[j].low || st[j] >= free[j].high;
  }
  if (on_bound && from_config != st) refit_from(from_config);
  c.delta_aic = c.fit.aic - current.aic;
  c.delta_bic = c.fit.bic - current.bic;
  c.lr_p = stats::chi2_upper_tail(std::max(0.0, current.chi2 - c.fit.chi2), static_cast<double>(eff.parameters.size()));
  c.explains = true;
  if (flagged)
    for (const auto& s : c.fit.structure)
      if (s.test == flagged->test && s.covariate == flagged->covariate && s.kind == flagged->kind) c.explains = !s.significant;
  const bool scores = c.delta_aic <= -config.min_aic_gain && c.delta_bic < 0 && c.lr_p < config.alpha;
  if (scores && c.explains) {
    heldout(pr, c.fit);
    c.heldout_ratio = current.heldout_chi2 > 0 ? c.fit.heldout_chi2 / current.heldout_chi2 : 1;
  }
  if (!scores) c.verdict = fmt::format("rejected: dAIC {:.3g} (needs <= -{}), LR p {}", c.delta_aic, config.min_aic_gain, pval(c.lr_p));
  else if (!c.explains) c.verdict = fmt::format("rejected: leaves the {} of {} against {}", flagged->kind, flagged->test, flagged->covariate);
  else if (c.heldout_ratio > config.max_heldout_ratio) c.verdict = fmt::format("rejected: held-out chi2 ratio {:.3g} > {}", c.heldout_ratio, config.max_heldout_ratio);
  else c.verdict = "passes";
  return c;
}

}  // namespace

// ------------------------------------------------------------------------------------ the loop

LoopResult run_loop(const LoopConfig& config, const MeasurementData& data, const BatchRunner& runner,
                    const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& m) {
    if (progress) progress(m);
  };
  Problem pr(config, data, runner);
  for (const auto& test : pr.tests) {
    std::vector<std::string> names;
    for (const auto& r : data.records)
      if (r.test == test) {
        for (const auto& [k, v] : r.conditions) names.push_back(k);
        break;
      }
    for (const auto& u : unmodelled_conditions(config, test, names))
      say(fmt::format("condition '{}' of test '{}' is not in the model: recorded, and its residual trend tested", u, test));
  }
  LoopResult result;
  std::vector<double> start;
  for (const auto& f : config.calibrate) start.push_back(f.start);
  say(fmt::format("fitting the declared model ({} parameters) to {} records", config.calibrate.size(), data.records.size()));
  ModelFit current = fit_model(pr, config.calibrate, {}, start);
  heldout(pr, current);
  const ModelFit first = current;
  for (;;) {
    LoopRound round;
    round.model = current;
    say(fmt::format("model {}: chi2/dof {:.3g}, {} significant structure(s)", current.effects.empty() ? "as declared" : fmt::format("{}", fmt::join(current.effects, "+")),
                    current.chi2 / std::max(1, current.n - current.k),
                    std::count_if(current.structure.begin(), current.structure.end(), [](const auto& s) { return s.significant; })));
    if (current.consistent_with_noise) {
      result.ended_because = "residuals consistent with noise";
      result.rounds.push_back(round);
      break;
    }
    if (static_cast<int>(current.effects.size()) >= config.max_effects) {
      result.ended_because = "the model already has max_effects effects";
      result.rounds.push_back(round);
      break;
    }
    const StructureFinding* flagged = strongest(current);
    int best = -1;
    for (const auto& name : config.candidates) {
      if (std::find(current.effects.begin(), current.effects.end(), name) != current.effects.end()) continue;
      std::optional<CandidateScore> c = try_candidate(pr, current, name, flagged, say);
      if (!c) continue;
      round.candidates.push_back(std::move(*c));
      const auto& last = round.candidates.back();
      if (last.verdict == "passes" && (best < 0 || last.fit.aic < round.candidates[static_cast<std::size_t>(best)].fit.aic))
        best = static_cast<int>(round.candidates.size()) - 1;
    }
    if (best < 0) {
      // Without flagged structure what is left is a misfit of the χ² or lack-of-fit test alone.
      result.ended_because = flagged ? "no candidate effect explains the structure" : "no candidate effect removes the remaining misfit";
      result.rounds.push_back(round);
      break;
    }
    auto& chosen = round.candidates[static_cast<std::size_t>(best)];
    chosen.adopted = true;
    chosen.verdict = "ADOPTED (lowest AIC of those that pass)";
    for (auto& c : round.candidates)
      if (c.verdict == "passes") {
        c.aic_behind_adopted = c.fit.aic - chosen.fit.aic;
        c.evidence_ratio = std::exp(c.aic_behind_adopted / 2);
        c.verdict = fmt::format("passes, not adopted: AIC {:.3g} above {} (evidence ratio {:.3g})", c.aic_behind_adopted, chosen.effect, c.evidence_ratio);
      }
    current = chosen.fit;
    say(fmt::format("adopted effect {}", chosen.effect));
    result.rounds.push_back(round);
  }
  result.final_model = current;

  // Parameter set: the fixed inputs, the fitted parameters with their standard errors, provenance.
  core::ParameterSet& ps = result.parameters;
  for (const auto& f : config.fixed) ps.set(f);
  for (std::size_t j = 0; j < current.free.size(); ++j) {
    core::Parameter p = core::make_parameter(current.free[j].name, current.estimate[j], "parameters");
    p.source = "calibrated";
    p.stage = current.free[j].effect.empty() ? "closing the loop: least squares to the measurements"
                                             : "closing the loop: effect " + current.free[j].effect;
    p.low = current.free[j].low;
    p.high = current.free[j].high;
    if (!std::isnan(current.standard_error[j])) p.uncertainty = current.standard_error[j];
    ps.set(p);
  }
  ps.provenance.config_hash = core::content_hash(config.canonical_text);
  ps.provenance.seeds = {config.seed};
  ps.provenance.inputs = {data.source};
  ps.provenance.notes = fmt::format("demcal loop: effects {}; ended because {}", current.effects.empty() ? "none" : fmt::format("{}", fmt::join(current.effects, ", ")),
                                    result.ended_because);

  detail::fill_report_and_summary(config, data, {pr.group_record.size(), pr.tests, pr.response_of, pr.evaluations, pr.runs_made, pr.runs_reused}, first,
                          result);
  return result;
}

}  // namespace demcal::calib
