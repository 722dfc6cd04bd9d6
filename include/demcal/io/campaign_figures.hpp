// The figures of a calibration campaign, drawn from its summary JSON (calib::CampaignResult::summary):
// sweep fits, screening Pareto chart, response surfaces ŷ(x_i, x_j | others at x̂) with the measured
// contour ŷ = y* and the design points, surface residuals (vs ŷ and normal probability with Blom's
// p_i = (i − 3/8)/(n + 1/4)), the joint stage's curves ŷ_k(x_i, x_j) = y*_k of every response on one
// plot, the adaptive stage's runs and interval widths, verification runs.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace demcal::io {

struct Figure {
  std::string path;     // the PNG; the SVG has the same stem
  std::string caption;
};

// Writes every figure the summary has data for into `dir` (PNG + SVG); gnuplot must be available.
std::vector<Figure> campaign_figures(const nlohmann::json& summary, const std::string& dir);
// One response surface (a calib surface summary): a contour map per factor pair (a fitted curve for
// one factor) and the two residual plots; file names start with `stem`.
std::vector<Figure> surface_figures(const nlohmann::json& surface, const std::string& stem, const std::string& title);
// Markdown list linking each figure (PNG and SVG), paths relative to `base`.
std::string figure_links(const std::vector<Figure>& figures, const std::string& base);

}  // namespace demcal::io
