// Campaign stage: the adaptive alternative to the screening chain — a Gaussian-process surrogate of every
// run so far, inverted to the measured value, and new runs where they shrink the surrogate's variance there.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <memory>
#include <random>

#include "campaign_internal.hpp"
#include "demcal/calib/inversion.hpp"
#include "demcal/doe/design.hpp"
#include "demcal/stats/distributions.hpp"
#include "demcal/stats/gaussian_process.hpp"

namespace demcal::calib::detail {

namespace {

// The surrogate's calibrated point and how well the runs so far pin it down.
struct AdaptiveEstimate {
  InversionResult inversion;
  double sd = 0;              // latent sd of the surrogate at x̂ (response units)
  Eigen::VectorXd gradient;   // of the mean at x̂, response units per coded unit
  Eigen::VectorXd widths;     // per factor: the 95 % interval across the contour, as a fraction of its range
  double widest = INFINITY;
};

ResponseTarget gp_target(const std::string& response, const std::shared_ptr<const stats::GaussianProcess>& gp, double target, double spread) {
  ResponseTarget t;
  t.name = response;
  t.predict = [gp](const Eigen::VectorXd& x) { return gp->mean(x); };
  t.prediction_se = [gp](const Eigen::VectorXd& x) { return std::sqrt(gp->latent_variance(x)); };
  t.target = target;
  t.spread = spread;
  return t;
}

// x̂ is the solution nearest the box's centre (the inversion's rule). Across the contour it moves by
// δ = (y − ŷ)·g/|g|² for an error y − ŷ of the surrogate, so each factor's 95 % interval there is
// 2·1.96·sd·|g_d|/|g|² coded units, the fraction of its range (2 coded units) half that.
AdaptiveEstimate estimate(const ResponseTarget& target, const stats::GaussianProcess& gp, int k, std::uint64_t seed) {
  AdaptiveEstimate e;
  InversionOptions io = one_target_inversion(seed, target.target);
  io.solution_samples = 60;
  e.inversion = invert({target}, k, io);
  const Eigen::VectorXd& x = e.inversion.chosen;
  e.sd = std::sqrt(gp.latent_variance(x));
  e.gradient = gp.mean_gradient(x);
  const double g2 = e.gradient.squaredNorm();
  e.widths = Eigen::VectorXd::Constant(k, INFINITY);
  if (g2 > 0 && e.inversion.target_reached) e.widths = (stats::z_975 * e.sd / g2) * e.gradient.cwiseAbs();
  e.widest = e.widths.maxCoeff();
  return e;
}

// The next `count` coded points: each maximises cov(x̂, x)² / (var(x) + σ_n²), the variance one run at x
// takes off the surrogate at x̂; chosen points join the surrogate at its own mean (kriging believer:
// the variances do not depend on y), so a batch spreads instead of repeating one point.
Eigen::MatrixXd next_points(stats::GaussianProcess gp, const Eigen::VectorXd& at, int count, int candidates, std::uint64_t seed) {
  const Eigen::Index k = at.size();
  std::mt19937_64 engine(seed);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * static_cast<double>(engine() >> 11) * 0x1.0p-53; };
  // Uniform points of the box, and a tenth as many about x̂ (Gaussian, 0.15 coded), where the best ones lie.
  Eigen::MatrixXd pool(candidates + candidates / 10 + 1, k);
  for (Eigen::Index r = 0; r < pool.rows(); ++r)
    for (Eigen::Index d = 0; d < k; ++d) {
      if (r < candidates) pool(r, d) = uniform(-1, 1);
      else if (r == pool.rows() - 1) pool(r, d) = at[d];
      else {
        const double u1 = std::max(uniform(0, 1), 1e-300), u2 = uniform(0, 1);
        pool(r, d) = std::clamp(at[d] + 0.15 * std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2), -1.0, 1.0);
      }
    }
  const double noise2 = gp.hyperparameters().noise_sd * gp.hyperparameters().noise_sd;
  Eigen::MatrixXd chosen(count, k);
  for (int c = 0; c < count; ++c) {
    Eigen::Index best = 0;
    double best_gain = -1;
    for (Eigen::Index r = 0; r < pool.rows(); ++r) {
      const Eigen::VectorXd x = pool.row(r).transpose();
      const double cov = gp.latent_covariance(at, x);
      const double gain = cov * cov / (gp.latent_variance(x) + noise2 + 1e-300);
      if (gain > best_gain) best_gain = gain, best = r;
    }
    chosen.row(c) = pool.row(best);
    Eigen::MatrixXd x2(gp.points().rows() + 1, k);
    x2 << gp.points(), pool.row(best);
    Eigen::VectorXd y2(x2.rows());
    for (Eigen::Index r = 0; r < x2.rows(); ++r) y2[r] = gp.mean(x2.row(r).transpose());
    gp = stats::GaussianProcess::with(x2, y2, gp.hyperparameters());
  }
  return chosen;
}

