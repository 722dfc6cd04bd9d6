// The report as one self-contained HTML page (report.html): the sections with their comparisons,
// tables and notes, every figure inline as SVG, and links to files beside the page (a repose heap's
// side view, its VTK snapshot). No equation: presentation only.
#pragma once
#include <ostream>
#include <string>
#include <vector>

#include "demcal/core/report.hpp"
#include "demcal/io/campaign_figures.hpp"

namespace demcal::io {

struct ReportLink {
  std::string caption;
  std::string path;  // relative to the page
};

// Each figure's SVG (its PNG's stem + ".svg") is read and inlined, its ids prefixed so that the
// figures' definitions do not collide; throws std::runtime_error naming a missing or unreadable SVG.
// Tables sort by a click on a column's header (a few lines of plain script in the page).
void write_html(const core::Report& report, const std::vector<Figure>& figures, const std::vector<ReportLink>& links,
                const std::string& footer, std::ostream& out);

}  // namespace demcal::io
