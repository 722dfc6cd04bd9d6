#include "output.hpp"

#include <cctype>
#include <fmt/format.h>
#include <fstream>
#include <regex>

#include "demcal/core/error.hpp"

namespace demcal::cli {

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw core::InputError("--out", "cannot write " + path.string());
  out << text;
}

std::vector<std::string> write_tables(const core::Report& report, const std::filesystem::path& dir) {
  std::vector<std::string> written;
  std::filesystem::create_directories(dir / "tables");
  auto slug = [](const std::string& t) {
    std::string s;
    for (char c : t) s += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '-';
    while (s.find("--") != std::string::npos) s.erase(s.find("--"), 1);
    while (!s.empty() && s.back() == '-') s.pop_back();
    return s;
  };
  auto cell = [](const std::string& v) {
    return v.find_first_of(",\"") == std::string::npos ? v : "\"" + std::regex_replace(v, std::regex("\""), "\"\"") + "\"";
  };
  for (const auto& sec : report.sections)
    for (std::size_t k = 0; k < sec.tables.size(); ++k) {
      const auto path = dir / "tables" / fmt::format("{}-{}.csv", slug(sec.title), k + 1);
      std::ofstream out(path);
      if (!out) throw core::InputError("--out", "cannot write " + path.string());
      out << "# " << sec.tables[k].title << "\n";
      for (std::size_t c = 0; c < sec.tables[k].header.size(); ++c) out << (c ? "," : "") << cell(sec.tables[k].header[c]);
      out << "\n";
      for (const auto& row : sec.tables[k].rows) {
        for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << cell(row[c]);
        out << "\n";
      }
      written.push_back(path.string());
    }
  return written;
}

}  // namespace demcal::cli
