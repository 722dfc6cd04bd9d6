// What the scene sources (scene*.cpp) share: strict reading of one JSON value, naming the field by its JSON path.
//
// Defined in scene_fields.cpp. A local set rather than core/json_field.hpp's helpers: the scene
// format's messages (allowed keys in the order written, the type found) are part of its interface.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <fmt/format.h>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "demcal/core/error.hpp"
#include "demcal/dem/system.hpp"
#include "demcal/io/scene.hpp"

namespace demcal::io::detail {

using nlohmann::json;

inline constexpr const char* axis_names[3] = {"x", "y", "z"};

std::string join(const std::vector<std::string>& items);  // "a, b, c"
// An InputError unless j is an object whose keys are all in `allowed` (listed in the message).
void require_object(const json& j, const std::string& field, std::initializer_list<const char*> allowed);
std::string path(const std::string& field, const char* key);  // field.key, or key at the top level
const json& member(const json& j, const char* key, const std::string& field);  // required

double number(const json& v, const std::string& field);  // finite
double number(const json& j, const char* key, const std::string& field);
std::optional<double> optional_number(const json& j, const char* key, const std::string& field);
bool boolean(const json& j, const char* key, const std::string& field, bool fallback);
std::string text(const json& v, const std::string& field);
std::string text(const json& j, const char* key, const std::string& field);
std::string optional_text(const json& j, const char* key, const std::string& field, std::string fallback);
std::uint64_t unsigned_integer(const json& v, const std::string& field);

// v as an array of exactly N finite numbers; `shape` says what it holds, for the message
// ("[w, x, y, z]"); element k is named field[k].
template <std::size_t N>
std::array<double, N> numbers(const json& v, const std::string& field, const char* shape) {
  if (!v.is_array() || v.size() != N) throw core::InputError(field, fmt::format("must be {}, not {}", shape, v.dump()));
  std::array<double, N> r{};
  for (std::size_t k = 0; k < N; ++k) r[k] = number(v.at(k), fmt::format("{}[{}]", field, k));
  return r;
}
dem::Vec3 vector3(const json& v, const std::string& field);
dem::Vec3 vector3(const json& j, const char* key, const std::string& field);
dem::Vec3 optional_vector3(const json& j, const char* key, const std::string& field, const dem::Vec3& fallback);
const json& optional_array(const json& j, const char* key, const std::string& field);  // absent: []
// Index of the material v names; an unknown name lists the defined ones.
std::size_t material_index(const std::vector<dem::Material>& materials, const json& v, const std::string& field);

// The body a scene names as "particles[i]", "clumps[k]", "walls[k]" or "meshes[k]" (an InputError
// naming `field` when it is none of these or out of range). Defined in scene_validate.cpp.
dem::System::BodyRef scene_body(const SceneConfig& s, const std::string& name, const std::string& field);

}  // namespace demcal::io::detail
