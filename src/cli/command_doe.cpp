// demcal doe <kind>: prints an experimental design as CSV or JSON, in coded and natural units.
#include <fmt/format.h>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "demcal/core/input_file.hpp"
#include "demcal/core/error.hpp"
#include "demcal/doe/doe.hpp"

namespace demcal::cli {

namespace {
struct DoeArgs {
  std::vector<std::string> factor_specs;
  std::string factors_file;
  int runs = 12, center = 0, levels = 6, points = 6, steps = 5;
  std::string ccd_type = "face-centred";
  std::vector<double> start, end, coefficients;
  double step = 1.0;
  bool descent = false;
  std::optional<std::uint64_t> randomize;
  std::string format = "csv";
};

std::vector<doe::Factor> read_factors(const DoeArgs& a) {
  std::vector<doe::Factor> f;
  if (!a.factors_file.empty()) {
    std::ifstream in = core::open_input_file(a.factors_file, "--factors");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
      throw core::InputError(a.factors_file, std::string("is not valid JSON: ") + e.what());
    }
    f = doe::factors_from_json(j.is_object() && j.contains("factors") ? j.at("factors") : j, "factors");
  }
  for (std::size_t i = 0; i < a.factor_specs.size(); ++i)
    f.push_back(doe::parse_factor_spec(a.factor_specs[i], "--factor " + a.factor_specs[i]));
  if (f.empty()) throw core::InputError("--factor", "give at least one factor as NAME=LOW:HIGH[:UNIT] or --factors FILE");
  doe::validate_factors(f, "factors");
  return f;
}

Eigen::VectorXd vec(const std::vector<double>& v, std::size_t k, const char* field) {
  if (v.size() != k)
    throw core::InputError(field, fmt::format("needs {} comma-separated coded values (one per factor), got {}", k, v.size()));
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

void print(const doe::Design& d, const DoeArgs& a) {
  const doe::Design out = a.randomize ? doe::randomize_run_order(d, *a.randomize) : d;
  if (a.format == "json") std::cout << doe::design_to_json(out).dump(2) << "\n";
  else doe::design_to_csv(out, std::cout);
}

CLI::App* with_common(CLI::App* sub, const std::shared_ptr<DoeArgs>& a) {
  sub->add_option("--factor,-f", a->factor_specs, "factor as NAME=LOW:HIGH[:UNIT] (repeatable)");
  sub->add_option("--factors", a->factors_file, "JSON file: [{\"name\",\"low\",\"high\",\"unit\"}, ...]");
  sub->add_option("--randomize", a->randomize, "randomize the run order with this seed")->check(CLI::NonNegativeNumber);
  sub->add_option("--format", a->format, "csv | json")->check(CLI::IsMember({"csv", "json"}))->capture_default_str();
  return sub;
}
}  // namespace

void add_doe_command(CLI::App& app) {
  auto* doe_cmd = app.add_subcommand("doe", "print an experimental design (coded and natural units)");
  doe_cmd->require_subcommand(1);
  auto a = std::make_shared<DoeArgs>();

  auto* ff = with_common(doe_cmd->add_subcommand("factorial", "two-level full factorial 2^k"), a);
  ff->add_option("--center", a->center, "centre points")->capture_default_str();
  ff->callback([a] { print(doe::full_factorial(doe::Coding(read_factors(*a)), a->center), *a); });

  auto* pb = with_common(doe_cmd->add_subcommand("plackett-burman", "Plackett-Burman screening (8, 12, 16, 20, 24 runs)"), a);
  pb->add_option("--runs", a->runs, "runs: 8, 12, 16, 20 or 24")->capture_default_str();
  pb->add_option("--center", a->center, "centre points")->capture_default_str();
  pb->callback([a] { print(doe::plackett_burman(doe::Coding(read_factors(*a)), a->runs, a->center), *a); });

  auto* bbd = with_common(doe_cmd->add_subcommand("box-behnken", "Box-Behnken for 3 to 7 factors"), a);
  bbd->add_option("--center", a->center, "centre points")->capture_default_str();
  bbd->callback([a] { print(doe::box_behnken(doe::Coding(read_factors(*a)), a->center), *a); });

  auto* ccd = with_common(doe_cmd->add_subcommand("central-composite", "central composite (face-centred or rotatable)"), a);
  ccd->add_option("--type", a->ccd_type, "face-centred | rotatable")
      ->check(CLI::IsMember({"face-centred", "rotatable"}))->capture_default_str();
  ccd->add_option("--center", a->center, "centre points")->capture_default_str();
  ccd->callback([a] {
    const auto type = a->ccd_type == "rotatable" ? doe::CcdType::rotatable : doe::CcdType::face_centred;
    print(doe::central_composite(doe::Coding(read_factors(*a)), type, a->center), *a);
  });

  auto* sweep = with_common(doe_cmd->add_subcommand("sweep", "one-factor sweep, evenly spaced from low to high"), a);
  sweep->add_option("--levels", a->levels, "number of levels")->capture_default_str();
  sweep->callback([a] {
    const auto f = read_factors(*a);
    if (f.size() != 1) throw core::InputError("--factor", fmt::format("a sweep takes exactly one factor, got {}", f.size()));
    print(doe::one_factor_sweep(f[0], a->levels), *a);
  });

  auto* path = with_common(doe_cmd->add_subcommand("path", "straight path between two coded points (as the paper's Table 8)"), a);
  path->add_option("--start", a->start, "coded start point, comma-separated")->delimiter(',')->required();
  path->add_option("--end", a->end, "coded end point, comma-separated")->delimiter(',')->required();
  path->add_option("--points", a->points, "points on the path, ends included")->capture_default_str();
  path->callback([a] {
    const doe::Coding c(read_factors(*a));
    print(doe::linear_path(c, vec(a->start, c.size(), "--start"), vec(a->end, c.size(), "--end"), a->points), *a);
  });

  auto* sp = with_common(doe_cmd->add_subcommand("steepest", "path of steepest ascent/descent of a first-order model"), a);
  sp->add_option("--coefficients", a->coefficients, "coded first-order coefficients b1,...,bk")->delimiter(',')->required();
  sp->add_option("--step", a->step, "coded step of the factor with the largest |b|")->capture_default_str();
  sp->add_option("--steps", a->steps, "points after the centre")->capture_default_str();
  sp->add_flag("--descent", a->descent, "steepest descent instead of ascent");
  sp->callback([a] {
    const doe::Coding c(read_factors(*a));
    doe::SteepestPathOptions o;
    o.ascent = !a->descent;
    o.step = a->step;
    o.n_steps = a->steps;
    print(doe::steepest_path(c, vec(a->coefficients, c.size(), "--coefficients"), o), *a);
  });
}

}  // namespace demcal::cli
