#include "demcal/io/campaign_figures.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>

#include "demcal/io/plot.hpp"
#include "demcal/stats/distributions.hpp"
#include "demcal/stats/response_model.hpp"

namespace demcal::io {

using nlohmann::json;

namespace {

std::vector<double> vec(const json& j) { return j.get<std::vector<double>>(); }

// A single-factor sweep: every run, the replicates' means with their 95 % intervals, the fitted curve
// with its 95 % confidence band, the measured value with its spread and the inverted value.
Figure sweep_figure(const json& st, const std::string& dir) {
  LinePlot p;
  p.title = fmt::format("{}: {} against {}", st["test"].get<std::string>(), st["response"].get<std::string>(), st["parameter"].get<std::string>());
  p.xlabel = st["parameter"];
  p.ylabel = fmt::format("{} ({})", st["response"].get<std::string>(), st["unit"].get<std::string>());
  const int replicates = st.value("replicates", 1);
  Series runs{"runs", {}, {}, Series::Style::small_points};
  Series means{replicates > 1 ? fmt::format("mean of {} runs, 95 % interval", replicates) : "run", {}, {}, Series::Style::points};
  for (const auto& r : st["runs"]) {
    means.x.push_back(r["x"]), means.y.push_back(r["y"]);
    for (double v : r.value("replicates", std::vector<double>{})) runs.x.push_back(r["x"]), runs.y.push_back(v);
    if (r.contains("ci95")) means.y_low.push_back(r["ci95"][0]), means.y_high.push_back(r["ci95"][1]);
  }
  if (means.y_low.size() != means.y.size()) means.y_low.clear(), means.y_high.clear();
  if (replicates > 1) p.series.push_back(runs);
  p.series.push_back(means);
  if (st.contains("curve")) {
    const json& c = st["curve"];
    p.series.push_back(Series{"fit: " + st["fit"].get<std::string>(), vec(c["x"]), vec(c["y"]), Series::Style::lines, "lc rgb '#1f77b4'"});
    if (c["low"].size() == c["x"].size() && !c["x"].empty()) {
      const std::string band = "lc rgb '#1f77b4' dt 2";
      p.series.push_back(Series{"fit: 95 % confidence band", vec(c["x"]), vec(c["low"]), Series::Style::lines, band});
      p.series.push_back(Series{"", vec(c["x"]), vec(c["high"]), Series::Style::lines, band});
    }
  }
  const double measured = st["measured"], spread = st.value("measured_spread", 0.0);
  const double x0 = means.x.front(), x1 = means.x.back();
  if (spread > 0) {
    const std::string look = "lc rgb '#d62728' dt 4";
    p.series.push_back(Series{"measured ± spread", {x0, x1}, {measured - spread, measured - spread}, Series::Style::lines, look});
    p.series.push_back(Series{"", {x0, x1}, {measured + spread, measured + spread}, Series::Style::lines, look});
  }
  p.horizontal_lines = {measured};
  p.horizontal_label = fmt::format("measured {:.4g}", measured);
  if (st.value("reached", false)) {
    const json& iv = st["interval"];
    p.vertical_lines.push_back({st["calibrated"].get<double>(),
                                iv.is_array() ? fmt::format("calibrated {:.4g} [{:.4g}, {:.4g}]", st["calibrated"].get<double>(), iv[0].get<double>(), iv[1].get<double>())
                                              : fmt::format("calibrated {:.4g}", st["calibrated"].get<double>())});
  }
  return {plot(p, dir + "/sweep_" + st["test"].get<std::string>()),
          "Sweep of " + st["parameter"].get<std::string>() + ": runs, fit with its 95 % band, measured value and calibrated value"};
}

// The verification runs by run number, their mean with its 95 % interval, and the measurement with its spread.
Figure verification_figure(const json& v, const std::string& dir) {
  const std::string quantity = fmt::format("{} ({})", v["response"].get<std::string>(), v["unit"].get<std::string>());
  LinePlot p{"Verification runs at the calibrated point", "verification run", quantity, {}, {v["measured"]}, "measured"};
  p.integer_x = true;
  const std::vector<double> y = v["y"];
  Series runs{"runs (new seeds)", {}, {}, Series::Style::points};
  for (std::size_t k = 0; k < y.size(); ++k) runs.x.push_back(static_cast<double>(k + 1)), runs.y.push_back(y[k]);
  const double x0 = 0.6, x1 = static_cast<double>(y.size()) + 0.4;
  auto level = [&](const std::string& title, double value, const std::string& look) {
    return Series{title, {x0, x1}, {value, value}, Series::Style::lines, look};
  };
  const std::string mean_look = "lc rgb '#1f77b4'", interval_look = "lc rgb '#1f77b4' dt 3", spread_look = "lc rgb '#d62728' dt 4";
  p.series = {runs, level(fmt::format("mean {:.4g}", v["mean"].get<double>()), v["mean"], mean_look)};
  const std::vector<double> ci = v["ci95"];
  p.series.push_back(level("mean: 95 % interval", ci[0], interval_look));
  p.series.push_back(level("", ci[1], interval_look));  // an empty title keeps the pair to one key entry
  const double spread = v["measured_spread"];
  if (spread > 0) {
    p.series.push_back(level("measured ± spread", v["measured"].get<double>() - spread, spread_look));
    p.series.push_back(level("", v["measured"].get<double>() + spread, spread_look));
  }
  return {plot(p, dir + "/verification"), "Verification runs, their mean with its 95 % interval, against the measured value and its spread"};
}

// The adaptive stage: every run's response in run order (the initial design, then the rounds) against the
// measured value, and the widest interval per round against the stopping width.
std::vector<Figure> adaptive_figures(const json& a, const std::string& dir) {
  const std::string quantity = fmt::format("{} ({})", a["response"].get<std::string>(), a["unit"].get<std::string>());
  LinePlot runs{"Adaptive stage: the runs in order", "run", quantity, {}, {a["measured"]}, "measured"};
  runs.integer_x = true;
  const std::size_t initial = a["initial_runs"];
  Series first{"initial design (Latin hypercube and centre runs)", {}, {}, Series::Style::points};
  Series later{"adaptive runs", {}, {}, Series::Style::points};
  for (std::size_t k = 0; k < a["runs"].size(); ++k) {
    Series& s = k < initial ? first : later;
    s.x.push_back(static_cast<double>(k + 1)), s.y.push_back(a["runs"][k]["y"]);
  }
  runs.series = {first};
  if (!later.x.empty()) runs.series.push_back(later);
  LinePlot width{"Adaptive stage: the widest interval across the contour", "runs so far", "widest 95 % interval (fraction of the range)", {},
                 {a["width"]}, "stopping width"};
  width.integer_x = true;
  Series w{"widest interval at the round's calibrated point", {}, {}, Series::Style::points};
  for (const auto& r : a["rounds"])
    if (!r["widest"].is_null()) w.x.push_back(r["runs"]), w.y.push_back(r["widest"]);
  width.series = {w};
  std::vector<Figure> out{{plot(runs, dir + "/adaptive_runs"), "Adaptive stage: each run's response in run order, against the measured value"}};
  if (!w.x.empty())
    out.push_back({plot(width, dir + "/adaptive_width"), "Adaptive stage: the widest interval across the contour per round, against the stopping width"});
  return out;
}

}  // namespace

namespace {

// A calib surface summary, read back: the quadratic in coded units over its box.
struct Surface {
  std::vector<std::string> names;
  std::vector<double> low, high, at, at_nat;  // box; calibrated point coded and natural
  stats::ResponseModel model;
  Eigen::VectorXd b;

