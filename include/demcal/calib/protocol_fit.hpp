// Protocol inference: the value of one unstated test setting p (a config key) with which demcal's sweep y(x) matches a
// reference sweep y_i at x_i (i = 1..m). The grid p_k (k = 1..K, equispaced in [lo, hi]) is run at every x_i with the
// same N seeds; per x_i and seed j a polynomial of degree d in u = (p − p_mid)/(p_half) is fitted to y_ijk by least
// squares, and ŷ_i(p) is the mean of the N seeds' curves (the fit of the means). Units: y in the response's SI unit,
// p in the config's JSON unit, x in the swept parameter's unit.
//   V_i(p) = max(vᵀ S_c v, s̄_i² h(u)) / N + B_i      variance of ŷ_i(p): S_c the seeds' coefficient covariance (it keeps
//            the correlation the shared seeds make along the grid), s̄_i² the pooled within-cell variance, h(u) the
//            fit's leverage vᵀ(XᵀX)⁻¹v (what independent noise gives; a floor where two seeds' curves cross),
//   B_i = max(0, ‖ē_i‖² − Σ_j ‖e_ij − ē_i‖²/(N(N−1))) / (K − d − 1)   the polynomial's misfit to the means beyond noise
//            (e_ij the seed's grid residuals, ē_i their mean; 0 when K = d + 1),
//   χ²(p) = Σ_i (ŷ_i(p) − y_i)² / (V_i(p) + r_i²)      r_i the reference's own sd (0 if not stated),
//   p̂ = argmin χ² on [lo, hi];  interval {p : χ²(p) ≤ χ²(p̂) + χ²₁(level)} (profile likelihood of one parameter);
//   goodness of fit P(χ²(m − 1) > χ²(p̂)).
// The shared seeds also correlate the x_i; χ² treats them as independent, which matters only when demcal's noise is
// not small beside the reference's.
#pragma once
#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/calib/executor.hpp"

