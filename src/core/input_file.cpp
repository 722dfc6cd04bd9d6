#include "demcal/core/input_file.hpp"

#include <filesystem>
#include <fmt/format.h>

#include "demcal/core/error.hpp"

namespace demcal::core {

std::ifstream open_input_file(const std::string& path, const std::string& field, std::ios::openmode mode) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(field, fmt::format("{} is a directory, not a file", path));
  if (!std::filesystem::exists(path, ec)) throw InputError(field, fmt::format("{} does not exist", path));
  std::ifstream in(path, mode);
  if (!in) throw InputError(field, fmt::format("cannot open {} for reading", path));
  return in;
}

}  // namespace demcal::core