// The noise the replicated runs (equal coded points) show, as a floor for the surrogate's σ_n: the lower
// limit of a one-sided 90 % interval of σ from their pooled pure error, s·√(ν / χ²₀.₉(ν)).
// Without it the maximum likelihood of a few runs in many factors often explains the noise as signal
// (σ_n → 0) and the surrogate claims a precision its runs do not have.
double noise_floor(const Eigen::MatrixXd& x, const std::vector<double>& y) {
  const stats::PureError pe = stats::pure_error(x, Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(y.size())));
  if (pe.df == 0) return 0.0;
  const double sd = std::sqrt(pe.ss / pe.df);
  return sd * std::sqrt(pe.df / stats::chi2_quantile(0.9, pe.df));
}

struct Outcome {
  ResponseTarget target;
  const stats::GaussianProcess& gp;
  const AdaptiveEstimate& estimate;
  core::ReportTable rounds;
  json rounds_json;
  std::string stop;
  const Eigen::MatrixXd& x;
  const std::vector<double>& y;
  const std::vector<std::uint64_t>& seeds;  // of each run
  int initial_runs = 0;  // the Latin hypercube's and the centre's
};

// The stage's sections and summary, and the calibrated values: one factor gets a confidence interval
// (the surrogate's sd and the measured spread through its slope); several get their range over the
// solution band, as the response-surface stage does, since one response cannot make them a point.
void report(Chain& chain, const doe::Coding& coding, const Outcome& o) {
  const AdaptiveStage& st = chain.config.adaptive;
  const std::string unit = st.measured.unit;
  const int k = static_cast<int>(coding.size());
  const AdaptiveEstimate& e = o.estimate;
  const Eigen::VectorXd xn = coding.point_to_natural(e.inversion.chosen);
  core::ReportSection sec{fmt::format("Adaptive calibration (Gaussian-process surrogate, {} runs)", o.y.size()), {}, {o.rounds}, {}};
  core::ReportTable runs{"Adaptive runs", {"run", "seed"}, {}};
  for (const auto& n : coding.names()) runs.header.push_back(n);
  runs.header.push_back(fmt::format("{} ({})", o.target.name, unit));
  json jruns = json::array();
  for (Eigen::Index r = 0; r < o.x.rows(); ++r) {
    const Eigen::VectorXd n = coding.point_to_natural(o.x.row(r).transpose());
    const std::uint64_t seed = o.seeds[static_cast<std::size_t>(r)];
    std::vector<std::string> row{std::to_string(r + 1), std::to_string(seed)};
    for (int f = 0; f < k; ++f) row.push_back(fixed(n[f]));
    row.push_back(fixed(o.y[static_cast<std::size_t>(r)]));
    runs.rows.push_back(row);
    jruns.push_back({{"x", to_vector(n)}, {"y", o.y[static_cast<std::size_t>(r)]}, {"seed", seed}});
  }
  sec.tables.push_back(runs);

  const InversionOptions io = one_target_inversion(chain.config.seed, o.target.target);
  std::optional<stats::InverseUncertainty> point;
  SolutionBand band;
  if (k == 1 && e.inversion.target_reached) {
    const Eigen::RowVectorXd slope = Eigen::RowVectorXd::Constant(1, e.gradient[0] / coding.half_range(0));
    point = one_response_uncertainty(xn, slope, o.target.spread, e.sd, 0);
  } else if (e.inversion.target_reached) {
    band = solution_band({o.target}, e.inversion, k, io);
  }
  core::ReportTable ct{"Adaptive calibration", {"factor", "calibrated", "interval across the contour (surrogate)", "of range", "interval"}, {}};
  json jf = json::array();
  for (int f = 0; f < k; ++f) {
    const std::size_t fs = static_cast<std::size_t>(f);
    const double half = std::isfinite(e.widths[f]) ? e.widths[f] * coding.half_range(fs) : NAN;
    const auto [u, iv] = factor_interval(point ? &*point : nullptr, 0, "inverse prediction from the Gaussian-process surrogate", band, coding, fs,
                                         "solution-set range (band |y - y*| <= 1.96 sqrt(sigma^2 + sd_gp^2); not a confidence interval)");
    chain.set(coding.factor(fs).name, xn[f], "adaptive Gaussian-process inversion", coding.factor(fs).low, coding.factor(fs).high, u, iv);
    ct.rows.push_back({coding.factor(fs).name, fixed(xn[f]), std::isfinite(half) ? fmt::format("[{}, {}]", fixed(xn[f] - half), fixed(xn[f] + half)) : "",
                       std::isfinite(e.widths[f]) ? fixed(e.widths[f], 3) : "", iv ? fmt::format("[{}, {}]", fixed(iv->low), fixed(iv->high)) : ""});
    jf.push_back({{"name", coding.factor(fs).name}, {"calibrated", xn[f]}, {"width", std::isfinite(e.widths[f]) ? json(e.widths[f]) : json(nullptr)},
                  {"interval", iv ? json::array({iv->low, iv->high}) : json(nullptr)}});
  }
  sec.tables.push_back(ct);
  const auto& h = o.gp.hyperparameters();
  std::string lengths;
  for (std::size_t d = 0; d < h.length_scales.size(); ++d) lengths += (d ? ", " : "") + fixed(h.length_scales[d], 3);
  sec.notes = {
      fmt::format("Stopped after {} runs: {}.", o.y.size(), o.stop),
      e.inversion.target_reached
          ? fmt::format("The surrogate predicts {} {} at the calibrated point (target {}), with sd {} {}; the solution nearest the box's centre.",
                        fixed(e.inversion.predicted.front()), unit, fixed(o.target.target), fixed(e.sd, 3), unit)
          : fmt::format("The target {} {} is NOT reached inside the box; the best fit predicts {} {}.", fixed(o.target.target), unit,
                        fixed(e.inversion.predicted.front()), unit),
      fmt::format("Surrogate: kriging with a nugget, maximum likelihood: signal sd {} {}, noise sd {} {} ({}), length scales (coded) {}.",
                  fixed(h.signal_sd, 3), unit, fixed(h.noise_sd, 3), unit,
                  st.noise_sd ? "as stated in adaptive.noise_sd"
                              : fmt::format("estimated, at least {} {}: the lower 90 % limit from the replicated runs' pure error", fixed(noise_floor(o.x, o.y), 3), unit),
                  lengths),
      "Interval across the contour: where the calibrated point moves for the surrogate's 95 % error at it, 1.96 sd |g_f| / |g|^2 "
      "(g the surrogate's gradient, coded), the measure the stage stops on (adaptive.width). It leaves out the measurement's spread "
      "and, with several factors, the other solutions along the contour: the last column has those.",
      fmt::format("Seeds: run r takes seed {} + r - 1, every run its own, so that the surrogate's noise term is independent between runs.",
                  chain.config.seed)};
  chain.result.report.sections.push_back(sec);
  chain.result.summary["adaptive"] = {{"test", st.test}, {"response", o.target.name}, {"unit", unit}, {"measured", o.target.target},
                                      {"rounds", o.rounds_json}, {"runs", jruns}, {"stop", o.stop}, {"factors", jf},
                                      {"initial_runs", o.initial_runs}, {"width", st.width},
                                      {"reached", e.inversion.target_reached}, {"surrogate_sd", e.sd},
                                      {"hyperparameters", {{"signal_sd", h.signal_sd}, {"noise_sd", h.noise_sd}, {"length_scales", h.length_scales}}}};
}

}  // namespace

