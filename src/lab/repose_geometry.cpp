#include "demcal/lab/repose_geometry.hpp"

#include <array>
#include <cmath>
#include <fmt/format.h>
#include <fstream>

#include "demcal/core/error.hpp"
#include "demcal/core/input_file.hpp"

namespace demcal::lab {

using core::InputError;
using nlohmann::json;

namespace {

constexpr double mm = 1e-3;

// One table of the length keys, so reading, writing and the allowed-key list cannot disagree.
struct LengthKey {
  const char* key;
  double ReposeGeometry::*member;
};
constexpr std::array<LengthKey, 5> length_keys{{
    {"funnel_top_diameter_mm", &ReposeGeometry::funnel_top_diameter},
    {"funnel_outlet_diameter_mm", &ReposeGeometry::funnel_outlet_diameter},
    {"funnel_height_mm", &ReposeGeometry::funnel_height},
    {"nozzle_height_mm", &ReposeGeometry::nozzle_height},
    {"base_plate_diameter_mm", &ReposeGeometry::base_plate_diameter},
}};

std::string allowed_keys() {
  std::string s = "schema, name, source";
  for (const auto& k : length_keys) s += std::string(", ") + k.key;
  return s;
}

std::string text_field(const json& j, const char* key, const std::string& field) {
  if (!j.contains(key)) throw InputError(field + "." + key, "is required");
  if (!j.at(key).is_string()) throw InputError(field + "." + key, fmt::format("must be a string, not {}", j.at(key).type_name()));
  return j.at(key).get<std::string>();
}

}  // namespace

double ReposeGeometry::funnel_half_angle() const {
  return std::atan((funnel_top_diameter - funnel_outlet_diameter) / (2 * funnel_height));
}

ReposeGeometry repose_geometry_from_json(const json& j) {
  const std::string f = "repose_geometry";
  if (!j.is_object()) throw InputError(f, "must be a JSON object");
  for (const auto& [key, value] : j.items()) {
    bool known = key == "schema" || key == "name" || key == "source";
    for (const auto& k : length_keys) known = known || key == k.key;
    if (!known) throw InputError(f + "." + key, "unknown key; allowed keys: " + allowed_keys());
  }
  const auto schema = text_field(j, "schema", f);
  if (schema != repose_geometry_schema)
    throw InputError(f + ".schema", fmt::format("is '{}'; expected '{}'", schema, repose_geometry_schema));

  ReposeGeometry g;
  g.name = text_field(j, "name", f);
  g.source = text_field(j, "source", f);
  if (g.source.empty()) throw InputError(f + ".source", "must say where the dimensions come from or what was assumed");
  for (const auto& k : length_keys) {
    const std::string field = f + "." + k.key;
    if (!j.contains(k.key)) throw InputError(field, "is required");
    if (!j.at(k.key).is_number()) throw InputError(field, fmt::format("must be a number (mm), not {}", j.at(k.key).type_name()));
    const double v = j.at(k.key).get<double>();
    core::require_in_range(field, v, 1e-3, 1e4);
    g.*k.member = v * mm;
  }
  if (g.funnel_outlet_diameter >= g.funnel_top_diameter)
    throw InputError(f + ".funnel_outlet_diameter_mm", "must be smaller than funnel_top_diameter_mm");
  if (g.base_plate_diameter <= g.funnel_outlet_diameter)
    throw InputError(f + ".base_plate_diameter_mm", "must be larger than funnel_outlet_diameter_mm");
  return g;
}

ReposeGeometry read_repose_geometry(const std::string& path) {
  std::ifstream in = core::open_input_file(path, path);
  json j;
  try {
    in >> j;
  } catch (const json::exception& e) {
    throw InputError(path, std::string("is not valid JSON: ") + e.what());
  }
  return repose_geometry_from_json(j);
}

json repose_geometry_to_json(const ReposeGeometry& g) {
  json j{{"schema", repose_geometry_schema}, {"name", g.name}, {"source", g.source}};
  for (const auto& k : length_keys) j[k.key] = g.*k.member / mm;
  return j;
}

}  // namespace demcal::lab
