#include "demcal/io/report_output.hpp"

#include <fmt/format.h>

namespace demcal::io {

namespace {
std::string cell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

void write_table(std::ostream& out, const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows) {
  out << "|";
  for (const auto& h : header) out << " " << cell(h) << " |";
  out << "\n|";
  for (std::size_t i = 0; i < header.size(); ++i) out << "---|";
  out << "\n";
  for (const auto& r : rows) {
    out << "|";
    for (const auto& c : r) out << " " << cell(c) << " |";
    out << "\n";
  }
  out << "\n";
}
}  // namespace

std::vector<std::string> comparison_header() { return {"quantity", "computed", "printed", "difference", "agreement", "note"}; }

std::vector<std::string> comparison_row(const core::Comparison& c) {
  return {c.quantity, fmt::format("{:.6g}", c.computed), c.printed.value_or("-"),
          c.agreement == core::Agreement::not_printed ? "-" : fmt::format("{:+.4g}", c.difference), core::to_string(c.agreement), c.note};
}

std::vector<std::string> difference_header() { return {"quantity", "computed", "printed", "difference"}; }

std::vector<std::string> difference_row(const core::Comparison& c) {
  return {c.quantity, fmt::format("{:.6g}", c.computed), c.printed.value_or("-"), fmt::format("{:+.4g}", c.difference)};
}

std::string agreement_headline(const core::Report& report) {
  if (report.count(core::Agreement::agrees) + report.count(core::Agreement::differs) == 0) return "";
  return fmt::format("{} values agree with the printed ones at their printed precision, {} differ.",
                     report.count(core::Agreement::agrees), report.count(core::Agreement::differs));
}

void write_markdown(const core::Report& report, std::ostream& out) {
  out << "# " << report.title << "\n\n";
  if (const std::string h = agreement_headline(report); !h.empty()) out << h << "\n\n";
  for (const auto& s : report.sections) {
    out << "## " << s.title << "\n\n";
    if (!s.comparisons.empty()) {
      std::vector<std::vector<std::string>> rows;
      for (const auto& c : s.comparisons) rows.push_back(comparison_row(c));
      write_table(out, comparison_header(), rows);
    }
    for (const auto& t : s.tables) {
      out << "**" << t.title << "**\n\n";
      write_table(out, t.header, t.rows);
    }
    for (const auto& n : s.notes) out << "- " << n << "\n";
    if (!s.notes.empty()) out << "\n";
  }
  if (agreement_headline(report).empty()) return;  // nothing was compared with a printed value
  std::vector<std::vector<std::string>> differ;
  for (const auto& c : report.differing()) differ.push_back(difference_row(c));
  out << "## Every number that disagrees with the paper\n\n";
  if (differ.empty()) out << "None.\n";
  else write_table(out, difference_header(), differ);
}

nlohmann::json to_json(const core::Report& report) {
  nlohmann::json j;
  j["title"] = report.title;
  j["agree"] = report.count(core::Agreement::agrees);
  j["differ"] = report.count(core::Agreement::differs);
  for (const auto& s : report.sections) {
    nlohmann::json js;
    js["title"] = s.title;
    js["comparisons"] = nlohmann::json::array();
    for (const auto& c : s.comparisons) {
      nlohmann::json jc{{"quantity", c.quantity}, {"computed", c.computed}, {"unit", c.unit},
                        {"agreement", core::to_string(c.agreement)}, {"note", c.note}};
      if (c.printed) jc["printed"] = *c.printed, jc["difference"] = c.difference;
      js["comparisons"].push_back(jc);
    }
    js["tables"] = nlohmann::json::array();
    for (const auto& t : s.tables)
      js["tables"].push_back({{"title", t.title}, {"header", t.header}, {"rows", t.rows}});
    js["notes"] = s.notes;
    j["sections"].push_back(js);
  }
  return j;
}

}  // namespace demcal::io