void Chain::adaptive() {
  const AdaptiveStage& st = config.adaptive;
  const doe::Coding coding(st.factors);
  const int k = static_cast<int>(coding.size());
  const std::string response = response_of(st.test), unit = st.measured.unit;
  const double per_si = st.measured.per_si, target = st.measured.value * per_si, spread = st.measured.spread * per_si;
  const int batch = st.batch > 0 ? st.batch : config.jobs;
  const int initial = st.initial_runs > 0 ? st.initial_runs : 2 * k + 2;

  // Every run takes its own seed (seed, seed + 1, ... in run order): the surrogate's nugget is
  // independent noise, which runs sharing a pour would not be. Replaying the same runs gives the same
  // surrogates and the same next points, so a resumed campaign asks the store for exactly these runs.
  const Eigen::MatrixXd lhs = doe::latin_hypercube(coding, initial, config.seed).coded();
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(initial + st.center_points, k);
  x.topRows(initial) = lhs;
  std::vector<double> y;
  std::vector<std::uint64_t> seeds;
  auto run_points = [&](const Eigen::MatrixXd& coded) {
    std::vector<RunRequest> reqs;
    for (Eigen::Index r = 0; r < coded.rows(); ++r) {
      core::ParameterSet s = current;
      for (int f = 0; f < k; ++f) set_into(s, coding.factor(static_cast<std::size_t>(f)).name, coding.to_natural(static_cast<std::size_t>(f), coded(r, f)));
      seeds.push_back(config.seed + seeds.size());
      reqs.push_back(request(st.test, s, seeds.back()));
    }
    for (double v : run_batch(reqs, response, per_si)) y.push_back(v);
  };
  say("adaptive", fmt::format("{} initial runs (Latin hypercube) and {} at the centre, then batches of {} up to {} runs", initial,
                              st.center_points, batch, st.budget));
  run_points(x);

  core::ReportTable rounds{"Adaptive rounds", {"round", "runs"}, {}};
  for (const auto& n : coding.names()) rounds.header.push_back(n);
  for (const std::string h : {fmt::format("predicted ({})", unit), fmt::format("surrogate sd ({})", unit), fmt::format("noise sd ({})", unit),
                              std::string("widest interval (of range)")})
    rounds.header.push_back(h);
  json jrounds = json::array();
  std::shared_ptr<const stats::GaussianProcess> gp;
  AdaptiveEstimate e;
  std::string stop;
  for (int round = 1;; ++round) {
    const Eigen::VectorXd yv = Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(y.size()));
    stats::GpOptions go;
    go.seed = config.seed;
    go.min_noise_sd = noise_floor(x, y);
    go.known_noise_sd = st.noise_sd;
    gp = std::make_shared<const stats::GaussianProcess>(stats::GaussianProcess::fit(x, yv, go));
    const Eigen::VectorXd previous = e.inversion.chosen;
    e = estimate(gp_target(response, gp, target, spread), *gp, k, config.seed);
    // Converged: narrow enough, and the point moved less than that since the last round (a surrogate
    // can be confident and wrong before its new runs have shown it; coded moves are twice the fraction).
    const bool settled = previous.size() == k && ((e.inversion.chosen - previous).cwiseAbs().array() <= 2 * st.width).all();
    const Eigen::VectorXd xn = coding.point_to_natural(e.inversion.chosen);
    std::vector<std::string> row{std::to_string(round), std::to_string(y.size())};
    for (int f = 0; f < k; ++f) row.push_back(fixed(xn[f]));
    row.insert(row.end(), {fixed(e.inversion.predicted.front()), fixed(e.sd, 3), fixed(gp->hyperparameters().noise_sd, 3),
                           std::isfinite(e.widest) ? fixed(e.widest, 3) : "target not reached"});
    rounds.rows.push_back(row);
    jrounds.push_back({{"runs", y.size()}, {"calibrated", to_vector(xn)}, {"predicted", e.inversion.predicted.front()}, {"surrogate_sd", e.sd},
                       {"noise_sd", gp->hyperparameters().noise_sd}, {"widest", std::isfinite(e.widest) ? json(e.widest) : json(nullptr)}});
    say("adaptive", fmt::format("round {}: {} runs, {}", round, y.size(),
                                std::isfinite(e.widest) ? fmt::format("widest interval {} of its range", fixed(e.widest, 3))
                                                        : std::string("the target is not reached inside the box")));
    if (e.widest <= st.width && settled) {
      stop = fmt::format("every factor's interval is within {} of its range, and the point moved less than that in the last round", st.width);
      break;
    }
    if (static_cast<int>(y.size()) >= st.budget) { stop = fmt::format("the run budget ({}) is spent", st.budget); break; }
    const int count = std::min(batch, st.budget - static_cast<int>(y.size()));
    const Eigen::MatrixXd next = next_points(*gp, e.inversion.chosen, count, st.candidates, config.seed + static_cast<std::uint64_t>(round));
    Eigen::MatrixXd grown(x.rows() + next.rows(), k);
    grown << x, next;
    x = grown;
    run_points(next);
  }
  report(*this, coding, {gp_target(response, gp, target, spread), *gp, e, rounds, jrounds, stop, x, y, seeds, initial + st.center_points});
}

}  // namespace demcal::calib::detail
