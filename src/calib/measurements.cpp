#include "demcal/calib/measurements.hpp"

#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <set>

#include "demcal/core/csv.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"
#include "demcal/lab/registry.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::calib {

using core::InputError;
using nlohmann::json;

namespace {

double to_si(const MeasurementData& d, const std::string& name) { return 1 / per_si(d, name); }

// The response a record of `test` measures when it names none (the loop's rule too); "" for a test
// the registry does not know (the record is refused later, naming it).
std::string first_response(const std::string& test) {
  try {
    return lab::make_virtual_test(test)->responses().front();
  } catch (const InputError&) {
    return "";
  }
}

// The name under which a record's value has its unit: the record's response, or (when it names none)
// the test's first response, or the test itself. A value whose unit is keyed by none of them, in data
// that state units at all, is an error: reading it as SI would silently take millimetres for metres.
std::string value_unit_key(const MeasurementData& d, const MeasurementRecord& r, const std::string& field) {
  if (!r.response.empty()) return r.response;
  const std::string first = first_response(r.test);
  if (!first.empty() && d.units.count(first)) return first;
  if (d.units.count(r.test) || d.units.empty()) return r.test;
  throw InputError(field, fmt::format("the unit of its value is not stated: 'units' has none under its response '{}' or its test '{}' "
                                      "(add one, e.g. \"{}\": \"mm\", or name the response in the record)",
                                      first.empty() ? "?" : first, r.test, first.empty() ? r.test : first));
}

void finish_record(MeasurementRecord& r, const std::string& field, bool has_uncertainty) {
  if (!r.replicates.empty()) {
    double mean = 0;
    for (double y : r.replicates) mean += y / static_cast<double>(r.replicates.size());
    r.value = mean;
    if (!has_uncertainty) {
      if (r.replicates.size() < 2)
        throw InputError(field + ".replicates", "needs at least two values when no uncertainty is stated");
      double ss = 0;
      for (double y : r.replicates) ss += (y - mean) * (y - mean);
      const double n = static_cast<double>(r.replicates.size());
      r.uncertainty = std::sqrt(ss / (n - 1) / n);
    }
  }
  if (!(r.uncertainty > 0))
    throw InputError(field + ".uncertainty", "must be > 0 (a standard uncertainty, or replicates whose spread gives one)");
}

void check_consistent(const MeasurementData& d) {
  std::map<std::string, std::set<std::string>> names;
  for (std::size_t i = 0; i < d.records.size(); ++i) {
    const auto& r = d.records[i];
    std::set<std::string> mine;
    for (const auto& [k, v] : r.conditions) mine.insert(k);
    auto [it, fresh] = names.emplace(r.test, mine);
    if (!fresh && it->second != mine)
      throw InputError(fmt::format("records[{}].conditions", i),
                       fmt::format("records of test '{}' must name the same conditions", r.test));
  }
  if (d.records.empty()) throw InputError("records", "must hold at least one record");
}

}  // namespace

double per_si(const MeasurementData& data, const std::string& name) {
  const auto it = data.units.find(name);
  return it == data.units.end() ? 1.0 : 1.0 / core::display_unit_factor(it->second, "units." + name);
}

MeasurementData measurements_from_json(const json& j, const std::string& source) {
  core::check_keys(j, "", {"schema", "units", "records", "notes"});
  if (core::required_text(j, "schema", "measurements") != measurements_schema)
    throw InputError("schema", fmt::format("must be \"{}\"", measurements_schema));
  MeasurementData d;
  d.source = source;
  if (j.contains("units")) {
    if (!j["units"].is_object()) throw InputError("units", "must be an object of name: unit");
    for (const auto& [name, unit] : j["units"].items()) {
      if (!unit.is_string()) throw InputError("units." + name, "must be a unit string");
      d.units[name] = unit.get<std::string>();
      core::display_unit_factor(d.units[name], "units." + name);
    }
  }
  if (!j.contains("records") || !j["records"].is_array()) throw InputError("records", "is required (an array)");
  for (std::size_t i = 0; i < j["records"].size(); ++i) {
    const json& rj = j["records"][i];
    const std::string field = fmt::format("records[{}]", i);
    core::check_keys(rj, field, {"test", "response", "conditions", "value", "uncertainty", "replicates", "notes"});
    MeasurementRecord r;
    r.test = core::required_text(rj, "test", field);
    if (rj.contains("response")) r.response = core::required_text(rj, "response", field);
    if (rj.contains("conditions")) {
      if (!rj["conditions"].is_object()) throw InputError(field + ".conditions", "must be an object of name: number");
      for (const auto& [name, v] : rj["conditions"].items())
        r.conditions[name] = core::required_number(rj["conditions"], name, field + ".conditions") * to_si(d, name);
    }
    const std::string unit_key = value_unit_key(d, r, field);
    if (r.response.empty() && unit_key != r.test) r.response = unit_key;  // resolved: say so in the record
    const double f = to_si(d, unit_key);
    const bool has_value = rj.contains("value"), has_reps = rj.contains("replicates");
    if (has_value == has_reps) throw InputError(field, "needs exactly one of 'value' and 'replicates'");
    if (has_value) r.value = core::required_number(rj, "value", field) * f;
    if (has_reps) {
      if (!rj["replicates"].is_array()) throw InputError(field + ".replicates", "must be an array of numbers");
      for (std::size_t k = 0; k < rj["replicates"].size(); ++k) {
        if (!rj["replicates"][k].is_number()) throw InputError(fmt::format("{}.replicates[{}]", field, k), "must be a number");
        r.replicates.push_back(rj["replicates"][k].get<double>() * f);
      }
    }
    if (rj.contains("uncertainty")) r.uncertainty = core::required_number(rj, "uncertainty", field) * f;
    finish_record(r, field, rj.contains("uncertainty"));
    d.records.push_back(std::move(r));
  }
  check_consistent(d);
  return d;
}

