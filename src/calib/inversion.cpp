#include "demcal/calib/inversion.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <nlopt.hpp>
#include <random>

#include "demcal/core/error.hpp"

namespace demcal::calib {

using core::InputError;

ResponseTarget model_target(std::string name, const stats::FittedModel& model, double target,
                            double weight) {
  ResponseTarget t{std::move(name), [model](const Eigen::VectorXd& x) { return model.predict(x); }, target, weight, 0, {}};
  t.prediction_se = [model](const Eigen::VectorXd& x) {
    const double se = model.prediction_se(x);
    return std::isfinite(se) ? se : 0.0;
  };
  return t;
}

const char* to_string(SelectionRule r) {
  switch (r) {
    case SelectionRule::closest_to_reference: return "closest to the reference point (coded units)";
    case SelectionRule::best_fit: return "smallest misfit";
  }
  return "?";
}

namespace {

struct Problem {
  const std::vector<ResponseTarget>* targets;
  double weight_sum;

  double misfit(const Eigen::VectorXd& x) const {
    double s = 0;
    for (const auto& t : *targets) s += t.weight * std::pow(t.predict(x) - t.target, 2);
    return std::sqrt(s / weight_sum);
  }
};

Eigen::VectorXd to_eigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// Local derivative-free minimisation of `f` in the box from `start`.
Eigen::VectorXd minimise(const std::function<double(const Eigen::VectorXd&)>& f,
                         const Eigen::VectorXd& start, double bound, double xtol) {
  const unsigned k = static_cast<unsigned>(start.size());
  nlopt::opt opt(k == 1 ? nlopt::LN_COBYLA : nlopt::LN_BOBYQA, k);
  opt.set_lower_bounds(std::vector<double>(k, -bound));
  opt.set_upper_bounds(std::vector<double>(k, bound));
  opt.set_xtol_abs(xtol);
  opt.set_ftol_abs(1e-14);
  opt.set_maxeval(5000);
  using Fn = std::function<double(const Eigen::VectorXd&)>;
  opt.set_min_objective(
      [](unsigned n, const double* x, double*, void* data) {
        return (*static_cast<const Fn*>(data))(Eigen::Map<const Eigen::VectorXd>(x, n));
      },
      const_cast<Fn*>(&f));
  std::vector<double> x(start.data(), start.data() + k);
  double value = 0;
  try {
    opt.optimize(x, value);
  } catch (const nlopt::roundoff_limited&) {
    // The best point found so far is still in x: acceptable for a smooth model.
  }
  return to_eigen(x);
}

}  // namespace

InversionResult invert(const std::vector<ResponseTarget>& targets, int k,
                       const InversionOptions& options) {
  if (targets.empty()) throw InputError("targets", "at least one target is needed");
  if (k < 1) throw InputError("factors", "at least one factor is needed");
  double weight_sum = 0;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    if (!(targets[i].weight > 0) || !std::isfinite(targets[i].weight))
      throw InputError(fmt::format("targets[{}].weight", i), "must be a positive number");
    if (!std::isfinite(targets[i].target))
      throw InputError(fmt::format("targets[{}].target", i), "must be a finite number");
    if (!targets[i].predict) throw InputError(fmt::format("targets[{}]", i), "has no predictor");
    weight_sum += targets[i].weight;
  }
  core::require_in_range("inversion.bound", options.bound, 1e-6, 1e6);
  core::require_in_range("inversion.tolerance", options.tolerance, 1e-12, 1e12);
  core::require_in_range("inversion.solution_samples", static_cast<long long>(options.solution_samples), 1LL, 100000LL);
  Eigen::VectorXd ref = options.reference.size() ? options.reference : Eigen::VectorXd::Zero(k);
  if (ref.size() != k)
    throw InputError("inversion.reference", fmt::format("needs {} coded values", k));

  const Problem problem{&targets, weight_sum};
  const auto misfit = [&](const Eigen::VectorXd& x) { return problem.misfit(x); };
  const double xtol = 1e-10;

