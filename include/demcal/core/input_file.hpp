// Opening a file the user named: an InputError naming the field and the path when it is a
// directory, missing or unreadable, instead of a stream that fails later with a library message.
#pragma once
#include <fstream>
#include <string>

namespace demcal::core {

std::ifstream open_input_file(const std::string& path, const std::string& field, std::ios::openmode mode = std::ios::in);

}  // namespace demcal::core
