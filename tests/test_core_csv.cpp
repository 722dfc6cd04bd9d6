#include <doctest/doctest.h>

#include <sstream>

#include "demcal/core/csv.hpp"
#include "demcal/core/error.hpp"

using demcal::core::CsvTable;
using demcal::core::InputError;

namespace {
CsvTable parse(const std::string& text) {
  std::istringstream in(text);
  return CsvTable::parse(in, "data.csv");
}
}  // namespace

TEST_CASE("CSV: comments, numbers, and errors that name the cell") {
  const auto t = parse("# a comment\nB,C,y\n1,-1,30.5\n0,+0.5,1e1\n");
  CHECK(t.rows() == 2);
  CHECK(t.numeric_column("y")[1] == doctest::Approx(10));
  CHECK_THROWS_WITH_AS(t.numeric_column("G"), doctest::Contains("missing column 'G'"), InputError);
  const auto bad = parse("B,y\n1,2\n1,abc\n");
  CHECK_THROWS_WITH_AS(bad.numeric_column("y"), doctest::Contains("row 2 column 'y'"), InputError);
  CHECK_THROWS_WITH_AS(parse("B,y\n1,2,3\n"), doctest::Contains("line 2"), InputError);
  CHECK_THROWS_WITH_AS(parse(""), doctest::Contains("no header"), InputError);
  CHECK_THROWS_WITH_AS(parse("B,B\n1,2\n"), doctest::Contains("twice"), InputError);
  CHECK_THROWS_AS(CsvTable::read("/nonexistent/file.csv"), InputError);
  const auto nan = parse("y\nnan\n");
  CHECK_THROWS_AS(nan.numeric_column("y"), InputError);
}

TEST_CASE("CSV: a spreadsheet's byte-order mark and quoted fields are read as the names and values they hold") {
  const auto t = parse("\xEF\xBB\xBF" "B,\"C, mm\",\"say \"\"hi\"\"\"\n1,\"2.5\",x\n");
  CHECK(t.header() == std::vector<std::string>{"B", "C, mm", "say \"hi\""});
  CHECK(t.has_column("B"));
  CHECK(t.number(0, "C, mm") == 2.5);
  CHECK(t.cell(0, "say \"hi\"") == "x");
  CHECK_THROWS_WITH_AS(parse("A,\"B\n1,2\n"), doctest::Contains("data.csv line 1: a quoted field is not closed"), InputError);
}
