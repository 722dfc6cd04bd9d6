#include <doctest/doctest.h>

#include "demcal/core/error.hpp"
#include "demcal/core/parameter_set.hpp"

using namespace demcal;
using nlohmann::json;

namespace {
json valid() {
  return json::parse(R"({
    "schema": "demcal.parameter-set/1", "contact_model": "hertz-mindlin-jkr", "scaling_factor": 6,
    "parameters": [
      {"name": "seed-powder.restitution", "value": 0.246, "unit": "-", "source": "calibrated",
       "stage": "single-factor", "range": [0.1, 0.35], "uncertainty": 0.01},
      {"name": "powder.shear_modulus", "value": 3e7, "unit": "Pa", "source": "fixed", "stage": "input"}],
    "provenance": {"demcal_version": "0.1.0", "config_hash": "fnv1a64:0", "seeds": [7], "inputs": [], "notes": ""}})");
}
std::string error_of(const json& j) {
  try {
    core::parameter_set_from_json(j);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("parameter set JSON round-trips") {
  const auto s = core::parameter_set_from_json(valid());
  CHECK(s.get("seed-powder.restitution").value == doctest::Approx(0.246));
  CHECK(s.get("seed-powder.restitution").quantity() == "restitution");
  CHECK(s.get("seed-powder.restitution").scope() == "seed-powder");
  CHECK(*s.get("seed-powder.restitution").uncertainty == doctest::Approx(0.01));
  CHECK(s.provenance.seeds == std::vector<std::uint64_t>{7});
  const json again = s;
  CHECK(again == json(core::parameter_set_from_json(again)));
  CHECK(again["parameters"][0]["range"][1] == 0.35);
}

TEST_CASE("parameter set errors name the field and the allowed range") {
  json j = valid();
  j["parameters"][0]["value"] = 1.5;
  CHECK(error_of(j).find("parameters[0].value") != std::string::npos);
  CHECK(error_of(j).find("(0, 1]") != std::string::npos);
  j = valid();
  j["parameters"][1]["unit"] = "MPa";
  CHECK(error_of(j).find("parameters[1].unit") != std::string::npos);
  j = valid();
  j["parameters"][1]["colour"] = "red";
  CHECK(error_of(j).find("parameters[1].colour") != std::string::npos);
  j = valid();
  j["parameters"][1]["name"] = "seed-powder.restitution";
  CHECK(error_of(j).find("duplicate") != std::string::npos);
  j = valid();
  j["parameters"][0]["name"] = "seed-powder.stickiness";
  CHECK(error_of(j).find("unknown quantity") != std::string::npos);
  j = valid();
  j["schema"] = "other/2";
  CHECK(error_of(j).find("schema") != std::string::npos);
  j = valid();
  j["scaling_factor"] = 0.5;
  CHECK(error_of(j).find("scaling_factor") != std::string::npos);
  j = valid();
  j["parameters"][0].erase("value");
  CHECK(error_of(j).find("parameters[0].value: is required") != std::string::npos);
  j = valid();
  j["parameters"][0]["value"] = "high";
  CHECK(error_of(j).find("wrong type") != std::string::npos);
}

TEST_CASE("content hash is FNV-1a 64") {
  CHECK(core::content_hash("") == "fnv1a64:cbf29ce484222325");
  CHECK(core::content_hash("a") == "fnv1a64:af63dc4c8601ec8c");
}

TEST_CASE("parameter set: the optional interval round-trips and is validated") {
  json j = valid();
  j["parameters"][0]["interval"] = {{"low", 0.22}, {"high", 0.27}, {"kind", "95% confidence"}};
  const auto s = core::parameter_set_from_json(j);
  REQUIRE(s.get("seed-powder.restitution").interval.has_value());
  CHECK(s.get("seed-powder.restitution").interval->high == doctest::Approx(0.27));
  CHECK(json(s) == j);
  CHECK_FALSE(s.get("powder.shear_modulus").interval.has_value());  // a set without intervals still reads
  j["parameters"][0]["interval"]["high"] = 0.2;
  CHECK(error_of(j).find("parameters[0].interval.high") != std::string::npos);
  j["parameters"][0]["interval"] = {{"low", 0.22}, {"high", 0.27}};
  CHECK(error_of(j).find("parameters[0].interval.kind") != std::string::npos);
  j["parameters"][0]["interval"] = {{"low", 0.22}, {"high", 0.27}, {"kind", "x"}, {"level", 0.95}};
  CHECK(error_of(j).find("parameters[0].interval.level") != std::string::npos);
}