namespace demcal::calib {

inline constexpr long default_max_protocol_runs = 20000;  // K · m · N above this is refused before the first run

// What is run: the sweep of `parameter` over `values` at K values of the config setting `protocol`.
struct ProtocolSweep {
  RunRequest base;              // test, config (its own value of the setting is replaced), parameters, options (seed)
  std::string parameter;        // the swept parameter, e.g. "seed-powder.restitution"
  std::vector<double> values;   // x_i, in the parameter's SI unit
  std::string response;         // empty: the test's first response
  std::string protocol;         // a top-level key of the config ("drop_height") or a JSON pointer ("/plate/x")
  double low = 0, high = 0;     // [lo, hi] of the setting, in the config's unit
  int points = 7;               // K, 3..max_protocol_points
};
inline constexpr int max_protocol_points = 201;

struct ProtocolGridProgress {
  int done = 0, total = 0;      // grid points finished, K
  double protocol_value = 0;    // of the point just finished
  double elapsed = 0;           // s since the grid started
};

struct ProtocolGridOptions {
  int replicates = 4;                      // N seeds per (p_k, x_i): base seed .. base seed + N − 1
  int jobs = 1;                            // replicates run at once
  std::string store_path = ":memory:";     // a run-store file keeps finished runs across a kill
  long max_runs = default_max_protocol_runs;
  TestFactory factory;                     // empty: lab::make_virtual_test
  std::function<void(const ProtocolGridProgress&)> progress;
};

struct ProtocolGrid {
  ProtocolSweep sweep;                       // as run, with the response resolved
  std::string unit;                          // the response's SI unit
  std::vector<double> protocol_values;       // p_k
  std::vector<std::uint64_t> seeds;          // N
  std::vector<std::vector<std::vector<double>>> runs;  // [k][i][j]: the response at p_k, x_i, seed j (SI)
  double wall_seconds = 0;
};

// Validates everything before the first run (each error names the command-line option: --protocol, --range,
// --points, --values, --parameter, --response, --replicates, --max-runs), then runs the K · m · N runs.
ProtocolGrid run_protocol_grid(const ProtocolSweep& sweep, const ProtocolGridOptions& options = {});

// The reference sweep, in the response's SI unit: one y per x; sd empty (taken as exact), one for all, or one per x.
struct ProtocolReference {
  std::vector<double> y, sd;
};
// InputError("--reference" / "--reference-sd") unless the counts fit m values and every number is finite (sd ≥ 0).
void check_reference(const ProtocolReference& reference, std::size_t values);

struct ProtocolFitOptions {
  int degree = 2;           // d of the polynomial in p, 1..3, with K ≥ d + 1
  double level = 0.95;      // of the interval
  double alpha = 0.05;      // the goodness-of-fit test's level: p ≥ alpha "reproduces"
  int scan_points = 401;    // the fine grid χ² is scanned on before refining
};

// InputError("--degree") for d outside 1..3 or a grid of fewer than d + 1 points; "level", "alpha" outside (0, 1);
// "scan_points" outside 11..100001. fit_protocol checks it too; a caller checks it before the grid is run.
void check_fit_options(const ProtocolFitOptions& options, int points);

struct ProtocolSmoothing {  // the polynomial in p at one x_i, in u = (p − p_mid)/p_half
  Eigen::VectorXd coefficients;     // of the seeds' mean curve ŷ_i
  Eigen::MatrixXd coefficient_cov;  // S_c: the seeds' coefficients' sample covariance
  double pooled_sd = 0;             // s̄_i, one run's sd pooled over the grid (SI)
  double misfit_sd = 0;             // √B_i (SI)
  double largest_residual = 0;      // max_k |ē_ik| (SI)
  double lack_of_fit_p = 0;         // F = ‖ē‖² / noise on (K − d − 1, (K − d − 1)(N − 1)) df; NaN when untestable
                                    // (K = d + 1, or no replicate noise)
};

struct ProtocolCurvePoint {  // one x_i at a protocol value
  double x = 0, model = 0, model_sd = 0, reference = 0, reference_sd = 0;
  double miss() const { return model - reference; }
};

struct ProtocolFit {
  int degree = 2, replicates = 0;
  double level = 0.95, alpha = 0.05;
  double p_mid = 0, p_half = 1;                 // the coding of p
  Eigen::MatrixXd xtx_inverse;                  // (XᵀX)⁻¹ of the grid's design in u
  std::vector<double> x, reference, reference_sd;  // per x_i (sd resolved: 0 when not stated)
  std::vector<ProtocolSmoothing> smoothing;     // per x_i
  std::vector<double> scan_p, scan_chi2;        // the fine scan over [lo, hi]
  double best = 0, chi2_min = 0;
  double low = 0, high = 0;                     // the interval's hull
  bool open_low = false, open_high = false;     // it reaches the range's end
  bool disjoint = false;                        // some p inside the hull is outside the set
  int df = 0;
  double p_value = 0;
  bool reproduces = false;                      // p_value ≥ alpha and the smoothing is adequate
  // Where the polynomial's misfit outweighs the noise at some x_i, a small χ² says only that the model's sd is
  // mostly misfit: no value can then be said to reproduce the curve. The first such x_i, or m if none.
  std::size_t inadequate_smoothing = 0;
  bool reference_exact = false;                 // no reference sd was given
  std::vector<ProtocolCurvePoint> curve;        // at best
  std::size_t largest_miss = 0;                 // index of the x with the largest |miss|

  // ŷ_i(p) with √V_i(p) beside the reference, for every x_i; χ²(p).
  std::vector<ProtocolCurvePoint> curve_at(double p) const;
  double chi2(double p) const;
};

// The χ² fit of the setting. InputError as check_reference and check_fit_options, and "--reference-sd" when an x's
// replicates do not vary (a deterministic test) and the reference has no sd there.
ProtocolFit fit_protocol(const ProtocolGrid& grid, const ProtocolReference& reference, const ProtocolFitOptions& options = {});

// The verdict in words, responses written as value · per_si in `unit` (e.g. 1e3, "mm").
std::string protocol_verdict(const ProtocolGrid& grid, const ProtocolFit& fit, double per_si, const std::string& unit);

// {"test", "parameter", "values", "response", "unit", "protocol", "range", "points", "seeds", "grid": [{"protocol_value",
//  "mean", "se"}], "smoothing", "best": {"value", "interval", "open_low", "open_high", "disjoint", "level"}, "chi2", "df",
//  "p_value", "reproduces", "curve": [{"x", "model", "model_sd", "reference", "reference_sd", "miss"}]}, SI units.
nlohmann::json to_json(const ProtocolGrid& grid, const ProtocolFit& fit);

}  // namespace demcal::calib
