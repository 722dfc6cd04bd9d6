#include "demcal/core/parameter_set.hpp"

#include <fmt/format.h>
#include <fstream>
#include <set>

#include "demcal/core/error.hpp"
#include "demcal/core/input_file.hpp"
#include "demcal/core/quantity.hpp"

namespace demcal::core {

using nlohmann::json;

std::string Parameter::scope() const {
  const auto dot = name.rfind('.');
  return dot == std::string::npos ? "" : name.substr(0, dot);
}
std::string Parameter::quantity() const {
  const auto dot = name.rfind('.');
  return dot == std::string::npos ? name : name.substr(dot + 1);
}

const Parameter& ParameterSet::get(const std::string& name) const {
  for (const auto& p : parameters)
    if (p.name == name) return p;
  throw InputError("parameters", "no parameter named " + name);
}

Parameter make_parameter(const std::string& name, double value, const std::string& field) {
  Parameter p;
  p.name = name;
  p.value = value;
  const auto dot = name.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == name.size())
    throw InputError(field, fmt::format("'{}' must be <scope>.<quantity>, e.g. powder-powder.restitution", name));
  const QuantityKind& kind = quantity_kind(p.quantity(), field);
  require_quantity(kind, value, field);
  p.unit = kind.unit;
  return p;
}

void ParameterSet::set(Parameter p) {
  for (auto& q : parameters)
    if (q.name == p.name) {
      q = std::move(p);
      return;
    }
  parameters.push_back(std::move(p));
}

std::string content_hash(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("fnv1a64:{:016x}", h);
}

namespace {

void require_keys(const json& j, const std::string& field, const std::set<std::string>& allowed) {
  if (!j.is_object()) throw InputError(field, "must be a JSON object");
  for (const auto& [key, value] : j.items())
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(field + "." + key, "unknown key; allowed keys: " + list);
    }
}

template <class T>
T required(const json& j, const std::string& key, const std::string& field) {
  if (!j.contains(key)) throw InputError(field + "." + key, "is required");
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw InputError(field + "." + key, fmt::format("has the wrong type ({})", j.at(key).type_name()));
  }
}

template <class T>
T optional_or(const json& j, const std::string& key, const std::string& field, T fallback) {
  return j.contains(key) ? required<T>(j, key, field) : fallback;
}

}  // namespace

void to_json(json& j, const ParameterSet& s) {
  j = json{{"schema", parameter_set_schema}, {"contact_model", s.contact_model}, {"scaling_factor", s.scaling_factor}};
  j["parameters"] = json::array();
  for (const auto& p : s.parameters) {
    json jp{{"name", p.name}, {"value", p.value}, {"unit", p.unit}, {"source", p.source}, {"stage", p.stage}};
    if (p.low && p.high) jp["range"] = {*p.low, *p.high};
    if (p.uncertainty) jp["uncertainty"] = *p.uncertainty;
    if (p.interval) jp["interval"] = {{"low", p.interval->low}, {"high", p.interval->high}, {"kind", p.interval->kind}};
    j["parameters"].push_back(jp);
  }
  j["provenance"] = json{{"demcal_version", s.provenance.demcal_version},
                         {"config_hash", s.provenance.config_hash},
                         {"seeds", s.provenance.seeds},
                         {"inputs", s.provenance.inputs},
                         {"notes", s.provenance.notes}};
}

