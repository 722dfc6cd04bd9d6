#include "demcal/core/error.hpp"

#include <cmath>
#include <fmt/format.h>

namespace demcal::core {

InputError::InputError(std::string field, const std::string& problem)
    : std::runtime_error(fmt::format("{}: {}", field, problem)), field_(std::move(field)), problem_(problem) {}

void require_in_range(std::string_view field, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi)
    throw InputError(std::string(field),
                     fmt::format("value {} is outside the allowed range [{}, {}]", value, lo, hi));
}

void require_in_range(std::string_view field, long long value, long long lo, long long hi) {
  if (value < lo || value > hi)
    throw InputError(std::string(field),
                     fmt::format("value {} is outside the allowed range [{}, {}]", value, lo, hi));
}

}  // namespace demcal::core
