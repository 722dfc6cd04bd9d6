// The glass-and-steel materials and interactions the scene tests share, merged into a scene's other keys.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace test_support {

// A demcal.scene/1 scene: `rest` (a JSON object: particles, walls, outputs, ...) with glass and steel.
inline nlohmann::json glass_and_steel_scene(const std::string& rest) {
  nlohmann::json scene = nlohmann::json::parse(R"({
    "schema": "demcal.scene/1",
    "materials": [
      {"name": "glass", "shear_modulus": 1e7, "poisson_ratio": 0.25, "density": 2500},
      {"name": "steel", "shear_modulus": 7e10, "poisson_ratio": 0.3, "density": 7800}
    ],
    "interactions": [
      {"pair": ["glass", "glass"], "restitution": 0.5, "static_friction": 0.4},
      {"pair": ["steel", "glass"], "restitution": 0.3, "static_friction": 0.3},
      {"pair": ["steel", "steel"], "restitution": 0.5, "static_friction": 0.3}
    ]
  })");
  scene.update(nlohmann::json::parse(rest));
  return scene;
}

}  // namespace test_support
