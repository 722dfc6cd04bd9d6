// Typed reading of one JSON value of a config, with the config path of the value in the error.
#pragma once
#include <cstdint>
#include <fmt/format.h>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "demcal/core/error.hpp"

namespace demcal::core {

// j as T; a value of the wrong type is an InputError naming `field` and the type found. An integer
// target takes only a whole JSON number within its range (2.5 is not truncated, −1 does not wrap to
// an unsigned 2⁶⁴ − 1), and a bool only true or false.
template <class T>
T get_as(const nlohmann::json& j, const std::string& field) {
  if constexpr (std::is_same_v<T, bool>) {
    if (!j.is_boolean()) throw InputError(field, fmt::format("must be true or false, not {}", j.dump()));
  } else if constexpr (std::is_integral_v<T>) {
    if (!j.is_number_integer()) throw InputError(field, fmt::format("must be a whole number, not {}", j.dump()));
    const bool fits = j.is_number_unsigned()
                          ? j.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())
                          : j.get<std::int64_t>() >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                                (std::is_unsigned_v<T> || j.get<std::int64_t>() <= static_cast<std::int64_t>(std::numeric_limits<T>::max()));
    if (!fits)
      throw InputError(field, fmt::format("value {} is outside the allowed range [{}, {}]", j.dump(), std::numeric_limits<T>::min(),
                                          std::numeric_limits<T>::max()));
  }
  try {
    return j.get<T>();
  } catch (const nlohmann::json::exception&) {
    throw InputError(field, fmt::format("has the wrong type ({})", j.type_name()));
  }
}

// InputError naming `field` unless j is an object whose keys are all in `allowed` (the message
// lists them).
void check_keys(const nlohmann::json& j, const std::string& field, const std::set<std::string>& allowed);
// j[key] as a finite number / a string; InputError naming field.key when absent or of the wrong type.
double required_number(const nlohmann::json& j, const std::string& key, const std::string& field);
std::string required_text(const nlohmann::json& j, const std::string& key, const std::string& field);

// Strict reading of a flat JSON object of numbers: each key maps to a target with its range. The
// JSON value (in the range [lo, hi], in JSON units) times scale lands in *target; an unknown key, a
// non-number or a value out of range is an InputError naming `what.key`.
struct NumberField {
  const char* key;
  double* target;
  double lo, hi, scale;
  bool whole = false;  // a count: only a whole number is accepted, never truncated
};
void read_number_fields(const nlohmann::json& j, const std::string& what, const std::vector<NumberField>& fields);

// A name that becomes a folder under the output root ("out/<name>"): InputError naming `field` unless
// it is a plain file name (letters, digits, spaces, '.', '-', '_', not starting with '.'), so it can never
// climb out of the root or point elsewhere.
void require_file_name(const std::string& field, const std::string& name);

// The JSON document in the file at `path`; InputError naming `field` if it cannot be read or parsed.
nlohmann::json read_json_file(const std::string& path, const std::string& field);

// SI factor of a display unit a user may write measured values and conditions in: the value in SI
// is value × factor. Known: m, mm, rad, deg, s, m/s, mm/s, rad/s, deg/s, kg, g, %, -, J/m^2, Pa;
// anything else is an InputError naming `field` and the list.
double display_unit_factor(std::string_view unit, const std::string& field);

}  // namespace demcal::core
