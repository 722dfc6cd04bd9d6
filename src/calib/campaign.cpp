// A campaign's driver and run machinery: the test factory, requests with their seeds, and run_campaign's stage order.
#include "demcal/calib/campaign.hpp"

#include <algorithm>
#include <fmt/format.h>

#include "campaign_internal.hpp"
#include "demcal/core/version.hpp"
#include "demcal/lab/identity_test.hpp"
#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/registry.hpp"

namespace demcal::calib {

using nlohmann::json;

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

namespace detail {

const std::vector<std::string>& Chain::factors_of(const std::string& test, const json& cfg) {
  auto it = factor_cache.find(test);
  if (it == factor_cache.end()) {
    const auto t = campaign_test_factory(config)(test, cfg);
    std::vector<std::string> names = t->factors();
    lab::append_unique(names, t->optional_factors());  // effects the user switched on in the fixed set
    it = factor_cache.emplace(test, std::move(names)).first;
  }
  return it->second;
}

RunRequest Chain::request(const std::string& test, const core::ParameterSet& params, std::uint64_t seed) {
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
           std::find(names.begin(), names.end(), lab::swapped_pair_name(p.name)) == names.end();
  });
  r.options.profile = config.profile;
  r.options.seed = seed;
  seeds.insert(seed);
  return r;
}

std::string Chain::response_of(const std::string& test) {
  const RunRequest r = request(test, current, config.seed);
  return campaign_test_factory(config)(r.test, r.config)->responses().front();
}

void Chain::set(const std::string& name, double value, const std::string& stage, double low, double high,
                std::optional<double> uncertainty, std::optional<core::Interval> interval) {
  core::Parameter p = core::make_parameter(name, value, name);
  p.source = "calibrated";
  p.stage = stage;
  p.low = low;
  p.high = high;
  p.uncertainty = uncertainty;
  p.interval = interval;
  current.set(p);
}

// Responses in display units of the measurement.
std::vector<double> Chain::run_batch(const std::vector<RunRequest>& reqs, const std::string& response, double per_si) {
  const auto out = runner(reqs);
  std::vector<double> y;
  for (const auto& r : out) y.push_back(r.value(response) * per_si);
  return y;
}

void Chain::set_into(core::ParameterSet& s, const std::string& name, double value) {
  core::Parameter p = core::make_parameter(name, value, name);
  p.source = "calibrated";
  p.stage = "design run";
  s.set(p);
}

std::vector<RunRequest> Chain::design_requests(const std::string& test, const doe::Coding& coding, const Eigen::MatrixXd& natural) {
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
std::string Chain::seed_note(const std::vector<RunRequest>& reqs) {
  std::set<std::uint64_t> seeds;
  for (const auto& r : reqs) seeds.insert(r.options.seed);
  if (seeds.size() == 1)
    return fmt::format("Seeds: all {} runs use seed {} (common random numbers: differences between points are not "
                       "seed-to-seed noise).", reqs.size(), *seeds.begin());
  return fmt::format("Seeds: distinct design points share seed {} (common random numbers); a point run again takes "
                     "the next seed each time ({}..{}), so the spread of the repeats is seed-to-seed noise (pure error).",
                     *seeds.begin(), *std::next(seeds.begin()), *seeds.rbegin());
}

}  // namespace detail

CampaignResult run_campaign(const CampaignConfig& config, const BatchRunner& runner,
                            const std::function<void(const std::string&, const std::string&)>& progress) {
  detail::Chain chain{config, runner, progress, {}, {}, {}};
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
  if (config.adaptive.enabled) chain.adaptive();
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
