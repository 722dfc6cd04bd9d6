// report.html: one self-contained page with every table and every figure of a campaign's report.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "demcal/calib/campaign.hpp"
#include "demcal/io/campaign_figures.hpp"
#include "demcal/io/plot.hpp"
#include "demcal/io/report_html.hpp"
#include "support.hpp"

namespace {

// The page's elements, checked for nesting: every start tag is closed in order (void elements and
// "/>" excepted), the text of <script> and <style> skipped. Returns the error, empty when well nested.
std::string nesting_error(const std::string& html, std::vector<std::string>& opened_names) {
  static const std::set<std::string> void_elements{"meta", "br", "hr", "img", "link", "input"};
  std::vector<std::string> open;
  for (std::size_t at = html.find('<'); at != std::string::npos; at = html.find('<', at + 1)) {
    if (html.compare(at, 2, "<!") == 0 || html.compare(at, 2, "<?") == 0) continue;
    const std::size_t end = html.find('>', at);
    if (end == std::string::npos) return "unterminated tag at " + std::to_string(at);
    const bool closing = html[at + 1] == '/';
    const std::size_t name_start = at + (closing ? 2 : 1);
    const std::size_t name_end = html.find_first_of(" \t\n/>", name_start);
    const std::string name = html.substr(name_start, name_end - name_start);
    if (closing) {
      if (open.empty() || open.back() != name) return "</" + name + "> closes <" + (open.empty() ? "nothing" : open.back()) + ">";
      open.pop_back();
    } else if (html[end - 1] != '/' && !void_elements.count(name)) {
      open.push_back(name);
      opened_names.push_back(name);
      if (name == "script" || name == "style") {
        at = html.find("</" + name + ">", end);
        if (at == std::string::npos) return "<" + name + "> never closed";
        --at;  // the loop's find starts at the closing tag
      }
    }
    at = std::max(at, end - 1);
  }
  return open.empty() ? "" : "<" + open.back() + "> never closed";
}

std::string page(const demcal::core::Report& r, const std::vector<demcal::io::Figure>& f, const std::vector<demcal::io::ReportLink>& l) {
  std::ostringstream out;
  demcal::io::write_html(r, f, l, "Wall time 1.0 s.", out);
  return out.str();
}

}  // namespace

