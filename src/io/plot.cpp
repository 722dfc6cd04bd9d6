#include "demcal/io/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <stdexcept>

namespace demcal::io {

namespace {
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

void run_gnuplot(const std::string& script_path) {
  if (!gnuplot_available())
    throw std::runtime_error("gnuplot is not installed (Debian package gnuplot-nox; scripts/setup.sh installs it)");
  // gnuplot talks on both streams; keep them off standard output, which carries reports.
  const std::string cmd = "gnuplot " + quoted(script_path) + " 1>&2";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("gnuplot failed on " + script_path);
}

// The same drawing, rendered once per terminal.
std::string render(const std::string& stem, const std::string& body, int width = 900, int height = 600) {
  std::filesystem::create_directories(std::filesystem::path(stem).parent_path().empty()
                                          ? std::filesystem::path(".")
                                          : std::filesystem::path(stem).parent_path());
  const std::string gp = stem + ".gp";
  std::ofstream s(gp);
  if (!s) throw std::runtime_error("cannot write " + gp);
  // noenhanced: names such as rebound_height are labels, not subscript markup.
  s << fmt::format("set terminal pngcairo size {},{} font 'sans,11' noenhanced\nset output {}\n", width, height, quoted(stem + ".png"));
  s << body;
  s << fmt::format("set terminal svg size {},{} font 'sans,11' noenhanced\nset output {}\nreplot\n", width, height, quoted(stem + ".svg"));
  s.close();
  run_gnuplot(gp);
  return stem + ".png";
}
}  // namespace

bool gnuplot_available() { return std::system("command -v gnuplot > /dev/null 2>&1") == 0; }

std::string plot(const LinePlot& p, const std::string& stem) {
  const std::string dat = stem + ".dat";
  {
    std::filesystem::create_directories(std::filesystem::path(dat).parent_path());
    std::ofstream d(dat);
    for (const auto& s : p.series) {
      d << "# " << s.title << "\n";
      const bool bars = !s.y_low.empty();
      if (bars && (s.y_low.size() != s.y.size() || s.y_high.size() != s.y.size()))
        throw std::logic_error("plot: series '" + s.title + "' has error bars not matching its points");
      for (std::size_t i = 0; i < s.x.size(); ++i)
        d << fmt::format("{:.10g} {:.10g}", s.x[i], s.y[i]) << (bars ? fmt::format(" {:.10g} {:.10g}", s.y_low[i], s.y_high[i]) : "") << "\n";
      d << "\n\n";
    }
  }
  // The offsets keep the outermost points off the frame; the key goes below the plot, where it hides no point.
  std::string body = fmt::format("set title {}\nset xlabel {}\nset ylabel {}\nset grid\nset key below box\nset bmargin 7\n"
                                 "set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08\n",
                                 quoted(p.title), quoted(p.xlabel), quoted(p.ylabel));
  if (p.integer_x) body += "set xtics 1\nset mxtics 1\nset format x '%.0f'\n";
  std::string cmd = "plot ";
  for (std::size_t i = 0; i < p.series.size(); ++i) {
    const auto& s = p.series[i];
    const char* how = !s.y_low.empty()                        ? "using 1:2:3:4 with yerrorbars pt 7 ps 1.3 lw 1.5"
                      : s.style == Series::Style::points       ? "with points pt 7 ps 1.3"
                      : s.style == Series::Style::small_points ? "with points pt 6 ps 0.8 lc rgb '#888888'"
                                                               : "with lines lw 2";
    cmd += fmt::format("{}{} index {} {} {} title {}", i ? ", " : "", quoted(dat), i, how, s.look, quoted(s.title));
  }
  for (const auto& [x, label] : p.vertical_lines)
    body += fmt::format("set arrow from {0:.10g}, graph 0 to {0:.10g}, graph 1 nohead dt 3 lw 1.5 lc rgb '#2ca02c'\n"
                        "set label {1} at {0:.10g}, graph 0.04 left offset 0.5,0 tc rgb '#2ca02c' front\n", x, quoted(label));
  for (double h : p.horizontal_lines)
    cmd += fmt::format(", {:.10g} with lines dt 2 lw 1.5 lc rgb 'black' title {}", h, quoted(p.horizontal_label));
  return render(stem, body + cmd + "\n");
}

std::string plot(const BarPlot& p, const std::string& stem) {
  const std::string dat = stem + ".dat";
  {
    std::filesystem::create_directories(std::filesystem::path(dat).parent_path());
    std::ofstream d(dat);
    for (std::size_t i = 0; i < p.labels.size(); ++i) d << fmt::format("{} {:.10g} {}\n", i, p.values[i], quoted(p.labels[i]));
  }
  std::string body = fmt::format(
      "set title {}\nset xlabel {}\nset grid x\nset style fill solid 0.6\nunset key\n"
      "set yrange [-0.7:{}]\nset ytics nomirror\n",
      quoted(p.title), quoted(p.xlabel), p.labels.size() - 0.3);
  double xmax = 0;
  for (double v : p.values) xmax = std::max(xmax, std::abs(v));
  // Limit labels stacked up from the bottom, where the smallest bars leave room, in front on a white box.
  body += "set style textbox opaque noborder\n";
  for (std::size_t k = 0; k < p.reference_lines.size(); ++k) {
    const auto& [label, v] = p.reference_lines[k];
    xmax = std::max(xmax, v);
    body += fmt::format("set arrow from {0},-0.7 to {0},{1} nohead dt 2 lw 1.5 front\nset label {2} at {0},-0.7 left offset 0.3,{3} front boxed\n",
                        v, p.labels.size() - 0.5, quoted(label), 0.6 + 1.2 * static_cast<double>(k));
  }
  body += fmt::format("set xrange [0:{}]\n", 1.15 * xmax);
  body += fmt::format("plot {} using (abs($2)/2):1:(abs($2)/2):(0.35):ytic(3) with boxxyerror\n", quoted(dat));
  return render(stem, body);
}

BarPlot pareto_chart(const std::string& title, const std::string& quantity, const std::vector<std::string>& factors,
                     const std::vector<double>& effects, const std::vector<bool>& significant,
                     const std::vector<std::pair<std::string, double>>& limits) {
  std::vector<std::size_t> order(factors.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return std::abs(effects[a]) < std::abs(effects[b]); });
  BarPlot bars{title, "|effect| on " + quantity, {}, {}, limits};
  for (std::size_t i : order) {
    bars.labels.push_back(fmt::format("{} ({}){}", factors[i], effects[i] < 0 ? "-" : "+", significant.at(i) ? " *" : ""));
    bars.values.push_back(effects[i]);
  }
  return bars;
}

