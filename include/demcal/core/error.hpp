// Input errors that name the offending field and what it may hold, so a user can fix the input.
// No equation: every module throws InputError for bad input instead of crashing or defaulting.
#pragma once
#include <stdexcept>
#include <string>
#include <string_view>

namespace demcal::core {

class InputError : public std::runtime_error {
public:
  // field: dotted path or column name ("factors[2].high", "csv column 'B'");
  // problem: what is wrong and what is allowed.
  InputError(std::string field, const std::string& problem);
  const std::string& field() const noexcept { return field_; }
  // what() without the field, to raise the same problem under another field or in another process.
  const std::string& problem() const noexcept { return problem_; }

private:
  std::string field_;
  std::string problem_;
};

// Throws InputError unless lo <= value <= hi (and value is finite).
void require_in_range(std::string_view field, double value, double lo, double hi);
// Throws InputError unless lo <= value <= hi.
void require_in_range(std::string_view field, long long value, long long lo, long long hi);

}  // namespace demcal::core
