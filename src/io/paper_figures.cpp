#include "demcal/io/paper_figures.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "demcal/calib/paper_data.hpp"
#include "demcal/core/csv.hpp"
#include "demcal/doe/coding.hpp"
#include "demcal/io/plot.hpp"
#include "demcal/stats/anova.hpp"
#include "demcal/stats/curve_fit.hpp"
#include "demcal/stats/response_model.hpp"

namespace demcal::io {

using core::CsvTable;

std::vector<std::string> paper_figures(const std::string& dir, const std::string& out) {
  std::vector<std::string> files;
  const auto t4 = CsvTable::read(dir + "/table4_single_factor.csv");
  const auto m = CsvTable::read(dir + "/measurements.csv");
  const auto measured = [&](const std::string& test) { return calib::paper_measurement(m, test); };
  struct Panel { const char* x; const char* y; const char* test; const char* xl; const char* yl; const char* tag; };
  for (const Panel& p : {Panel{"x1", "y1_mm", "rebound", "seed-powder restitution x1", "rebound height y1 (mm)", "a"},
                         Panel{"x2", "y2_deg", "incline", "seed-powder static friction x2", "sliding angle y2 (deg)", "b"},
                         Panel{"x3", "y3_mm", "rolling", "seed-powder rolling friction x3", "rolling distance y3 (mm)", "c"}}) {
    const Eigen::VectorXd x = t4.numeric_column(p.x), y = t4.numeric_column(p.y);
    LinePlot lp{fmt::format("Fig. 3{}: Table 4 data and fitted curves", p.tag), p.xl, p.yl, {}, {measured(p.test)},
                fmt::format("measured {}", measured(p.test))};
    lp.series.push_back({"Table 4", {x.data(), x.data() + x.size()}, {y.data(), y.data() + y.size()}, Series::Style::points});
    for (auto form : {stats::CurveForm::polynomial2, stats::CurveForm::polynomial3}) {
      const auto c = stats::fit_curve(x, y, form);
      Series s{fmt::format("{} (R^2 = {:.4f})", stats::to_string(form), c.r2), {}, {}, Series::Style::lines};
      for (int i = 0; i <= 100; ++i) {
        const double xi = c.x_min + (c.x_max - c.x_min) * i / 100.0;
        s.x.push_back(xi), s.y.push_back(c.evaluate(xi));
      }
      lp.series.push_back(s);
    }
    files.push_back(plot(lp, fmt::format("{}/fig3{}_{}", out, p.tag, p.test)));
  }

  const auto t6 = CsvTable::read(dir + "/table6_plackett_burman.csv");
  const std::vector<std::string> f6{"A", "B", "C", "D", "E", "F", "G"};
  const auto pb = stats::fit(stats::ResponseModel::of_order(f6, stats::ModelOrder::linear), t6.numeric_columns(f6),
                             t6.numeric_column("repose_angle_deg"));
  const auto lenth = stats::lenth_analysis(pb);
  std::vector<double> effects(lenth.effects.data(), lenth.effects.data() + lenth.effects.size());
  std::vector<bool> significant;
  for (double e : effects) significant.push_back(std::abs(e) > lenth.margin_of_error);
  const BarPlot bars = pareto_chart("Pareto chart of the Plackett-Burman effects (Table 6)", "the repose angle (deg)", lenth.names, effects,
                                    significant, {{"Lenth ME", lenth.margin_of_error}, {"Lenth SME", lenth.simultaneous_margin_of_error}});
  files.push_back(plot(bars, out + "/pareto_plackett_burman"));

  const doe::Coding coding = calib::table9_coding();
  const auto t9 = CsvTable::read(dir + "/table9_box_behnken.csv");
  const auto fm = stats::fit(stats::ResponseModel::of_order(coding.names(), stats::ModelOrder::quadratic),
                             t9.numeric_columns(coding.names()), t9.numeric_column("repose_angle_deg"));
  const char* labels[] = {"powder-powder static friction B", "powder-powder rolling friction C", "JKR surface energy G (J/m^2)"};
  struct Pair { int i, j; const char* tag; };
  for (const Pair& pr : {Pair{0, 1, "a"}, Pair{0, 2, "b"}, Pair{1, 2, "c"}}) {
    ContourPlot cp;
    cp.title = fmt::format("Fig. 5{}: Eq. 17 (refitted to Table 9), third factor at its centre", pr.tag);
    cp.xlabel = labels[pr.i], cp.ylabel = labels[pr.j], cp.zlabel = "repose angle (deg)";
    cp.x_min = coding.factor(pr.i).low, cp.x_max = coding.factor(pr.i).high;
    cp.y_min = coding.factor(pr.j).low, cp.y_max = coding.factor(pr.j).high;
    cp.marked_levels = {measured("repose")};
    cp.f = [&, pr](double a, double b) {
      Eigen::Vector3d x = Eigen::Vector3d::Zero();
      x[pr.i] = coding.to_coded(pr.i, a), x[pr.j] = coding.to_coded(pr.j, b);
      return fm.predict(x);
    };
    files.push_back(plot(cp, fmt::format("{}/fig5{}_{}{}", out, pr.tag, coding.factor(pr.i).name, coding.factor(pr.j).name)));
  }
  return files;
}

}  // namespace demcal::io
