// Campaign stage: the path of steepest ascent (or descent) from the screening's centre, run a few steps
// at a time and stopped once a step's mean has passed the measured value by more than its noise.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "campaign_internal.hpp"
#include "demcal/doe/path.hpp"
#include "demcal/stats/distributions.hpp"

namespace demcal::calib::detail {

// A step has passed the target when (ȳ_s − y*)·direction > 1.96·σ/√r (direction +1 ascending), σ the
// screening's residual sd, r the replicates per step: beyond that the later steps only move away. The
// steps run in rounds of ⌈jobs / r⌉ so the machine stays busy; the best step is the one closest to y*.
Eigen::VectorXd Chain::steepest_path(const PathRequest& pr) {
  const ScreeningStage& sc = config.screening;
  const doe::Coding& coding = pr.coding;
  doe::SteepestPathOptions po;
  po.ascent = pr.centre_response < pr.target;
  po.step = config.ascent.step;
  po.n_steps = config.ascent.steps;
  for (auto f : pr.moving) po.moving.push_back(coding.factor(f).name);
  const doe::Design path = doe::steepest_path(coding, pr.coefficients, po);
  const auto n_steps = static_cast<Eigen::Index>(path.runs());
  const double se = pr.noise_sd > 0 ? pr.noise_sd / std::sqrt(static_cast<double>(pr.replicates)) : 0;
  const double z = stats::z_975, direction = po.ascent ? 1 : -1;
  const Eigen::Index per_round = std::max<Eigen::Index>(1, (config.jobs + pr.replicates - 1) / pr.replicates);
  say("steepest ascent", fmt::format("up to {} steps along the path, {} at a time", n_steps, per_round));

  std::vector<double> y_path;
  std::vector<RunRequest> all_requests;
  std::string stop = se > 0 ? "every step ran: no step passed the measured value by more than 1.96 se"
                            : "every step ran: no noise estimate (the screening left no residual df), so no stopping test";
  for (Eigen::Index first = 0; first < n_steps; first += per_round) {
    const Eigen::Index count = std::min(per_round, n_steps - first);
    const Eigen::MatrixXd steps = path.natural().middleRows(first, count);
    const auto reqs = design_requests(sc.test, coding, steps.replicate(pr.replicates, 1));
    const auto y = run_batch(reqs, pr.response, sc.measured.per_si);
    all_requests.insert(all_requests.end(), reqs.begin(), reqs.end());
    bool passed = false;
    for (Eigen::Index s = 0; s < count; ++s) {
      double mean = 0;
      for (int j = 0; j < pr.replicates; ++j) mean += y[static_cast<std::size_t>(s + j * count)] / pr.replicates;
      y_path.push_back(mean);
      if (!passed && se > 0 && (mean - pr.target) * direction > z * se) {
        passed = true;
        stop = fmt::format("step {} passed the measured value by {} {} (> 1.96 se = {} {}); the steps after it were not run",
                           first + s, fixed(std::abs(mean - pr.target)), sc.measured.unit, fixed(z * se, 3), sc.measured.unit);
      }
    }
    if (passed) break;
  }
  std::size_t best = 0;
  for (std::size_t s = 0; s < y_path.size(); ++s)
    if (std::abs(y_path[s] - pr.target) < std::abs(y_path[best] - pr.target)) best = s;

  core::ReportTable t{fmt::format("Steepest {} path (coded step {} on the largest effect{})", po.ascent ? "ascent" : "descent", po.step,
                                  pr.replicates > 1 ? fmt::format("; mean of {} replicates per step", pr.replicates) : ""),
                      {"step"}, {}};
  for (auto f : pr.moving) t.header.push_back(coding.factor(f).name);
  t.header.push_back(fmt::format("{} ({})", pr.response, sc.measured.unit));
  if (se > 0) t.header.push_back("95 % interval");
  const Eigen::MatrixXd pn = path.natural();
  for (std::size_t r = 0; r < y_path.size(); ++r) {
    std::vector<std::string> row{std::to_string(r)};
    for (auto f : pr.moving) row.push_back(fixed(pn(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(f))));
    row.push_back(fixed(y_path[r]));
    if (se > 0) row.push_back(fmt::format("{} to {}", fixed(y_path[r] - z * se), fixed(y_path[r] + z * se)));
    t.rows.push_back(row);
  }
  result.report.sections.push_back(
      {"Steepest ascent", {}, {t},
       {fmt::format("Step {} is closest to the measured {} {}.", best, fixed(pr.target), sc.measured.unit),
        fmt::format("Stopped: {}{}.", stop, se > 0 ? fmt::format(" (se = residual sd {} {} of the screening / sqrt({}))", fixed(pr.noise_sd, 3),
                                                                  sc.measured.unit, pr.replicates) : ""),
        seed_note(all_requests)}});
  result.summary["ascent"] = {{"y", y_path}, {"best_step", best}, {"steps_run", y_path.size()}, {"steps_planned", n_steps},
                              {"stop", stop}, {"se", se}};
  return path.coded().row(static_cast<Eigen::Index>(best)).transpose();
}

}  // namespace demcal::calib::detail
