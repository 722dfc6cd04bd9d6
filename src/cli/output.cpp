#include "output.hpp"

#include <algorithm>
#include <cctype>
#include <fmt/format.h>
#include <fstream>
#include <omp.h>
#include <regex>

#include "demcal/calib/paper_calibration.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/csv.hpp"
#include "demcal/core/input_file.hpp"
#include "demcal/lab/seed_tests.hpp"

namespace demcal::cli {

void apply_override(core::ParameterSet& s, const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw core::InputError("--set", fmt::format("'{}' must be NAME=VALUE, e.g. seed-powder.restitution=0.25", spec));
  const std::string name = spec.substr(0, eq);
  double value = 0;
  if (!core::parse_number(spec.substr(eq + 1), value))
    throw core::InputError("--set " + name, fmt::format("'{}' is not a number", spec.substr(eq + 1)));
  for (auto& p : s.parameters)
    if (p.name == name) {
      p.value = value;
      p.source = "fixed";
      p.stage = "command line --set";
      return;
    }
  throw core::InputError("--set " + name, "is not a parameter of the set; --set only changes existing parameters");
}

DisplayUnit display_unit(const std::string& si_unit) {
  if (si_unit == "rad") return {"deg", 1.0 / lab::degree};
  if (si_unit == "m") return {"mm", 1e3};
  return {si_unit, 1.0};
}

core::ParameterSet load_parameters(const std::string& file, bool paper, const std::string& data) {
  if (file.empty() && !paper) throw core::InputError("--params", "give --params FILE or --paper-data");
  calib::PaperCalibrationOptions o;
  o.data_dir = data;
  return paper ? calib::calibrate_from_paper_data(o) : core::read_parameter_set(file);
}

nlohmann::json with_default_geometry(const std::string& test, nlohmann::json config) {
  if (test == "repose" && config.is_object() && !config.contains("geometry"))
    config["geometry"] = std::string(DEMCAL_SOURCE_DIR) + "/data/geometry/ft104b_repose.json";
  if ((test == "mixing" || test == "pot-flow") && config.is_object() && !config.contains("geometry"))
    config["geometry"] = std::string(DEMCAL_SOURCE_DIR) + "/data/geometry/coating_pot.json";
  return config;
}

nlohmann::json load_config(const std::string& path) {
  if (path.empty()) return nlohmann::json::object();
  std::ifstream in = core::open_input_file(path, "--config");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw core::InputError("--config", std::string("not valid JSON: ") + e.what());
  }
}

std::vector<double> parse_list(const std::string& text, const std::string& field) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const auto comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    double v = 0;
    if (!core::parse_number(item, v)) throw core::InputError(field, fmt::format("'{}' is not a number", item));
    out.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

int jobs_or_cores(int jobs) {
  if (jobs != 0) return jobs;
  return std::max(1, omp_get_max_threads());
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw core::InputError("--out", "cannot write " + path.string());
  out << text;
}

std::vector<std::string> write_tables(const core::Report& report, const std::filesystem::path& dir) {
  std::vector<std::string> written;
  std::filesystem::create_directories(dir / "tables");
  auto slug = [](const std::string& t) {
    std::string s;
    for (char c : t) s += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '-';
    while (s.find("--") != std::string::npos) s.erase(s.find("--"), 1);
    while (!s.empty() && s.back() == '-') s.pop_back();
    return s;
  };
  auto cell = [](const std::string& v) {
    return v.find_first_of(",\"") == std::string::npos ? v : "\"" + std::regex_replace(v, std::regex("\""), "\"\"") + "\"";
  };
  for (const auto& sec : report.sections)
    for (std::size_t k = 0; k < sec.tables.size(); ++k) {
      const auto path = dir / "tables" / fmt::format("{}-{}.csv", slug(sec.title), k + 1);
      std::ofstream out(path);
      if (!out) throw core::InputError("--out", "cannot write " + path.string());
      out << "# " << sec.tables[k].title << "\n";
      for (std::size_t c = 0; c < sec.tables[k].header.size(); ++c) out << (c ? "," : "") << cell(sec.tables[k].header[c]);
      out << "\n";
      for (const auto& row : sec.tables[k].rows) {
        for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << cell(row[c]);
        out << "\n";
      }
      written.push_back(path.string());
    }
  return written;
}

}  // namespace demcal::cli
