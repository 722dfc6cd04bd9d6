// What the campaign tests share: a config refused with an InputError that names the field.
#pragma once
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "demcal/calib/campaign.hpp"
#include "demcal/core/error.hpp"

namespace test_support {

// The config must be refused by campaign_from_json with an InputError naming `field`.
inline void expect_field(const nlohmann::json& j, const std::string& field) {
  try {
    (void)demcal::calib::campaign_from_json(j);
    FAIL("expected an InputError for ", field);
  } catch (const demcal::core::InputError& e) {
    CHECK(e.field() == field);
  }
}

}  // namespace test_support
