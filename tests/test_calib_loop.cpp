// Closing the loop on synthetic data: an undeclared effect is flagged, traced to the right mechanism
// and removed from the residuals; no effect is added to data of the declared model; an effect
// outside the candidates leaves structure reported as unexplained. DEM runs (a seed-sized sphere
// dropped on the powder plate; a seed on the tilting plate), so these tests take tens of seconds.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "demcal/calib/executor.hpp"
#include "demcal/calib/loop.hpp"
#include "demcal/calib/run_store.hpp"
#include "demcal/calib/synth.hpp"
#include "demcal/core/error.hpp"
#include "demcal/lab/registry.hpp"
#include "support.hpp"

using namespace demcal;
using nlohmann::json;

namespace {

const json seed_and_powder = {{"seed.density", 1279},          {"seed.shear_modulus", 1.25e7}, {"seed.poisson_ratio", 0.3},
                              {"powder.density", 1833},        {"powder.shear_modulus", 3e7},  {"powder.poisson_ratio", 0.296},
                              {"seed-powder.static_friction", 0.78}, {"seed-powder.rolling_friction", 0.25}};

calib::BatchRunner plain() {
  return [](const std::vector<calib::RunRequest>& r) {
    return calib::run_plainly(r, [](const std::string& t, const json& c) { return lab::make_virtual_test(t, c); });
  };
}

// The declared model of the rebound cases: restitution calibrated, nothing else.
calib::LoopConfig rebound_config(const std::vector<std::string>& candidates = {}) {
  json j{{"schema", "demcal.loop/1"}, {"name", "test"}, {"fixed", seed_and_powder},
         {"tests", {{"rebound", {{"body", "sphere"}}}}},
         {"calibrate", json::array({{{"name", "seed-powder.restitution"}, {"low", 0.1}, {"high", 0.9}, {"start", 0.4}}})}};
  if (!candidates.empty()) j["candidates"] = candidates;
  return calib::loop_config_from_json(j);
}

const json paper_drops = {50, 100, 200, 350, 500, 700, 1000};  // mm

calib::MeasurementData rebound_data(const json& extra_truth, std::uint64_t noise_seed, const json& drops = paper_drops) {
  json params = seed_and_powder;
  params["seed-powder.restitution"] = 0.45;
  for (const auto& [k, v] : extra_truth.items()) params[k] = v;
  const json truth{{"schema", "demcal.truth/1"}, {"parameters", params}, {"tests", {{"rebound", {{"body", "sphere"}}}}},
                   {"units", {{"rebound_height", "mm"}, {"drop_height", "mm"}}},
                   {"conditions", json::array({{{"test", "rebound"}, {"grid", {{"drop_height", drops}}}, {"replicates", 3}}})},
                   {"noise", {{"relative", 0.02}, {"seed", noise_seed}}}};
  return calib::synthesize(calib::truth_config_from_json(truth), plain());
}

double chi2_dof(const calib::ModelFit& m) { return m.chi2 / (m.n - m.k); }
double heldout_chi2_n(const calib::ModelFit& m) { return m.heldout_chi2 / m.n; }

void report(const std::string& name, const calib::LoopResult& r) {
  const auto& b = r.rounds.front().model;
  const auto& a = r.final_model;
  MESSAGE(fmt::format("{}: effects [{}], ended because {}; chi2/dof {:.3g} -> {:.3g}, held-out chi2/n {:.3g} -> {:.3g}", name,
                      fmt::join(a.effects, ", "), r.ended_because, chi2_dof(b), chi2_dof(a), heldout_chi2_n(b), heldout_chi2_n(a)));
  for (std::size_t k = 0; k < r.rounds.size(); ++k)
    for (const auto& c : r.rounds[k].candidates)
      MESSAGE(fmt::format("  round {} {}: chi2 {:.4g}, dAIC {:.4g}, {}", k + 1, c.effect, c.fit.chi2, c.delta_aic, c.verdict));
}

// The undeclared effect is found: structure flagged before, the right effect adopted, χ²/dof near 1
// after (in-sample and held-out), at least 3× smaller than before.
void check_found(const calib::LoopResult& r, const std::string& effect, bool every_heldout_moves = true) {
  const auto& before = r.rounds.front().model;
  CHECK_FALSE(before.consistent_with_noise);
  CHECK(std::any_of(before.structure.begin(), before.structure.end(), [](const auto& s) { return s.significant; }));
  REQUIRE(r.final_model.effects.size() == 1);
  CHECK(r.final_model.effects.front() == effect);
  // The loop may go on past a lone lack-of-fit alarm (the replicates' spread smaller than their stated
  // uncertainty, with χ² and every structure test passed), which alpha 0.05 raises on 1 in 20 data
  // sets of the right model; no further candidate may then be adopted.
  const auto& a = r.final_model;
  const bool lone_lof_alarm = r.ended_because == "no candidate effect removes the remaining misfit" && a.chi2_p >= 0.05 && a.lof_p >= 0 &&
                              a.lof_p < 0.05 && std::none_of(a.structure.begin(), a.structure.end(), [](const auto& s) { return s.significant; });
  CHECK((r.ended_because == "residuals consistent with noise" || lone_lof_alarm));
  CHECK(chi2_dof(r.final_model) < 2.5);
  // Held out, the end conditions are extrapolations of the other six; still within the noise.
  CHECK(heldout_chi2_n(r.final_model) < 2.0);
  CHECK(chi2_dof(before) > 3 * chi2_dof(r.final_model));
  CHECK(heldout_chi2_n(before) > 3 * heldout_chi2_n(r.final_model));
  // Really held out: every leave-one-out refit moved from the full fit.
  if (every_heldout_moves) {
    CHECK(before.heldout_unmoved.empty());
    CHECK(r.final_model.heldout_unmoved.empty());
  }
}

}  // namespace