MeasurementData read_measurements(const std::string& path) {
  const bool csv = path.size() >= 4 && path.substr(path.size() - 4) == ".csv";
  if (!csv) {
    return measurements_from_json(core::read_json_file(path, "measurements"), path);
  }
  const core::CsvTable t = core::CsvTable::read(path);
  MeasurementData d;
  d.source = path;
  // "<name>[unit]" → name, unit
  auto split = [](const std::string& col) {
    const auto b = col.find('[');
    if (b == std::string::npos || col.back() != ']') return std::pair<std::string, std::string>{col, ""};
    return std::pair<std::string, std::string>{col.substr(0, b), col.substr(b + 1, col.size() - b - 2)};
  };
  std::string value_col, value_unit;
  std::vector<std::string> replicate_cols, condition_cols;
  for (const auto& col : t.header()) {
    const auto [name, unit] = split(col);
    if (name == "test" || name == "response" || name == "uncertainty") continue;
    if (name == "value") value_col = col, value_unit = unit;
    else if (name.rfind("replicate_", 0) == 0) replicate_cols.push_back(col), value_unit = unit.empty() ? value_unit : unit;
    else condition_cols.push_back(col);
  }
  if (value_col.empty() && replicate_cols.empty())
    throw InputError(path, "needs a 'value' column or 'replicate_<k>' columns");
  for (std::size_t row = 0; row < t.rows(); ++row) {
    const std::string field = fmt::format("{} row {}", path, row + 1);
    MeasurementRecord r;
    r.test = t.cell(row, "test");
    if (t.has_column("response")) r.response = t.cell(row, "response");
    if (r.response.empty()) r.response = first_response(r.test);  // the value column's unit is that response's
    const std::string rname = r.response.empty() ? r.test : r.response;
    if (!value_unit.empty()) d.units[rname] = value_unit;
    const double f = value_unit.empty() ? 1 : core::display_unit_factor(value_unit, field + " value unit");
    for (const auto& c : condition_cols) {
      const auto [name, unit] = split(c);
      if (!unit.empty()) d.units[name] = unit;
      r.conditions[name] = t.number(row, c) * (unit.empty() ? 1 : core::display_unit_factor(unit, field + " " + c));
    }
    if (!replicate_cols.empty()) {
      for (const auto& c : replicate_cols)
        if (!t.cell(row, c).empty()) r.replicates.push_back(t.number(row, c) * f);
    } else {
      r.value = t.number(row, value_col) * f;
    }
    const bool has_u = t.has_column("uncertainty") && !t.cell(row, "uncertainty").empty();
    if (has_u) r.uncertainty = t.number(row, "uncertainty") * f;
    finish_record(r, field, has_u);
    d.records.push_back(std::move(r));
  }
  check_consistent(d);
  return d;
}

json to_json(const MeasurementData& d) {
  json j{{"schema", measurements_schema}, {"units", d.units}, {"records", json::array()}};
  for (const auto& r : d.records) {
    const std::string unit_key = value_unit_key(d, r, "records");
    const double f = per_si(d, unit_key);
    json rj{{"test", r.test}, {"conditions", json::object()}};
    if (unit_key != r.test) rj["response"] = unit_key;
    for (const auto& [k, v] : r.conditions) rj["conditions"][k] = v * per_si(d, k);
    if (r.replicates.empty()) rj["value"] = r.value * f;
    else {
      rj["replicates"] = json::array();
      for (double y : r.replicates) rj["replicates"].push_back(y * f);
    }
    rj["uncertainty"] = r.uncertainty * f;
    j["records"].push_back(rj);
  }
  return j;
}

}  // namespace demcal::calib
