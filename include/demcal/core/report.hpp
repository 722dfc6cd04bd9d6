// A comparison report: computed values beside reference (printed) values, grouped in sections.
// A value agrees with a printed one when |computed − printed| ≤ ½·10^(−d), d = printed decimals.
#pragma once
#include <optional>
#include <string>
#include <vector>

namespace demcal::core {

enum class Agreement { agrees, differs, not_printed };
const char* to_string(Agreement a);

struct Comparison {
  std::string quantity;
  double computed = 0;
  std::optional<std::string> printed;  // as printed in the reference ("0.0028", "<0.0001")
  std::string unit;
  std::string note;                    // why it differs, or what input would reproduce it
  Agreement agreement = Agreement::not_printed;
  double difference = 0;               // computed − printed (0 for bounds like "<0.0001")
};

// Compares `computed` with the printed text (a number, or "<x" / ">x" as a bound).
Comparison compare(std::string quantity, double computed, std::optional<std::string> printed,
                   std::string unit = "", std::string note = "");

struct ReportTable {  // a plain table for values that have no printed counterpart
  std::string title;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

struct ReportSection {
  std::string title;
  std::vector<Comparison> comparisons;
  std::vector<ReportTable> tables;
  std::vector<std::string> notes;
};

struct Report {
  std::string title;
  std::vector<ReportSection> sections;
  int count(Agreement a) const;
  std::vector<Comparison> differing() const;  // every comparison that differs, in section order
};

}  // namespace demcal::core