namespace {
// z = f(x, y) on a grid, in gnuplot's blank-line-separated rows (what splot and contours read).
void write_grid(const std::string& path, const std::function<double(double, double)>& f, double x_min, double x_max, double y_min,
                double y_max, int grid) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream d(path);
  for (int i = 0; i < grid; ++i) {
    const double x = x_min + (x_max - x_min) * i / (grid - 1);
    for (int j = 0; j < grid; ++j) {
      const double y = y_min + (y_max - y_min) * j / (grid - 1);
      d << fmt::format("{:.10g} {:.10g} {:.10g}\n", x, y, f(x, y));
    }
    d << "\n";
  }
}

// Script lines that trace the given contour levels of `dat` into the table file `table`.
std::string discrete_contours(const std::string& dat, const std::string& table, const std::vector<double>& levels) {
  std::string list;
  for (double l : levels) list += fmt::format("{}{:.10g}", list.empty() ? "" : ",", l);
  return fmt::format("set cntrparam levels discrete {}\nset table {}\nsplot {} with lines\nunset table\n", list, quoted(table), quoted(dat));
}

// A scatter layer in a file of its own, so that the SVG pass (replot) reads it again.
std::string point_layer(const std::vector<std::pair<double, double>>& xy, const std::string& path, const std::string& style,
                        const std::string& title) {
  if (xy.empty()) return "";
  std::ofstream d(path);
  for (const auto& [x, y] : xy) d << fmt::format("{:.10g} {:.10g}\n", x, y);
  return fmt::format(", {} with points {} title {}", quoted(path), style, quoted(title));
}

const char* mark_style = "pt 2 ps 2.5 lw 3 lc rgb 'red'";
}  // namespace

std::string plot(const ContourPlot& p, const std::string& stem) {
  const std::string dat = stem + ".dat";
  write_grid(dat, p.f, p.x_min, p.x_max, p.y_min, p.y_max, p.grid);
  std::string body = fmt::format(
      "set title {}\nset xlabel {}\nset ylabel {}\nset cblabel {}\nset view map\nset contour base\nset cntrparam levels 10\n"
      "set cntrlabel format '%.1f' font ',8'\nunset surface\nset table {}\nsplot {} with lines\nunset table\n",
      quoted(p.title), quoted(p.xlabel), quoted(p.ylabel), quoted(p.zlabel), quoted(stem + ".contours"), quoted(dat));
  std::string marked;
  if (!p.marked_levels.empty()) {
    body += discrete_contours(dat, stem + ".marked", p.marked_levels);
    marked = fmt::format(", {} with lines lw 3 lc rgb 'black' title {}", quoted(stem + ".marked"),
                         quoted(fmt::format("{:.4g}", p.marked_levels.front())));
  }
  marked += point_layer(p.points, stem + ".points", "pt 7 ps 1.1 lc rgb 'black'", p.points_title);
  marked += point_layer(p.marks, stem + ".marks", mark_style, p.marks_title);
  body += fmt::format(
      "unset contour\nset surface\nset xrange [{}:{}]\nset yrange [{}:{}]\nset palette rgb 33,13,10\nset key outside bottom\n"
      "plot {} using 1:2:3 with image notitle, {} with lines lc rgb 'white' notitle{}\n",
      p.x_min, p.x_max, p.y_min, p.y_max, quoted(dat), quoted(stem + ".contours"), marked);
  return render(stem, body, 800, 650);
}

std::string plot(const LevelCurvesPlot& p, const std::string& stem) {
  std::string body = fmt::format("set title {}\nset xlabel {}\nset ylabel {}\nset view map\nset contour base\nunset surface\n",
                                 quoted(p.title), quoted(p.xlabel), quoted(p.ylabel));
  std::string layers;
  for (std::size_t k = 0; k < p.curves.size(); ++k) {
    const std::string dat = fmt::format("{}.{}.dat", stem, k), table = fmt::format("{}.{}.level", stem, k);
    write_grid(dat, p.curves[k].f, p.x_min, p.x_max, p.y_min, p.y_max, p.grid);
    body += discrete_contours(dat, table, {p.curves[k].level});
    layers += fmt::format("{}{} with lines lw 3 lc {} title {}", k ? ", " : "", quoted(table), k + 1, quoted(p.curves[k].title));
  }
  layers += point_layer(p.marks, stem + ".marks", mark_style, p.marks_title);
  body += fmt::format("unset contour\nset surface\nset xrange [{}:{}]\nset yrange [{}:{}]\nset grid\nset key outside bottom\nplot {}\n",
                      p.x_min, p.x_max, p.y_min, p.y_max, layers);
  return render(stem, body, 800, 650);
}

}  // namespace demcal::io
