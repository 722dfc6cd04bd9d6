#include "demcal/core/report.hpp"

#include <cmath>

#include "demcal/core/csv.hpp"

namespace demcal::core {

const char* to_string(Agreement a) {
  switch (a) {
    case Agreement::agrees: return "agrees";
    case Agreement::differs: return "DIFFERS";
    case Agreement::not_printed: return "not printed";
  }
  return "?";
}

Comparison compare(std::string quantity, double computed, std::optional<std::string> printed,
                   std::string unit, std::string note) {
  Comparison c{std::move(quantity), computed, printed, std::move(unit), std::move(note),
               Agreement::not_printed, 0};
  if (!printed) return c;
  std::string text = *printed;
  char bound = 0;
  if (!text.empty() && (text[0] == '<' || text[0] == '>')) bound = text[0], text = text.substr(1);
  double value = 0;
  if (!parse_number(text, value)) return c;
  const auto dot = text.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(text.size() - dot - 1);
  if (bound) {
    c.agreement = (bound == '<' ? computed < value : computed > value) ? Agreement::agrees
                                                                         : Agreement::differs;
    c.difference = c.agreement == Agreement::agrees ? 0 : computed - value;
  } else {
    c.difference = computed - value;
    c.agreement = std::abs(c.difference) <= 0.5 * std::pow(10.0, -decimals) * (1 + 1e-9)
                      ? Agreement::agrees
                      : Agreement::differs;
  }
  return c;
}

int Report::count(Agreement a) const {
  int n = 0;
  for (const auto& s : sections)
    for (const auto& c : s.comparisons) n += c.agreement == a;
  return n;
}

std::vector<Comparison> Report::differing() const {
  std::vector<Comparison> out;
  for (const auto& s : sections)
    for (const auto& c : s.comparisons)
      if (c.agreement == Agreement::differs) out.push_back(c);
  return out;
}

}  // namespace demcal::core
