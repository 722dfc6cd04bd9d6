// Renders a comparison report as Markdown for people or as JSON for machines.
// No equation: presentation only; agreement is decided in core::compare.
#pragma once
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "demcal/core/report.hpp"

namespace demcal::io {

void write_markdown(const core::Report& report, std::ostream& out);
// The cells both renderings (Markdown, HTML) show for a comparison, and for one that differs.
std::vector<std::string> comparison_header();
std::vector<std::string> comparison_row(const core::Comparison& c);
std::vector<std::string> difference_header();
std::vector<std::string> difference_row(const core::Comparison& c);
// "n values agree ..., m differ."; empty when nothing is compared with a printed value.
std::string agreement_headline(const core::Report& report);
nlohmann::json to_json(const core::Report& report);

}  // namespace demcal::io
