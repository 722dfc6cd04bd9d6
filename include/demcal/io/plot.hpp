// Plots through gnuplot: each figure is written as PNG and SVG, with its data and script beside it
// so a user can restyle it. No equation: presentation only.
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace demcal::io {

struct Series {
  std::string title;
  std::vector<double> x, y;
  enum class Style { points, lines, small_points } style = Style::lines;
  std::string look;  // extra gnuplot style, e.g. "lc rgb '#1f77b4' dt 2": series drawn as one pair share it
  std::vector<double> y_low, y_high;  // non-empty (as long as y): points drawn with these error bars
};

struct LinePlot {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  std::vector<double> horizontal_lines;  // e.g. a measured target value
  std::string horizontal_label;
  std::vector<std::pair<double, std::string>> vertical_lines;  // e.g. the calibrated value, labelled at the top
  bool integer_x = false;                // x counts something (a run number): whole-number ticks only
};

struct BarPlot {  // horizontal bars sorted as given, with optional reference lines (Pareto chart)
  std::string title, xlabel;
  std::vector<std::string> labels;
  std::vector<double> values;
  std::vector<std::pair<std::string, double>> reference_lines;
};

// A Pareto chart of effects: bars of |effect| sorted by size (the largest on top), each labelled
// with its factor, its sign and "*" when significant, and the significance limits as dashed lines.
// `quantity` names the response with its unit, e.g. "repose angle (deg)".
BarPlot pareto_chart(const std::string& title, const std::string& quantity, const std::vector<std::string>& factors,
                     const std::vector<double>& effects, const std::vector<bool>& significant,
                     const std::vector<std::pair<std::string, double>>& limits);

struct ContourPlot {  // z = f(x, y) on a grid, with labelled contour lines over a colour map
  std::string title, xlabel, ylabel, zlabel;
  double x_min = -1, x_max = 1, y_min = -1, y_max = 1;
  int grid = 41;
  std::function<double(double, double)> f;
  std::vector<double> marked_levels;  // drawn as a thick contour (e.g. the measured value)
  std::vector<std::pair<double, double>> points;  // e.g. design points, drawn as dots
  std::string points_title;
  std::vector<std::pair<double, double>> marks;   // e.g. the calibrated point, drawn as a cross
  std::string marks_title;
};

struct LevelCurve {
  std::string title;
  std::function<double(double, double)> f;
  double level = 0;
};

struct LevelCurvesPlot {  // the curves f_k(x, y) = level_k of several functions on one box, with marked points
  std::string title, xlabel, ylabel;
  double x_min = -1, x_max = 1, y_min = -1, y_max = 1;
  int grid = 61;
  std::vector<LevelCurve> curves;
  std::vector<std::pair<double, double>> marks;
  std::string marks_title;
};

// True if gnuplot can be run; plotting functions throw std::runtime_error otherwise.
bool gnuplot_available();
// Each writes <stem>.png and <stem>.svg (and <stem>.dat, <stem>.gp); returns the PNG path.
std::string plot(const LinePlot& p, const std::string& stem);
std::string plot(const BarPlot& p, const std::string& stem);
std::string plot(const ContourPlot& p, const std::string& stem);
std::string plot(const LevelCurvesPlot& p, const std::string& stem);

}  // namespace demcal::io