  // Sample the solution set: each random start descends onto the nearest part of the surface.
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> u(-options.bound, options.bound);
  InversionResult r;
  r.seed = options.seed;
  r.rule = to_string(options.rule);
  Eigen::VectorXd best = minimise(misfit, ref.cwiseMax(-options.bound).cwiseMin(options.bound),
                                  options.bound, xtol);
  for (int s = 0; s < options.solution_samples; ++s) {
    Eigen::VectorXd start(k);
    for (int i = 0; i < k; ++i) start[i] = u(rng);
    const Eigen::VectorXd x = minimise(misfit, start, options.bound, xtol);
    if (misfit(x) < misfit(best)) best = x;
    if (misfit(x) <= options.tolerance) r.solution_set.push_back(x);
  }
  r.target_reached = misfit(best) <= options.tolerance;

  r.chosen = best;
  if (options.rule == SelectionRule::closest_to_reference && r.target_reached) {
    // min ‖x − x_ref‖² subject to misfit(x) ≤ tolerance/100 (COBYLA), started from the sampled
    // solution nearest the reference so that the local search lands on the right sheet.
    Eigen::VectorXd start = best;
    for (const auto& x : r.solution_set)
      if ((x - ref).norm() < (start - ref).norm()) start = x;
    nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(k));
    opt.set_lower_bounds(std::vector<double>(k, -options.bound));
    opt.set_upper_bounds(std::vector<double>(k, options.bound));
    opt.set_xtol_abs(1e-9);
    opt.set_maxeval(20000);
    struct Data { const Eigen::VectorXd* ref; const Problem* p; double tol; };
    Data data{&ref, &problem, options.tolerance};
    opt.set_min_objective(
        [](unsigned n, const double* x, double*, void* d) {
          const auto* dd = static_cast<Data*>(d);
          return (Eigen::Map<const Eigen::VectorXd>(x, n) - *dd->ref).squaredNorm();
        },
        &data);
    opt.add_inequality_constraint(
        [](unsigned n, const double* x, double*, void* d) {
          const auto* dd = static_cast<Data*>(d);
          return dd->p->misfit(Eigen::Map<const Eigen::VectorXd>(x, n)) - 0.01 * dd->tol;
        },
        &data, 1e-12);
    std::vector<double> x(start.data(), start.data() + k);
    double value = 0;
    try {
      opt.optimize(x, value);
    } catch (const nlopt::roundoff_limited&) {
    }
    const Eigen::VectorXd candidate = to_eigen(x);
    r.chosen = misfit(candidate) <= options.tolerance ? candidate : start;
  }

  r.misfit = misfit(r.chosen);
  for (const auto& t : targets) r.predicted.push_back(t.predict(r.chosen));
  for (int i = 0; i < k; ++i)
    if (std::abs(std::abs(r.chosen[i]) - options.bound) < 1e-6) r.active_bounds.push_back(i);
  r.solution_min = Eigen::VectorXd::Constant(k, std::nan(""));
  r.solution_max = Eigen::VectorXd::Constant(k, std::nan(""));
  if (!r.solution_set.empty()) {
    r.solution_min = r.solution_set.front();
    r.solution_max = r.solution_set.front();
    for (const auto& x : r.solution_set) {
      r.solution_min = r.solution_min.cwiseMin(x);
      r.solution_max = r.solution_max.cwiseMax(x);
    }
  }
  return r;
}

SolutionBand solution_band(const std::vector<ResponseTarget>& targets, const InversionResult& inv, int k,
                           const InversionOptions& options, double z, int samples) {
  const auto inside = [&](const Eigen::VectorXd& x) {
    for (const auto& t : targets) {
      const double se = t.prediction_se ? t.prediction_se(x) : 0.0;
      if (std::abs(t.predict(x) - t.target) > z * std::sqrt(t.spread * t.spread + se * se) + 1e-12 * std::abs(t.target)) return false;
    }
    return true;
  };
  SolutionBand b;
  b.z = z;
  b.min = Eigen::VectorXd::Constant(k, std::nan(""));
  b.max = b.min;
  const auto add = [&](const Eigen::VectorXd& x) {
    if (!inside(x)) return;
    b.min = b.points ? Eigen::VectorXd(b.min.cwiseMin(x)) : x;
    b.max = b.points ? Eigen::VectorXd(b.max.cwiseMax(x)) : x;
    ++b.points;
  };
  for (const auto& x : inv.solution_set) add(x);
  std::mt19937_64 rng(options.seed + 1);
  std::uniform_real_distribution<double> u(-options.bound, options.bound);
  Eigen::VectorXd x(k);
  for (int s = 0; s < samples; ++s) {
    for (int i = 0; i < k; ++i) x[i] = u(rng);
    add(x);
  }
  return b;
}

}  // namespace demcal::calib