void from_json(const json& j, ParameterSet& s) {
  const std::string root = "parameter_set";
  require_keys(j, root, {"schema", "contact_model", "scaling_factor", "parameters", "provenance"});
  const auto schema = required<std::string>(j, "schema", root);
  if (schema != parameter_set_schema)
    throw InputError(root + ".schema", fmt::format("'{}' is not supported; expected '{}'", schema, parameter_set_schema));
  s.contact_model = required<std::string>(j, "contact_model", root);
  if (s.contact_model != "hertz-mindlin" && s.contact_model != "hertz-mindlin-jkr")
    throw InputError(root + ".contact_model", fmt::format("'{}' is unknown; allowed: hertz-mindlin, hertz-mindlin-jkr", s.contact_model));
  s.scaling_factor = required<double>(j, "scaling_factor", root);
  require_quantity(quantity_kind("scaling_factor", root), s.scaling_factor, root + ".scaling_factor");
  if (!j.contains("parameters") || !j.at("parameters").is_array())
    throw InputError(root + ".parameters", "is required and must be an array");
  s.parameters.clear();
  std::set<std::string> names;
  for (std::size_t i = 0; i < j.at("parameters").size(); ++i) {
    const json& jp = j.at("parameters")[i];
    const std::string f = fmt::format("parameters[{}]", i);
    require_keys(jp, f, {"name", "value", "unit", "source", "stage", "range", "uncertainty", "interval"});
    Parameter p;
    p.name = required<std::string>(jp, "name", f);
    if (p.scope().empty())
      throw InputError(f + ".name", fmt::format("'{}' must be <scope>.<quantity>, e.g. seed-powder.restitution", p.name));
    if (!names.insert(p.name).second) throw InputError(f + ".name", "duplicate parameter " + p.name);
    const QuantityKind& kind = quantity_kind(p.quantity(), f + ".name");
    p.value = required<double>(jp, "value", f);
    require_quantity(kind, p.value, f + ".value");
    p.unit = required<std::string>(jp, "unit", f);
    if (p.unit != kind.unit)
      throw InputError(f + ".unit", fmt::format("'{}' is not the SI unit of {}; expected '{}'", p.unit, kind.name, kind.unit));
    p.source = required<std::string>(jp, "source", f);
    if (p.source != "fixed" && p.source != "calibrated")
      throw InputError(f + ".source", fmt::format("'{}' is unknown; allowed: fixed, calibrated", p.source));
    p.stage = required<std::string>(jp, "stage", f);
    if (jp.contains("range")) {
      const auto r = required<std::vector<double>>(jp, "range", f);
      if (r.size() != 2 || !(r[0] <= r[1]))
        throw InputError(f + ".range", "must be [low, high] with low <= high");
      p.low = r[0], p.high = r[1];
    }
    if (jp.contains("uncertainty")) {
      p.uncertainty = required<double>(jp, "uncertainty", f);
      if (!(*p.uncertainty >= 0)) throw InputError(f + ".uncertainty", "must be >= 0");
    }
    if (jp.contains("interval")) {
      const json& ji = jp.at("interval");
      const std::string fi = f + ".interval";
      require_keys(ji, fi, {"low", "high", "kind"});
      Interval iv{required<double>(ji, "low", fi), required<double>(ji, "high", fi), required<std::string>(ji, "kind", fi)};
      if (!(iv.low <= iv.high)) throw InputError(fi + ".high", "must be >= low");
      if (iv.kind.empty()) throw InputError(fi + ".kind", "must say what the interval is, e.g. \"95% confidence\"");
      p.interval = iv;
    }
    s.parameters.push_back(std::move(p));
  }
  const std::string pf = root + ".provenance";
  const json& jv = j.contains("provenance") ? j.at("provenance") : json::object();
  require_keys(jv, pf, {"demcal_version", "config_hash", "seeds", "inputs", "notes"});
  s.provenance.demcal_version = optional_or<std::string>(jv, "demcal_version", pf, "");
  s.provenance.config_hash = optional_or<std::string>(jv, "config_hash", pf, "");
  s.provenance.seeds = optional_or<std::vector<std::uint64_t>>(jv, "seeds", pf, {});
  s.provenance.inputs = optional_or<std::vector<std::string>>(jv, "inputs", pf, {});
  s.provenance.notes = optional_or<std::string>(jv, "notes", pf, "");
}

ParameterSet parameter_set_from_json(const json& j) {
  ParameterSet s;
  from_json(j, s);
  return s;
}

ParameterSet read_parameter_set(const std::string& path) {
  std::ifstream in = open_input_file(path, path);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(path, std::string("is not valid JSON: ") + e.what());
  }
  return parameter_set_from_json(j);
}

void write_parameter_set(const ParameterSet& s, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot open the file for writing");
  out << json(s).dump(2) << "\n";
  if (!out) throw InputError(path, "writing failed");
}

}  // namespace demcal::core