TEST_CASE("report.html: every section, table, note and link, text escaped, SVG inlined with its ids made unique") {
  const auto dir = test_support::fresh_dir("report_html");
  std::filesystem::create_directories(dir);
  // Two figures as gnuplot writes them: an XML prolog, a doctype, and the same ids in each.
  const std::string svg = "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<!DOCTYPE svg PUBLIC \"-//W3C//DTD SVG 1.1//EN\" "
                          "\"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd\">\n<svg width=\"600\" height=\"400\">"
                          "<defs><path id=\"gpPt0\" d=\"M0 0\"/></defs><use xlink:href=\"#gpPt0\"/><g fill=\"url(#gpPt0)\"></g></svg>\n";
  std::vector<demcal::io::Figure> figures;
  for (const char* stem : {"sweep", "pareto"}) {
    std::ofstream(dir / (std::string(stem) + ".svg")) << svg;
    figures.push_back({(dir / (std::string(stem) + ".png")).string(), std::string("the ") + stem + " <figure>"});
  }
  demcal::core::Report r;
  r.title = "Calibration of \"seed\" & <powder>";
  demcal::core::ReportSection s{"Screening", {}, {}, {"μs is significant (p < 0.05)"}};
  s.comparisons.push_back(demcal::core::compare("SS A", 1.234, "1.23"));
  s.comparisons.push_back(demcal::core::compare("SS B", 2.0, "2.5"));
  s.tables.push_back({"Effects", {"factor", "effect (deg)"}, {{"A", "3.1"}, {"B", "-0.2"}}});
  r.sections.push_back(s);
  const std::string html = page(r, figures, {{"side view, seed 1001", "verification/repose-seed-1001/repose_side_view.png"}});
  std::vector<std::string> names;
  CHECK(nesting_error(html, names) == "");
  CHECK(std::count(names.begin(), names.end(), "table") == 3);  // the comparisons, "Effects", the differing values
  CHECK(std::count(names.begin(), names.end(), "svg") == 2);
  CHECK(std::count(names.begin(), names.end(), "figure") == 2);
  CHECK(html.find("Calibration of &quot;seed&quot; &amp; &lt;powder&gt;") != std::string::npos);
  CHECK(html.find("p &lt; 0.05") != std::string::npos);
  CHECK(html.find("the pareto &lt;figure&gt;") != std::string::npos);
  CHECK(html.find("<?xml") == std::string::npos);
  CHECK(html.find("<!DOCTYPE svg") == std::string::npos);
  CHECK(html.find("id=\"f1-gpPt0\"") != std::string::npos);
  CHECK(html.find("id=\"f2-gpPt0\"") != std::string::npos);
  CHECK(html.find("href=\"#f2-gpPt0\"") != std::string::npos);
  CHECK(html.find("url(#f1-gpPt0)") != std::string::npos);
  CHECK(html.find("id=\"gpPt0\"") == std::string::npos);
  CHECK(html.find("href=\"verification/repose-seed-1001/repose_side_view.png\"") != std::string::npos);
  CHECK(html.find("1 values agree with the printed ones at their printed precision, 1 differ.") != std::string::npos);
  // A figure whose SVG is missing is an error naming the file, not a page with a hole.
  figures.push_back({(dir / "missing.png").string(), "gone"});
  try {
    page(r, figures, {});
    FAIL("a missing SVG was not reported");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find("missing.svg") != std::string::npos);
  }
}

TEST_CASE("report.html of a whole campaign: every figure gnuplot drew and every table of the report, nested well") {
  REQUIRE_MESSAGE(demcal::io::gnuplot_available(), "gnuplot is missing: scripts/setup.sh installs gnuplot-nox");
  const auto dir = test_support::fresh_dir("report_html_campaign");
  const auto config = demcal::calib::read_campaign(std::string(DEMCAL_SOURCE_DIR) + "/data/campaigns/identity.json");
  const auto result = demcal::calib::run_campaign(config, [&](const std::vector<demcal::calib::RunRequest>& r) {
    return demcal::calib::run_plainly(r, demcal::calib::campaign_test_factory(config));
  });
  const auto figures = demcal::io::campaign_figures(result.summary, dir.string());
  REQUIRE(figures.size() >= 5);
  const std::string html = page(result.report, figures, {});
  std::vector<std::string> names;
  CHECK(nesting_error(html, names) == "");
  std::size_t tables = result.report.differing().empty() ? 0 : 1;  // the differing values' table
  for (const auto& s : result.report.sections) tables += s.tables.size() + (s.comparisons.empty() ? 0 : 1);
  MESSAGE(figures.size(), " figures, ", tables, " tables, ", html.size() / 1024, " KiB");
  CHECK(static_cast<std::size_t>(std::count(names.begin(), names.end(), "table")) == tables);
  CHECK(static_cast<std::size_t>(std::count(names.begin(), names.end(), "svg")) == figures.size());
  for (const auto& s : result.report.sections)
    for (const auto& t : s.tables) CHECK_MESSAGE(html.find("<caption>" + t.title) != std::string::npos, t.title);
  for (std::size_t k = 0; k < figures.size(); ++k)
    CHECK_MESSAGE(html.find(fmt::format("Figure {}. ", k + 1)) != std::string::npos, figures[k].caption);
  // Self-contained: nothing is fetched (the SVG namespace URIs are names, not requests).
  CHECK(html.find("src=\"http") == std::string::npos);
  CHECK(html.find("<link") == std::string::npos);
}