  explicit Surface(const json& s)
      : names(s["factors"].get<std::vector<std::string>>()), low(vec(s["low"])), high(vec(s["high"])), at(vec(s["calibrated_coded"])),
        at_nat(vec(s["calibrated"])), model(stats::ResponseModel::of_order(names, stats::ModelOrder::quadratic)) {
    std::vector<double> coef = vec(s["coefficients"]);
    for (double& c : coef) c = std::isnan(c) ? 0.0 : c;  // aliased terms add nothing
    b = Eigen::Map<const Eigen::VectorXd>(coef.data(), static_cast<Eigen::Index>(coef.size()));
  }
  double predict(const Eigen::VectorXd& x) const { return model.model_row(x).dot(b); }
  double coded(std::size_t f, double v) const { return (2 * v - low[f] - high[f]) / (high[f] - low[f]); }
  double natural(std::size_t f, double c) const { return 0.5 * (low[f] + high[f]) + 0.5 * c * (high[f] - low[f]); }
  // ŷ with factors i and j at natural values, the others at the calibrated point.
  double on_pair(std::size_t i, std::size_t j, double xi, double xj) const {
    Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(at.data(), static_cast<Eigen::Index>(at.size()));
    x[static_cast<Eigen::Index>(i)] = coded(i, xi), x[static_cast<Eigen::Index>(j)] = coded(j, xj);
    return predict(x);
  }
  std::string others(std::size_t i, std::size_t j) const {
    std::string o;
    for (std::size_t f = 0; f < names.size(); ++f)
      if (f != i && f != j) o += fmt::format("{}{} = {:.4g}", o.empty() ? "" : ", ", names[f], at_nat[f]);
    return o;
  }
};

}  // namespace

std::vector<Figure> surface_figures(const json& s, const std::string& stem, const std::string& title) {
  const Surface sf(s);
  const std::vector<std::string>& names = sf.names;
  const std::size_t k = names.size();
  const std::vector<std::vector<double>> design = s["design_coded"];
  const std::string zlabel = fmt::format("{} ({})", s["response"].get<std::string>(), s["unit"].get<std::string>());
  const double measured = s["measured"];
  std::vector<Figure> out;
  if (k == 1) {
    LinePlot p{title + ": fitted quadratic and its runs", names[0], zlabel, {}, {measured}, "measured"};
    Series runs{"design runs", {}, {}, Series::Style::points}, fit{"quadratic fit", {}, {}, Series::Style::lines};
    const std::vector<double> y = vec(s["y"]);
    for (std::size_t r = 0; r < design.size(); ++r) runs.x.push_back(sf.natural(0, design[r][0])), runs.y.push_back(y[r]);
    for (int i = 0; i <= 60; ++i) {
      const double c = -1 + 2.0 * i / 60;
      fit.x.push_back(sf.natural(0, c));
      fit.y.push_back(sf.predict(Eigen::VectorXd::Constant(1, c)));
    }
    p.series = {runs, fit};
    out.push_back({plot(p, stem + "_curve"), title + ": fitted curve with the design runs"});
  }
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t j = i + 1; j < k; ++j) {
      ContourPlot cp;
      const std::string others = sf.others(i, j);
      cp.title = title + (others.empty() ? "" : ", other factors at the calibrated point");  // their values go in the caption: a long title is cut
      cp.xlabel = names[i], cp.ylabel = names[j], cp.zlabel = zlabel;
      cp.x_min = sf.low[i], cp.x_max = sf.high[i], cp.y_min = sf.low[j], cp.y_max = sf.high[j];
      cp.marked_levels = {measured};
      cp.f = [&sf, i, j](double xi, double xj) { return sf.on_pair(i, j, xi, xj); };
      for (const auto& r : design) cp.points.push_back({sf.natural(i, r[i]), sf.natural(j, r[j])});
      cp.points_title = k > 2 ? "design points (projected)" : "design points";
      cp.marks = {{sf.at_nat[i], sf.at_nat[j]}};
      cp.marks_title = "calibrated";
      out.push_back({plot(cp, fmt::format("{}_x{}x{}", stem, i + 1, j + 1)),
                     fmt::format("{}: {} over {} and {}{}, measured contour in black", title, zlabel, names[i], names[j],
                                 others.empty() ? "" : " (" + others + ")")});
    }
  // Residuals: against the prediction (structure the quadratic misses) and on a normal-probability
  // scale (whether the run-to-run scatter is Gaussian, as the ANOVA's F tests assume).
  const std::vector<double> e = vec(s["residuals"]), yhat = vec(s["fitted"]);
  LinePlot rp{title + ": residuals against predicted", "predicted " + zlabel, "residual", {}, {0.0}, "zero"};
  rp.series.push_back({"runs", yhat, e, Series::Style::points});
  out.push_back({plot(rp, stem + "_residuals"), title + ": residuals against predicted"});
  std::vector<double> sorted = e, z;
  std::sort(sorted.begin(), sorted.end());
  const double n = static_cast<double>(sorted.size());
  for (std::size_t r = 0; r < sorted.size(); ++r) z.push_back(stats::normal_quantile((static_cast<double>(r + 1) - 0.375) / (n + 0.25)));
  LinePlot np{title + ": normal probability of the residuals", "residual", "normal quantile (Blom)", {}, {}, ""};
  np.series.push_back({"runs", sorted, z, Series::Style::points});
  out.push_back({plot(np, stem + "_normal_probability"), title + ": normal probability plot of the residuals"});
  return out;
}

