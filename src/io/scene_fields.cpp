// Strict reading of one scene JSON value: every helper names the field by its JSON path.
#include <fmt/format.h>

#include "scene_internal.hpp"

namespace demcal::io::detail {

using core::InputError;
using dem::Vec3;

std::string join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

void require_object(const json& j, const std::string& field, std::initializer_list<const char*> allowed) {
  if (!j.is_object()) throw InputError(field, fmt::format("must be a JSON object, not {}", j.type_name()));
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) {
      std::vector<std::string> list(allowed.begin(), allowed.end());
      throw InputError(field.empty() ? key : field + "." + key, "unknown key; allowed keys: " + join(list));
    }
  }
}

std::string path(const std::string& field, const char* key) { return field.empty() ? key : field + "." + key; }

const json& member(const json& j, const char* key, const std::string& field) {
  if (!j.contains(key)) throw InputError(path(field, key), "is required");
  return j.at(key);
}

double number(const json& v, const std::string& field) {
  if (!v.is_number()) throw InputError(field, fmt::format("must be a number, not {}", v.type_name()));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(field, "must be finite");
  return x;
}
double number(const json& j, const char* key, const std::string& field) {
  return number(member(j, key, field), path(field, key));
}
std::optional<double> optional_number(const json& j, const char* key, const std::string& field) {
  if (!j.contains(key)) return std::nullopt;
  return number(j.at(key), path(field, key));
}

bool boolean(const json& j, const char* key, const std::string& field, bool fallback) {
  if (!j.contains(key)) return fallback;
  if (!j.at(key).is_boolean())
    throw InputError(path(field, key), fmt::format("must be true or false, not {}", j.at(key).type_name()));
  return j.at(key).get<bool>();
}

std::string text(const json& v, const std::string& field) {
  if (!v.is_string()) throw InputError(field, fmt::format("must be a string, not {}", v.type_name()));
  return v.get<std::string>();
}
std::string text(const json& j, const char* key, const std::string& field) {
  return text(member(j, key, field), path(field, key));
}
std::string optional_text(const json& j, const char* key, const std::string& field, std::string fallback) {
  return j.contains(key) ? text(j.at(key), path(field, key)) : fallback;
}

std::uint64_t unsigned_integer(const json& v, const std::string& field) {
  if (!v.is_number_integer() || (v.is_number_integer() && !v.is_number_unsigned() && v.get<long long>() < 0))
    throw InputError(field, fmt::format("must be a non-negative integer, not {}", v.dump()));
  return v.get<std::uint64_t>();
}

Vec3 vector3(const json& v, const std::string& field) {
  const auto r = numbers<3>(v, field, "an array of 3 numbers [x, y, z]");
  return Vec3(r[0], r[1], r[2]);
}
Vec3 vector3(const json& j, const char* key, const std::string& field) {
  return vector3(member(j, key, field), path(field, key));
}
Vec3 optional_vector3(const json& j, const char* key, const std::string& field, const Vec3& fallback) {
  return j.contains(key) ? vector3(j.at(key), path(field, key)) : fallback;
}

const json& optional_array(const json& j, const char* key, const std::string& field) {
  static const json empty = json::array();
  if (!j.contains(key)) return empty;
  if (!j.at(key).is_array())
    throw InputError(path(field, key), fmt::format("must be an array, not {}", j.at(key).type_name()));
  return j.at(key);
}

std::size_t material_index(const std::vector<dem::Material>& materials, const json& v, const std::string& field) {
  const std::string name = text(v, field);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < materials.size(); ++i) {
    if (materials[i].name == name) return i;
    names.push_back(materials[i].name);
  }
  throw InputError(field, fmt::format("unknown material '{}'; defined materials: {}", name, join(names)));
}

}  // namespace demcal::io::detail
