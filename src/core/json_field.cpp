#include "demcal/core/json_field.hpp"

#include <algorithm>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <utility>
#include <vector>

#include "demcal/core/input_file.hpp"
namespace demcal::core {

using nlohmann::json;

void check_keys(const json& j, const std::string& field, const std::set<std::string>& allowed) {
  if (!j.is_object()) throw InputError(field.empty() ? "config" : field, "must be a JSON object");
  for (const auto& [key, value] : j.items())
    if (!allowed.count(key)) {
      std::string known;
      for (const auto& k : allowed) known += (known.empty() ? "" : ", ") + k;
      throw InputError(field.empty() ? key : field + "." + key, "unknown key; allowed: " + known);
    }
}

double required_number(const json& j, const std::string& key, const std::string& field) {
  if (!j.contains(key)) throw InputError(field + "." + key, "is required");
  if (!j.at(key).is_number()) throw InputError(field + "." + key, "must be a number");
  const double v = j.at(key).get<double>();
  if (!std::isfinite(v)) throw InputError(field + "." + key, "must be finite");
  return v;
}

std::string required_text(const json& j, const std::string& key, const std::string& field) {
  if (!j.contains(key) || !j.at(key).is_string()) throw InputError(field + "." + key, "is required (a string)");
  return j.at(key).get<std::string>();
}

void require_file_name(const std::string& field, const std::string& name) {
  const bool plain = !name.empty() && name.size() <= 128 && name.front() != '.' && name.front() != ' ' && name.back() != ' ' &&
                     std::all_of(name.begin(), name.end(), [](unsigned char c) { return std::isalnum(c) || c == '.' || c == '-' || c == '_' || c == ' '; });
  if (!plain)
    throw InputError(field, fmt::format("'{}' becomes a folder name under the output root: use letters, digits, spaces, '.', '-' and "
                                        "'_' only (1-128 characters, not starting with '.' or a space)", name));
}

json read_json_file(const std::string& path, const std::string& field) {
  std::ifstream in = open_input_file(path, field);
  try {
    return json::parse(in);
  } catch (const json::exception& e) {  // parse errors, and numbers beyond double range (1e999)
    throw InputError(field, fmt::format("{} is not valid JSON: {}", path, e.what()));
  }
}

double display_unit_factor(std::string_view unit, const std::string& field) {
  constexpr double deg = std::numbers::pi / 180;
  static const std::vector<std::pair<std::string_view, double>> units{
      {"m", 1},      {"mm", 1e-3},  {"rad", 1},    {"deg", deg}, {"s", 1},     {"m/s", 1},      {"mm/s", 1e-3}, {"rad/s", 1},
      {"deg/s", deg}, {"kg", 1},    {"g", 1e-3},   {"%", 1e-2},  {"-", 1},     {"J/m^2", 1},    {"Pa", 1}};
  std::string known;
  for (const auto& [name, factor] : units) {
    if (name == unit) return factor;
    known += (known.empty() ? "" : ", ") + std::string(name);
  }
  throw InputError(field, fmt::format("'{}' is not a known unit; allowed: {}", unit, known));
}

void read_number_fields(const nlohmann::json& j, const std::string& what, const std::vector<NumberField>& fields) {
  if (!j.is_object()) throw InputError(what, "must be a JSON object");
  for (const auto& [key, value] : j.items()) {
    const auto f = std::find_if(fields.begin(), fields.end(), [&](const NumberField& nf) { return key == nf.key; });
    if (f == fields.end()) {
      std::string known;
      for (const auto& nf : fields) known += (known.empty() ? "" : ", ") + std::string(nf.key);
      throw InputError(fmt::format("{}.{}", what, key), "unknown key; allowed: " + known);
    }
    if (!value.is_number()) throw InputError(fmt::format("{}.{}", what, key), "must be a number");
    const double v = value.get<double>();
    if (f->whole && !value.is_number_integer())
      throw InputError(fmt::format("{}.{}", what, key), fmt::format("must be a whole number, not {}", value.dump()));
    require_in_range(fmt::format("{}.{}", what, key), v, f->lo, f->hi);
    *f->target = v * f->scale;
  }
}

}  // namespace demcal::core