std::vector<Figure> campaign_figures(const json& summary, const std::string& dir) {
  std::filesystem::create_directories(dir);
  std::vector<Figure> out;
  if (summary.contains("single_factor"))
    for (const auto& st : summary["single_factor"]) out.push_back(sweep_figure(st, dir));
  if (summary.contains("screening")) {
    const json& sc = summary["screening"];
    std::vector<std::string> factors;
    std::vector<double> effects;
    std::vector<bool> significant;
    for (const auto& e : sc["effects"]) {
      factors.push_back(e["factor"]);
      effects.push_back(e["effect"]);
      significant.push_back(e["significant"]);
    }
    std::vector<std::pair<std::string, double>> limits;
    if (sc["t_limit"].is_number()) limits.emplace_back(fmt::format("t limit (alpha {})", sc["alpha"].get<double>()), sc["t_limit"]);
    if (sc["lenth_me"].is_number()) limits.emplace_back("Lenth ME", sc["lenth_me"]);
    const BarPlot b = pareto_chart("Plackett-Burman screening: effects", fmt::format("{} ({})", sc["response"].get<std::string>(), sc["unit"].get<std::string>()),
                                   factors, effects, significant, limits);
    out.push_back({plot(b, dir + "/screening_pareto"), "Pareto chart of the screening effects, largest on top (sign in brackets, * significant)"});
  }
  if (summary.contains("surface")) {
    auto f = surface_figures(summary["surface"], dir + "/surface", summary["surface"]["test"].get<std::string>() + " surface");
    out.insert(out.end(), f.begin(), f.end());
  }
  if (summary.contains("adaptive"))
    for (auto& f : adaptive_figures(summary["adaptive"], dir)) out.push_back(f);
  if (summary.contains("joint")) {
    const json& responses = summary["joint"]["responses"];
    for (const auto& r : responses) {
      auto f = surface_figures(r, dir + "/joint_" + r["test"].get<std::string>(), "Joint: " + r["test"].get<std::string>());
      out.insert(out.end(), f.begin(), f.end());
    }
    // Where every response meets its measured value: the curves cross at a unique calibrated point,
    // or run together along a solution set.
    std::vector<Surface> surfaces;
    for (const auto& r : responses) surfaces.emplace_back(r);
    const Surface& first = surfaces.front();
    for (std::size_t i = 0; i < first.names.size(); ++i)
      for (std::size_t j = i + 1; j < first.names.size(); ++j) {
        LevelCurvesPlot lp;
        lp.title = "Joint calibration: measured-value curves of every response";
        lp.xlabel = first.names[i], lp.ylabel = first.names[j];
        lp.x_min = first.low[i], lp.x_max = first.high[i], lp.y_min = first.low[j], lp.y_max = first.high[j];
        for (std::size_t r = 0; r < surfaces.size(); ++r)
          lp.curves.push_back({fmt::format("{} = {:.4g}", responses[r]["response"].get<std::string>(), responses[r]["measured"].get<double>()),
                               [&s = surfaces[r], i, j](double xi, double xj) { return s.on_pair(i, j, xi, xj); },
                               responses[r]["measured"].get<double>()});
        lp.marks = {{first.at_nat[i], first.at_nat[j]}};
        lp.marks_title = "calibrated";
        const std::string others = first.others(i, j);
        out.push_back({plot(lp, fmt::format("{}/joint_x{}x{}", dir, i + 1, j + 1)),
                       fmt::format("Joint calibration: each response's measured-value curve over {} and {}{}", first.names[i], first.names[j],
                                   others.empty() ? "" : " (" + others + ")")});
      }
  }
  if (summary.contains("verification")) {
    out.push_back(verification_figure(summary["verification"], dir));
  }
  return out;
}

std::string figure_links(const std::vector<Figure>& figures, const std::string& base) {
  std::string md;
  for (const auto& f : figures) {
    const std::string png = std::filesystem::relative(f.path, base).generic_string();
    md += fmt::format("- [{}]({}) ([SVG]({}))\n", f.caption, png, png.substr(0, png.size() - 4) + ".svg");
  }
  return md;
}

}  // namespace demcal::io
