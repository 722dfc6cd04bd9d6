#include "demcal/core/csv.hpp"

#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <sstream>

#include "demcal/core/error.hpp"
#include "demcal/core/input_file.hpp"

namespace demcal::core {

namespace {
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// Fields of one line, RFC 4180 quoting: a field in double quotes may hold commas, and "" is a quote.
std::vector<std::string> split(const std::string& line, const std::string& where) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') field += '"', ++i;
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"' && trim(field).empty()) {
      quoted = was_quoted = true;
      field.clear();
    } else if (c == ',') {
      out.push_back(was_quoted ? field : trim(field));
      field.clear();
      was_quoted = false;
    } else {
      field += c;
    }
  }
  if (quoted) throw InputError(where, "a quoted field is not closed");
  out.push_back(was_quoted ? field : trim(field));
  return out;
}
}  // namespace

bool parse_number(const std::string& text, double& value) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  const char* first = t.data();
  if (*first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), value);
  return ec == std::errc() && ptr == t.data() + t.size() && std::isfinite(value);
}

CsvTable CsvTable::parse(std::istream& in, const std::string& source) {
  CsvTable t;
  t.source_ = source;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 byte-order mark (spreadsheet export)
    const std::string trimmed = trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    auto fields = split(trimmed, fmt::format("{} line {}", source, line_no));
    if (t.header_.empty()) {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        if (fields[i].empty())
          throw InputError(source, fmt::format("header column {} has no name", i + 1));
        for (std::size_t j = 0; j < i; ++j)
          if (fields[j] == fields[i])
            throw InputError(source, fmt::format("column '{}' appears twice in the header", fields[i]));
      }
      t.header_ = std::move(fields);
      continue;
    }
    if (fields.size() != t.header_.size())
      throw InputError(fmt::format("{} line {}", source, line_no),
                       fmt::format("{} fields, the header has {}", fields.size(), t.header_.size()));
    t.cells_.push_back(std::move(fields));
  }
  if (t.header_.empty()) throw InputError(source, "no header line (the file is empty)");
  return t;
}

CsvTable CsvTable::read(const std::string& path) {
  std::ifstream in = open_input_file(path, path);
  return parse(in, path);
}

bool CsvTable::has_column(const std::string& name) const {
  for (const auto& h : header_)
    if (h == name) return true;
  return false;
}

std::size_t CsvTable::column_index(const std::string& name) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return i;
  std::string have;
  for (const auto& h : header_) have += (have.empty() ? "" : ", ") + h;
  throw InputError(source_, fmt::format("missing column '{}' (columns present: {})", name, have));
}

const std::string& CsvTable::cell(std::size_t row, const std::string& column) const {
  return cells_.at(row).at(column_index(column));
}

double CsvTable::number(std::size_t row, const std::string& column) const {
  double v = 0;
  const std::string& text = cell(row, column);
  if (!parse_number(text, v))
    throw InputError(fmt::format("{} row {} column '{}'", source_, row + 1, column),
                     fmt::format("'{}' is not a finite number", text));
  return v;
}

Eigen::VectorXd CsvTable::numeric_column(const std::string& name) const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(rows()));
  for (std::size_t r = 0; r < rows(); ++r) v[static_cast<Eigen::Index>(r)] = number(r, name);
  return v;
}

Eigen::MatrixXd CsvTable::numeric_columns(const std::vector<std::string>& names) const {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows()), static_cast<Eigen::Index>(names.size()));
  for (std::size_t c = 0; c < names.size(); ++c) m.col(static_cast<Eigen::Index>(c)) = numeric_column(names[c]);
  return m;
}

}  // namespace demcal::core
