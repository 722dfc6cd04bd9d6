// A calibrated DEM parameter set: every parameter with value, SI unit, origin, plus provenance.
// Names are "<scope>.<quantity>", scope a material ("seed") or a pair ("seed-powder"); the
// quantity part is a core::QuantityKind, which fixes the unit and the allowed range.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace demcal::core {

inline constexpr const char* parameter_set_schema = "demcal.parameter-set/1";

// Where a calibrated value may lie: a confidence interval of a point estimate, or the range of the
// parameter over a set of solutions (kind says which, and how it was computed).
struct Interval {
  double low = 0, high = 0;
  std::string kind;  // e.g. "95% confidence (linearised inverse prediction)", "solution-set range"
};

struct Parameter {
  std::string name;          // "powder-powder.static_friction"
  double value = 0;
  std::string unit;          // must equal the quantity's SI unit
  std::string source;        // "fixed" (an input) or "calibrated"
  std::string stage;         // how it was obtained: "input: paper Table 3", "Box-Behnken inversion", ...
  std::optional<double> low, high;        // the range it was calibrated in, if calibrated
  std::optional<double> uncertainty;      // one standard uncertainty, same unit, if known
  std::optional<Interval> interval;       // optional "interval": {"low", "high", "kind"}, same unit

  std::string scope() const;     // the part before the last '.'
  std::string quantity() const;  // the part after the last '.'
};

struct Provenance {
  std::string demcal_version;
  std::string config_hash;           // "fnv1a64:<16 hex>" of the canonical input
  std::vector<std::uint64_t> seeds;
  std::vector<std::string> inputs;   // files or data the set was derived from
  std::string notes;
};

struct ParameterSet {
  std::string contact_model = "hertz-mindlin-jkr";
  double scaling_factor = 1;  // coarse-graining factor of the powder the set is valid for
  std::vector<Parameter> parameters;
  Provenance provenance;

  const Parameter& get(const std::string& name) const;  // InputError if absent
  void set(Parameter p);  // replaces a parameter of the same name, else appends
};

// A parameter named "<scope>.<quantity>" with the unit of its quantity kind; InputError naming
// `field` for a malformed name, an unknown quantity or a value outside the quantity's range.
Parameter make_parameter(const std::string& name, double value, const std::string& field);

// Serialization beside the struct; from_json validates every field (unknown keys, units, ranges,
// duplicate names) and throws InputError naming it, e.g. "parameters[3].value".
void to_json(nlohmann::json& j, const ParameterSet& s);
void from_json(const nlohmann::json& j, ParameterSet& s);
ParameterSet parameter_set_from_json(const nlohmann::json& j);
ParameterSet read_parameter_set(const std::string& path);
void write_parameter_set(const ParameterSet& s, const std::string& path);

// FNV-1a 64-bit hash of a text, as "fnv1a64:%016x": stable across platforms and runs.
std::string content_hash(const std::string& text);

}  // namespace demcal::core
