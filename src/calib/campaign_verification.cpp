// Campaign stage: verification runs with new seeds at the calibrated point, tested against the measurements.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <limits>

#include "campaign_internal.hpp"
#include "demcal/stats/sample_summary.hpp"

namespace demcal::calib::detail {

// The runs' mean with its 95 % t interval, and whether it agrees with the measurement: z = (ȳ − y_m) /
// √(se² + s_m²) against ±1.96, the measurement's spread s_m counting as the uncertainty of its value.
Chain::Verified Chain::verify(const std::string& test, const Measurement& m) {
  const VerificationStage& v = config.verification;
  const std::string response = response_of(test);
  std::vector<RunRequest> reqs;
  for (int r = 0; r < v.replicates; ++r) {
    reqs.push_back(request(test, current, config.seed + v.seed_offset + static_cast<std::uint64_t>(r)));
    if (v.snapshot_dir.empty()) continue;
    // Emptied first: a run taken from the store writes nothing, and must not show an older run's files.
    const auto dir = std::filesystem::path(v.snapshot_dir) / fmt::format("{}-seed-{}", test, reqs.back().options.seed);
    std::filesystem::remove_all(dir);
    reqs.back().options.vtk_dir = dir.string();
  }
  say("verification", fmt::format("{} runs of {} with new seeds", reqs.size(), test));
  Verified out;
  out.y = run_batch(reqs, response, m.per_si);
  for (const RunRequest& r : reqs) {
    json files = json::array();
    if (!r.options.vtk_dir.empty() && std::filesystem::is_directory(r.options.vtk_dir))
      for (const auto& f : std::filesystem::directory_iterator(r.options.vtk_dir)) files.push_back(f.path().string());
    std::sort(files.begin(), files.end());
    out.snapshots.push_back({{"seed", r.options.seed}, {"files", files}});
  }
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

// The chain's main response (screening or adaptive, else the last sweep, else the first joint test) sets the
// campaign's verification figures; every other joint response is verified beside it.
void Chain::verify_all() {
  std::vector<std::pair<std::string, Measurement>> checks;
  if (config.screening.enabled) checks.push_back({config.screening.test, config.screening.measured});
  else if (config.adaptive.enabled) checks.push_back({config.adaptive.test, config.adaptive.measured});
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
                 {"z", std::isfinite(v.z) ? json(v.z) : json(nullptr)}, {"consistent", v.consistent}, {"relative_error", v.error},
                 {"snapshots", v.snapshots}};
    if (c == 0) {
      result.verification_mean = v.mean, result.verification_sd = v.sd, result.verification_error = v.error;
      result.summary["verification"] = j;
    } else {
      result.summary["verification_other"].push_back(j);
    }
  }
}

}  // namespace demcal::calib::detail
