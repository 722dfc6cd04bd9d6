// Campaign stage: the screening's replicates per run, chosen against the test's noise for a stated
// effect of interest, and what the screening could detect.
#include <fmt/format.h>

#include "campaign_internal.hpp"
#include "demcal/stats/power.hpp"
#include "demcal/stats/sample_summary.hpp"

namespace demcal::calib::detail {

int Chain::screening_replicates(const doe::Coding& coding, const stats::ScreeningDesignSize& size) {
  const ScreeningStage& sc = config.screening;
  if (!sc.effect_of_interest) return sc.replicates;
  const std::string unit = sc.measured.unit;
  core::ReportSection sec{"Noise and replicates of the screening", {}, {}, {}};
  double sd = 0;
  std::string how;
  std::vector<double> y;  // the centre's runs, when measured
  if (sc.noise_sd) {
    sd = *sc.noise_sd;
    how = "as stated in the config (screening.noise_sd)";
  } else {
    // The centre's runs take seeds seed, seed + 1, ...: the same runs as the screening's own centre
    // points of each replicate, so the store serves those again.
    Eigen::MatrixXd centre(sc.noise_replicates, static_cast<Eigen::Index>(coding.size()));
    for (std::size_t f = 0; f < coding.size(); ++f) centre.col(static_cast<Eigen::Index>(f)).setConstant(coding.centre(f));
    say("screening noise", fmt::format("{} runs of {} at the centre of the screened box", sc.noise_replicates, sc.test));
    const auto reqs = design_requests(sc.test, coding, centre);
    const std::string response = response_of(sc.test);
    y = run_batch(reqs, response, sc.measured.per_si);
    const stats::SampleSummary sm = stats::summarize_sample(y);
    sd = sm.sd;
    how = fmt::format("from {} runs at the centre of the screened box: mean {} {}, 95 % interval {} to {}", y.size(), fixed(sm.mean), unit,
                      fixed(sm.ci_low), fixed(sm.ci_high));
    core::ReportTable t{"Runs at the centre (noise)", {"seed", fmt::format("{} ({})", response, unit)}, {}};
    for (std::size_t k = 0; k < y.size(); ++k) t.rows.push_back({std::to_string(reqs[k].options.seed), fixed(y[k])});
    sec.tables.push_back(t);
    sec.notes.push_back(seed_note(reqs));
  }
  json noise{{"sd", sd}, {"source", sc.noise_sd ? "stated" : "measured"}, {"effect_of_interest", *sc.effect_of_interest},
             {"alpha", sc.alpha}, {"target_power", sc.power}, {"y", y}};
  int replicates = 1;
  if (!(sd > 0)) {
    sec.notes.push_back(fmt::format("Noise sd 0 {} {}: the test repeats itself exactly, so one run per design point detects any effect.", unit, how));
  } else {
    const auto p = stats::replicates_for_power(size, *sc.effect_of_interest, sd, sc.alpha, sc.power, sc.max_replicates);
    replicates = p.replicates;
    noise.update({{"replicates", p.replicates}, {"power", p.power}, {"detectable_effect", p.detectable_effect}, {"se_effect", p.se_effect}});
    sec.notes.push_back(fmt::format("Noise sd {} {} {}.", fixed(sd, 3), unit, how));
    sec.notes.push_back(fmt::format(
        "{} replicate(s) of the {} runs: an effect of {} {} is detected with power {:.2f} at alpha = {} (effects' se {} {}, {} df); "
        "the smallest effect detected with power {} is {} {}.{}",
        p.replicates, size.factorial_runs + size.centre_runs, fixed(*sc.effect_of_interest), unit, p.power, sc.alpha, fixed(p.se_effect, 3), unit,
        p.df, sc.power, fixed(p.detectable_effect, 3), unit,
        p.power < sc.power ? fmt::format(" The power asked for ({}) is NOT reached within max_replicates = {}.", sc.power, sc.max_replicates) : ""));
  }
  say("screening noise", fmt::format("noise sd {} {}: {} replicate(s) per run", fixed(sd, 3), unit, replicates));
  result.report.sections.push_back(sec);
  result.summary["screening_noise"] = noise;
  return replicates;
}

}  // namespace demcal::calib::detail