TEST_CASE("closing the loop: undeclared air drag on a falling seed is found (rebound against drop height)") {
  const auto data = rebound_data({{"air.drag_factor", 1.6}}, 11);
  const auto r = calib::run_loop(rebound_config(), data, plain());
  report("air drag", r);
  check_found(r, "air_drag");
  const auto& a = r.final_model;
  const auto it = std::find_if(a.free.begin(), a.free.end(), [](const auto& f) { return f.name == "air.drag_factor"; });
  REQUIRE(it != a.free.end());
  const std::size_t j = static_cast<std::size_t>(it - a.free.begin());
  MESSAGE(fmt::format("drag factor {:.3f} +- {:.3f} (truth 1.6)", a.estimate[j], a.standard_error[j]));
  CHECK(std::abs(a.estimate[j] - 1.6) < 4 * a.standard_error[j] + 0.1);
}

TEST_CASE("closing the loop: undeclared speed-dependent restitution is found, and not mistaken for drag") {
  const auto data = rebound_data({{"seed-powder.restitution_velocity_exponent", 0.12}}, 12);
  const auto r = calib::run_loop(rebound_config(), data, plain());
  report("e(v)", r);
  check_found(r, "velocity_dependent_restitution");
  // Drag also passes every adoption test on these data: it is reported with its AIC margin and
  // evidence ratio, and the summary carries both.
  int runner_up = 0;
  for (const auto& c : r.rounds.front().candidates)
    if (!c.adopted && c.verdict.rfind("passes", 0) == 0) {
      ++runner_up;
      CHECK(c.aic_behind_adopted > 0);
      CHECK(c.evidence_ratio == doctest::Approx(std::exp(c.aic_behind_adopted / 2)));
    }
  CHECK(runner_up >= 1);
  CHECK(r.summary["rounds"][0]["candidates"].size() == r.rounds.front().candidates.size());
}

TEST_CASE("closing the loop: seed-powder adhesion is found from slow landings (rebound from 2 to 200 mm)") {
  // JKR adhesion takes a share of a landing's energy that grows as the drop shrinks: the rebound ratio
  // falls from 0.197 at 200 mm to 0.179 at 2 mm for 0.005 J/m² (0.201 at every height without it).
  const auto data = rebound_data({{"seed-powder.surface_energy", 0.005}}, 15, {2, 5, 10, 20, 50, 100, 200});
  const auto r = calib::run_loop(rebound_config(), data, plain());
  report("adhesion", r);
  check_found(r, "seed_powder_adhesion");
  const auto& a = r.final_model;
  const auto it = std::find_if(a.free.begin(), a.free.end(), [](const auto& f) { return f.name == "seed-powder.surface_energy"; });
  REQUIRE(it != a.free.end());
  const std::size_t j = static_cast<std::size_t>(it - a.free.begin());
  MESSAGE(fmt::format("surface energy {:.4g} +- {:.2g} J/m2 (truth 0.005)", a.estimate[j], a.standard_error[j]));
  CHECK(std::abs(a.estimate[j] - 0.005) < 3 * a.standard_error[j]);
  // e(v) with k >= 0 raises slow rebounds and drag lowers fast ones: neither can stand in for adhesion.
  for (const auto& c : r.rounds.front().candidates)
    if (c.effect != "seed_powder_adhesion") CHECK(c.verdict.rfind("rejected", 0) == 0);
}

