// report.html: the Markdown report's content as one page, figures inline.
#include "demcal/io/report_html.hpp"

#include "demcal/io/report_output.hpp"

#include <fmt/format.h>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace demcal::io {

namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void write_table(std::ostream& out, const std::string& caption, const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows) {
  out << "<table>\n<caption>" << escape(caption) << "</caption>\n<thead><tr>";
  for (const auto& h : header) out << "<th>" << escape(h) << "</th>";
  out << "</tr></thead>\n<tbody>\n";
  for (const auto& r : rows) {
    out << "<tr>";
    for (const auto& c : r) out << "<td>" << escape(c) << "</td>";
    out << "</tr>\n";
  }
  out << "</tbody>\n</table>\n";
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
}

// The <svg> element of a figure's SVG file (without the XML prolog and doctype), its ids and their
// references prefixed with `prefix`.
std::string inline_svg(const Figure& f, const std::string& prefix) {
  const std::string path = f.path.substr(0, f.path.size() - 4) + ".svg";
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  if (!(in && text << in.rdbuf())) throw std::runtime_error(fmt::format("report.html: cannot read the figure's SVG {}", path));
  std::string svg = text.str();
  const std::size_t start = svg.find("<svg");
  if (start == std::string::npos) throw std::runtime_error(fmt::format("report.html: {} holds no <svg> element", path));
  svg.erase(0, start);
  replace_all(svg, "id=\"", "id=\"" + prefix);
  replace_all(svg, "href=\"#", "href=\"#" + prefix);
  replace_all(svg, "url(#", "url(#" + prefix);
  return svg;
}

constexpr const char* style = R"(body { font-family: sans-serif; max-width: 72rem; margin: 2rem auto; padding: 0 1rem; line-height: 1.4; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.9rem; }
caption { font-weight: bold; text-align: left; padding: 0.3rem 0; }
th, td { border: 1px solid #bbb; padding: 0.2rem 0.5rem; text-align: left; }
th { background: #eee; cursor: pointer; }
section { overflow-x: auto; }
figure { margin: 1.5rem 0; }
figure svg { max-width: 100%; height: auto; }
figcaption { font-style: italic; }
.differs { color: #b00; font-weight: bold; }
)";

// A click on a header sorts its table by that column, numbers as numbers; a second click reverses.
constexpr const char* sort_script = R"(document.querySelectorAll('th').forEach(th => th.addEventListener('click', () => {
  const body = th.closest('table').tBodies[0], k = th.cellIndex, dir = th.dataset.dir === 'up' ? -1 : 1;
  th.dataset.dir = dir > 0 ? 'up' : 'down';
  const key = r => { const t = r.cells[k] ? r.cells[k].textContent.trim() : ''; const v = Number(t); return t !== '' && !isNaN(v) ? v : t; };
  [...body.rows].sort((a, b) => { const x = key(a), y = key(b);
    return dir * (typeof x === 'number' && typeof y === 'number' ? x - y : String(x).localeCompare(String(y))); })
    .forEach(r => body.appendChild(r));
})));
)";

}  // namespace

void write_html(const core::Report& report, const std::vector<Figure>& figures, const std::vector<ReportLink>& links,
                const std::string& footer, std::ostream& out) {
  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" << escape(report.title) << "</title>\n<style>\n"
      << style << "</style>\n</head>\n<body>\n<h1>" << escape(report.title) << "</h1>\n";
  if (const std::string h = agreement_headline(report); !h.empty()) out << "<p>" << escape(h) << "</p>\n";
  for (const auto& s : report.sections) {
    out << "<section>\n<h2>" << escape(s.title) << "</h2>\n";
    if (!s.comparisons.empty()) {
      std::vector<std::vector<std::string>> rows;
      for (const auto& c : s.comparisons) rows.push_back(comparison_row(c));
      write_table(out, s.title + ": computed and printed values", comparison_header(), rows);
    }
    for (const auto& t : s.tables) write_table(out, t.title, t.header, t.rows);
    if (!s.notes.empty()) {
      out << "<ul>\n";
      for (const auto& n : s.notes) out << "<li>" << escape(n) << "</li>\n";
      out << "</ul>\n";
    }
    out << "</section>\n";
  }
  if (!agreement_headline(report).empty()) {
    std::vector<std::vector<std::string>> differ;
    for (const auto& c : report.differing()) differ.push_back(difference_row(c));
    out << "<section>\n<h2>Every number that disagrees with the paper</h2>\n";
    if (differ.empty()) out << "<p>None.</p>\n";
    else write_table(out, "Values that differ from the printed ones", difference_header(), differ);
    out << "</section>\n";
  }
  if (!figures.empty()) {
    out << "<section>\n<h2>Figures</h2>\n";
    for (std::size_t k = 0; k < figures.size(); ++k)
      out << "<figure id=\"figure-" << k + 1 << "\">\n" << inline_svg(figures[k], fmt::format("f{}-", k + 1)) << "\n<figcaption>Figure "
          << k + 1 << ". " << escape(figures[k].caption) << "</figcaption>\n</figure>\n";
    out << "</section>\n";
  }
  if (!links.empty()) {
    out << "<section>\n<h2>Files beside this report</h2>\n<ul>\n";
    for (const auto& l : links) out << "<li><a href=\"" << escape(l.path) << "\">" << escape(l.caption) << "</a></li>\n";
    out << "</ul>\n</section>\n";
  }
  if (!footer.empty()) out << "<footer><p>" << escape(footer) << "</p></footer>\n";
  out << "<script>\n" << sort_script << "</script>\n</body>\n</html>\n";
}

}  // namespace demcal::io
