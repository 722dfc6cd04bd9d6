// Files every report-writing command produces: plain text files and the report's tables as CSV.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "demcal/core/report.hpp"

namespace demcal::cli {

// Writes `text` to `path`; InputError("--out", ...) if it cannot.
void write_text(const std::filesystem::path& path, const std::string& text);
// Every report table as CSV too (tables/<section>-<k>.csv), for spreadsheets and scripts.
std::vector<std::string> write_tables(const core::Report& report, const std::filesystem::path& dir);

}  // namespace demcal::cli