TEST_CASE("closing the loop: a constant offset of one test is reported as that test's, not fitted by an effect") {
  // Rebound and sliding angle, the static friction fixed: the sliding angle is read 2 degrees high.
  // Adhesion raises the angle to fit it in-sample but predicts nothing held out; the residuals differ
  // between tests, and the report gives each test's offset. (Read 2 degrees low, the experiment's
  // truth-offset.json, no candidate can lower the angle: the same verdict, the loop's README.)
  const std::string dir = std::string(DEMCAL_SOURCE_DIR) + "/experiments/closing-the-loop/";
  const auto config = calib::read_loop_config(dir + "config-two-tests.json");
  json truth = json::parse(std::ifstream(dir + "truth-offset.json"));
  for (double offset : {2.0}) {
    truth["conditions"][1]["offset"] = offset;
    const auto data = calib::synthesize(calib::truth_config_from_json(truth), plain());
    const auto r = calib::run_loop(config, data, plain());
    report(fmt::format("incline offset {} deg", offset), r);
    CHECK(r.final_model.effects.empty());
    CHECK(r.ended_because == "no candidate effect explains the structure");
    const auto& st = r.final_model.structure;
    CHECK(std::any_of(st.begin(), st.end(), [](const auto& s) { return s.kind == "between tests" && s.significant; }));
    const json& off = r.summary["metrics"]["after"]["offset"];
    MESSAGE(fmt::format("offsets: incline {:.3f} +- {:.3f} deg, rebound {:.4f} +- {:.4f} mm", off["incline"]["mean"].get<double>(),
                        off["incline"]["standard_error"].get<double>(), off["rebound"]["mean"].get<double>(), off["rebound"]["standard_error"].get<double>()));
    CHECK(std::abs(off["incline"]["mean"].get<double>() - offset) < 3 * off["incline"]["standard_error"].get<double>());
    CHECK(std::abs(off["rebound"]["mean"].get<double>()) < 3 * off["rebound"]["standard_error"].get<double>());
    if (offset > 0) {
      const auto& cands = r.rounds.front().candidates;
      const auto adhesion = std::find_if(cands.begin(), cands.end(), [](const auto& c) { return c.effect == "seed_powder_adhesion"; });
      REQUIRE(adhesion != cands.end());
      CHECK(adhesion->delta_aic < -10);  // in-sample it would pass ...
      CHECK(adhesion->verdict.find("held-out") != std::string::npos);  // ... held out it does not
    }
  }
}

TEST_CASE("truth: an offset is added to every replicate of its conditions, and the stated uncertainty ignores it") {
  json params = seed_and_powder;
  params["seed-powder.restitution"] = 0.45;
  json truth{{"schema", "demcal.truth/1"}, {"parameters", params}, {"tests", {{"rebound", {{"body", "sphere"}}}}}, {"units", {{"rebound_height", "mm"}}},
             {"conditions", json::array({{{"test", "rebound"}, {"replicates", 4}}, {{"test", "rebound"}, {"replicates", 4}, {"offset", 3.0}}})},
             {"noise", {{"relative", 0.01}, {"seed", 3}}}};
  const auto d = calib::synthesize(calib::truth_config_from_json(truth), plain());
  REQUIRE(d.records.size() == 2);
  const auto plain_truth = [&] {
    json t = truth;
    t["conditions"][1].erase("offset");
    return calib::synthesize(calib::truth_config_from_json(t), plain());
  }();
  for (std::size_t k = 0; k < 4; ++k) CHECK(d.records[1].replicates[k] - plain_truth.records[1].replicates[k] == doctest::Approx(0.003));
  CHECK(d.records[1].uncertainty == doctest::Approx(plain_truth.records[1].uncertainty));
  CHECK(d.records[0].value == doctest::Approx(plain_truth.records[0].value));
  truth["conditions"][1]["offset"] = "3 mm";
  CHECK_THROWS_WITH_AS(calib::truth_config_from_json(truth), doctest::Contains("conditions[1].offset"), core::InputError);
}

