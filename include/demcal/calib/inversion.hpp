// Inversion of fitted response models to measured values inside the coded design region.
// Find x ∈ [−1, 1]^k with misfit(x) = √(Σ_j w_j (f_j(x) − y*_j)² / Σ_j w_j) ≤ tolerance; among
// those, choose by a stated rule (default: min ‖x − x_ref‖₂, x_ref = design centre), via NLopt.
// Solution band: {x : |f_j(x) − y*_j| ≤ z·√(σ_j² + se_j(x)²) ∀j}, σ_j the measurement spread.
#pragma once
#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "demcal/stats/response_model.hpp"

namespace demcal::calib {

struct ResponseTarget {
  std::string name;
  std::function<double(const Eigen::VectorXd&)> predict;  // coded x → response
  double target = 0;
  double weight = 1;
  double spread = 0;                                             // measurement sd (band only)
  std::function<double(const Eigen::VectorXd&)> prediction_se;   // fit's se at x; empty = 0
};
// A target on a fitted response model (the model is copied into the predictor).
ResponseTarget model_target(std::string name, const stats::FittedModel& model, double target,
                            double weight = 1);

enum class SelectionRule {
  closest_to_reference,  // the solution nearest x_ref (default x_ref = centre)
  best_fit,              // the smallest misfit found, wherever it is
};
const char* to_string(SelectionRule r);

struct InversionOptions {
  SelectionRule rule = SelectionRule::closest_to_reference;
  Eigen::VectorXd reference;      // coded; empty = design centre
  double bound = 1.0;             // search box |x_i| ≤ bound (coded)
  double tolerance = 1e-3;        // misfit (response units) that counts as reproducing the target
  int solution_samples = 200;     // random starts used to sample the solution set
  std::uint64_t seed = 1;
};

struct InversionResult {
  Eigen::VectorXd chosen;                 // coded
  std::vector<double> predicted;          // each target's prediction at `chosen`
  double misfit = 0;
  bool target_reached = false;            // misfit ≤ tolerance somewhere in the box
  std::vector<int> active_bounds;         // factors at ±bound in `chosen`
  std::vector<Eigen::VectorXd> solution_set;  // distinct coded points with misfit ≤ tolerance
  Eigen::VectorXd solution_min, solution_max; // per-factor extent of the solution set
  std::string rule;
  std::uint64_t seed = 0;
};

// Throws InputError for no targets, zero factors, non-positive weights, bad options.
InversionResult invert(const std::vector<ResponseTarget>& targets, int factor_count,
                       const InversionOptions& options = {});

// Per-factor extent (coded) of the solution band, sampled by the inversion's solution set and
// `samples` seeded uniform points of the box: where a factor may lie given the measurement and fit
// uncertainty when the solution is a surface. It is a range over that set, not a confidence interval.
struct SolutionBand {
  Eigen::VectorXd min, max;  // NaN when no sampled point is in the band
  std::size_t points = 0;    // sampled points inside the band
  double z = 0;
};
SolutionBand solution_band(const std::vector<ResponseTarget>& targets, const InversionResult& inversion,
                           int factor_count, const InversionOptions& options, double z = 1.96, int samples = 20000);

}  // namespace demcal::calib