TEST_CASE("closing the loop: two undeclared effects at once are both found, in either order") {
  const auto data = rebound_data({{"air.drag_factor", 1.6}, {"seed-powder.restitution_velocity_exponent", 0.12}}, 14);
  const auto r = calib::run_loop(rebound_config(), data, plain());
  report("drag and e(v)", r);
  std::vector<std::string> found = r.final_model.effects;
  std::sort(found.begin(), found.end());
  CHECK(found == std::vector<std::string>{"air_drag", "velocity_dependent_restitution"});
  CHECK(r.ended_because == "residuals consistent with noise");
  CHECK(chi2_dof(r.final_model) < 2.5);
  CHECK(r.final_model.heldout_unmoved.empty());
}

TEST_CASE("closing the loop: data of the declared model get no effect, over several noise seeds") {
  // Seeds 21-23 on the paper's drop heights, 24 on the slow landings where adhesion would show.
  for (std::uint64_t seed : {21, 22, 23, 24}) {
    const auto data = seed == 24 ? rebound_data(json::object(), seed, {2, 5, 10, 20, 50, 100, 200}) : rebound_data(json::object(), seed);
    const auto r = calib::run_loop(rebound_config(), data, plain());
    report(fmt::format("null, seed {}", seed), r);
    CHECK(r.final_model.effects.empty());
    CHECK(chi2_dof(r.final_model) < 3);
  }
}

TEST_CASE("closing the loop: an effect outside the candidates is reported as unexplained structure, not fitted by a wrong one") {
  const auto data = rebound_data({{"air.drag_factor", 1.6}}, 13);
  const auto r = calib::run_loop(rebound_config({"seed_powder_adhesion", "velocity_dependent_restitution", "rolling_type_c", "moisture_cohesion"}),
                                 data, plain());
  report("drag, not a candidate", r);
  CHECK(r.final_model.effects.empty());
  CHECK(r.ended_because == "no candidate effect explains the structure");
  CHECK(std::any_of(r.final_model.structure.begin(), r.final_model.structure.end(), [](const auto& s) { return s.significant; }));
  CHECK(chi2_dof(r.final_model) > 3);
}

TEST_CASE("closing the loop: moisture cohesion raises the sliding angle with water content and is found") {
  // The experiment's files: a seed on the tilting plate at four water contents (demcal synth), the
  // declared model with static friction only, adhesion and moisture as the candidates.
  const std::string dir = std::string(DEMCAL_SOURCE_DIR) + "/experiments/closing-the-loop/";
  const auto data = calib::synthesize(calib::read_truth_config(dir + "truth-moisture.json"), plain());
  const auto config = calib::read_loop_config(dir + "config-incline.json");
  const auto store_dir = test_support::fresh_dir("loop_moisture");
  std::filesystem::create_directories(store_dir);
  calib::RunStore store((store_dir / "runs.db").string());
  calib::ExecutorOptions eo;
  eo.jobs = 2;
  const calib::BatchRunner parallel = [&](const std::vector<calib::RunRequest>& r) { return calib::run_all(r, store, eo); };
  const auto r = calib::run_loop(config, data, parallel);
  report("moisture", r);
  check_found(r, "moisture_cohesion", false);
  // The declared fit ends on the upper bound of static friction (the seed no longer slides before
  // it tips). A leave-one-out refit that cannot move from there is reported, not passed off as held
  // out; since type A holds the resting seed still, the refits do leave the bound.
  const auto& before = r.rounds.front().model;
  CHECK(before.estimate[0] == doctest::Approx(config.calibrate[0].high));
  MESSAGE(before.heldout_unmoved.size(), " of the leave-one-out refits did not move");
  CHECK(r.summary["before"]["heldout_unmoved"].size() == before.heldout_unmoved.size());
  std::filesystem::remove_all(store_dir);
}

TEST_CASE("loop and truth configs: bad input names the field") {
  auto base = json{{"schema", "demcal.loop/1"}, {"calibrate", json::array({{{"name", "seed-powder.restitution"}, {"low", 0.1}, {"high", 0.9}}})}};
  auto bad = base;
  bad["candidates"] = {"gravity_waves"};
  CHECK_THROWS_WITH_AS(calib::loop_config_from_json(bad), doctest::Contains("candidates[0]"), core::InputError);
  bad = base;
  bad["calibrate"][0]["low"] = 0.95;
  CHECK_THROWS_WITH_AS(calib::loop_config_from_json(bad), doctest::Contains("calibrate[0]"), core::InputError);
  bad = base;
  bad["surprise"] = 1;
  CHECK_THROWS_WITH_AS(calib::loop_config_from_json(bad), doctest::Contains("surprise"), core::InputError);
  const json records{{"schema", "demcal.measurements/1"}, {"records", json::array({{{"test", "rebound"}, {"value", 8.0}}})}};
  CHECK_THROWS_WITH_AS(calib::measurements_from_json(records), doctest::Contains("records[0].uncertainty"), core::InputError);
  const json reps{{"schema", "demcal.measurements/1"},
                  {"records", json::array({{{"test", "rebound"}, {"replicates", {8.0, 8.4, 7.9}}}})}};
  const auto d = calib::measurements_from_json(reps);
  CHECK(d.records[0].value == doctest::Approx(8.1));
  CHECK(d.records[0].uncertainty == doctest::Approx(std::sqrt((0.01 + 0.09 + 0.04) / 2 / 3)));
  const json truth{{"schema", "demcal.truth/1"}, {"parameters", {{"seed.density", 1279}}},
                   {"conditions", json::array({{{"test", "rebound"}}})}};
  CHECK_THROWS_WITH_AS(calib::truth_config_from_json(truth), doctest::Contains("noise"), core::InputError);
  json huge = truth;
  huge["noise"] = {{"relative", 0.01}};
  json many = json::array();
  for (int k = 0; k < 101; ++k) many.push_back(0.05 + 0.001 * k);
  huge["conditions"][0]["grid"] = {{"drop_height", many}, {"impact_steps", many}};
  CHECK_THROWS_WITH_AS(calib::truth_config_from_json(huge), doctest::Contains("10201 combinations"), core::InputError);
}

TEST_CASE("measurements: the docs' example reads its values in the unit it states; a value without a stated unit is refused") {
  // The JSON example of docs/closing-the-loop.md, as a user would copy it.
  std::ifstream doc(std::string(DEMCAL_SOURCE_DIR) + "/docs/closing-the-loop.md");
  const std::string text((std::istreambuf_iterator<char>(doc)), std::istreambuf_iterator<char>());
  const auto start = text.find("{\"schema\": \"demcal.measurements/1\"");
  REQUIRE(start != std::string::npos);
  const auto end = text.find("```", start);
  const auto d = calib::measurements_from_json(json::parse(text.substr(start, end - start)));
  REQUIRE(d.records.size() == 2);
  CHECK(d.records[1].response == "rebound_height");
  CHECK(d.records[1].value == doctest::Approx(0.0152));         // 15.2 mm, not 15.2 m
  CHECK(d.records[1].conditions.at("drop_height") == doctest::Approx(0.300));
  const json unitless{{"schema", "demcal.measurements/1"}, {"units", {{"drop_height", "mm"}}},
                      {"records", json::array({{{"test", "rebound"}, {"conditions", {{"drop_height", 150}}}, {"value", 8.0}, {"uncertainty", 0.2}}})}};
  CHECK_THROWS_WITH_AS(calib::measurements_from_json(unitless), doctest::Contains("records[0]: the unit of its value is not stated"),
                       core::InputError);
}

TEST_CASE("measurements: a CSV's value unit, a synth file's round trip, both in the unit they state") {
  const auto dir = test_support::fresh_dir("measurements_units");
  std::filesystem::create_directories(dir);
  const auto csv = dir / "rebound.csv";
  std::ofstream(csv) << "test,drop_height[mm],value[mm],uncertainty\nrebound,150,8.0,0.2\nrebound,300,15.2,0.3\n";
  const auto d = calib::read_measurements(csv.string());
  CHECK(d.records[1].response == "rebound_height");
  CHECK(d.records[1].value == doctest::Approx(0.0152));
  CHECK(d.records[1].uncertainty == doctest::Approx(0.0003));
  CHECK(calib::per_si(d, "rebound_height") == doctest::Approx(1000));
  // Written and read back: the same SI values.
  const auto back = calib::measurements_from_json(calib::to_json(d));
  CHECK(back.records[1].value == doctest::Approx(0.0152));
  CHECK(back.records[0].conditions.at("drop_height") == doctest::Approx(0.150));
  std::filesystem::remove_all(dir);
}
