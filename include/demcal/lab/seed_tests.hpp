// The paper's three seed–powder tests (section 3) on one red clover seed clump and a powder-covered plate.
// Rebound: h = max z_com after impact − z_rest [m]; incline: θ* = plate tilt when the seed has moved d_c
// relative to the plate [rad]; rolling: L = horizontal distance from the incline's foot to rest [m].
#pragma once
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "demcal/lab/lab_materials.hpp"
#include "demcal/lab/virtual_test.hpp"

namespace demcal::lab {

inline constexpr double degree = std::numbers::pi / 180;  // rad

// The powder plate, two ways. The default is a wall of material "powder" carrying the seed–powder
// interaction: the lab plate is a steel plate under a thin coat of fine powder, and a wall gives the
// seed that contact and nothing else (no roughness scale the lab plate does not have, no cost).
// The bed glues a hexagonal monolayer of touching powder spheres onto that wall (a kinematic group
// that tilts with it; the seed meets only the spheres), by default of the real powder's 0.212 mm:
// the coat the lab plate carries. Spheres of the paper's DEM parcels (6 × 0.212 mm) are as large as
// the seed (2.0 × 1.5 × 1.1 mm): the seed then rocks over bumps and the sliding angle no longer
// follows μ_s (README). Responses are measured from the bed's top (the spheres' crests).
struct PowderPlate {
  bool bed = false;
  double bed_diameter = powder_particle_diameter;  // m
  double bed_margin = 5e-3;  // m the bed extends each way beyond the seed's start
};

// What is dropped in the rebound test: the seed clump, or a sphere of the seed's volume and density
// (no orientation to average, so one run; for fast studies and the closing-the-loop examples).
enum class ReboundBody { seed, sphere };

struct ReboundConfig {
  ReboundBody body = ReboundBody::seed;
  double drop_height = 0.150;  // lowest point of the seed above the plate at release, m (assumption:
                               // the paper does not state it; y ≈ e²·H, so e scales as H^(−1/2))
  int orientations_quick = 4, orientations_paper = 10;  // random initial orientations averaged
  // Release pose (a protocol the paper leaves unstated): unset, a uniformly random orientation; set,
  // the seed lying flat, its shortest axis tilted from the vertical by θ with cos θ uniform on
  // [cos tilt_max, 1], in a random direction, at a random yaw (0: dropped flat; π: uniform again), rad.
  std::optional<double> tilt_max;
  double sample_interval = 2e-4;                        // s
  double impact_steps = 200;  // steps per Hertz contact at the landing speed (near the plate only)
  PowderPlate plate;
};

struct InclineConfig {
  double start_angle_quick = 20 * degree;  // rad: the plate is at rest here first
  double start_angle_paper = 0;
  double tilt_rate_quick = 5 * degree;     // rad/s
  double tilt_rate_paper = 2 * degree;
  double max_angle = 75 * degree;          // rad: stop and report "did not slide"
  double threshold = 0.5e-3;   // m of displacement relative to the plate that counts as sliding
  double settle_time = 0.2;    // s on the still plate before tilting
  double sample_interval = 2e-3;
  PowderPlate plate;
};

struct RollingConfig {
  double incline_angle = 45 * degree;  // rad, steeper than the sliding angle
  double release_height = 0.050;  // m: centre of mass above the horizontal plate at release (assumption)
  double time_limit = 4.0;        // s
  double rest_speed = 2e-3;       // m/s
  double rest_hold = 0.05;        // s below rest_speed that counts as at rest
  double sample_interval = 1e-3;  // s
  int releases_quick = 4, releases_paper = 8;  // releases averaged (the first straight, the others yawed)
  double yaw_spread = 10 * degree;             // rad: yaw about the plate normal ~ N(0, spread/2), clipped at ±spread
  double bed_length = 0.150;      // m of bed on the horizontal plate beyond the foot (plate "bed" only)
  double bed_half_width = 0.015;  // m of bed each side of the seed's path (plate "bed" only)
  PowderPlate plate;
};

class ReboundTest : public VirtualTest {
public:
  explicit ReboundTest(ReboundConfig c = {});
  std::string name() const override { return "rebound"; }
  std::vector<std::string> factors() const override;
  std::vector<std::string> optional_factors() const override;
  std::vector<std::string> responses() const override { return {"rebound_height"}; }

protected:
  Responses evaluate(const core::ParameterSet& params, const std::vector<double>&, const RunOptions& o) const override;

private:
  ReboundConfig config_;
};

class InclineTest : public VirtualTest {
public:
  explicit InclineTest(InclineConfig c = {});
  std::string name() const override { return "incline"; }
  std::vector<std::string> factors() const override;
  std::vector<std::string> optional_factors() const override;
  std::vector<std::string> responses() const override { return {"sliding_angle"}; }

protected:
  Responses evaluate(const core::ParameterSet& params, const std::vector<double>&, const RunOptions& o) const override;

private:
  InclineConfig config_;
};

class RollingTest : public VirtualTest {
public:
  explicit RollingTest(RollingConfig c = {});
  std::string name() const override { return "rolling"; }
  std::vector<std::string> factors() const override;
  std::vector<std::string> optional_factors() const override;
  std::vector<std::string> responses() const override { return {"rolling_distance"}; }

protected:
  Responses evaluate(const core::ParameterSet& params, const std::vector<double>&, const RunOptions& o) const override;

private:
  RollingConfig config_;
};

// Strict JSON forms (unknown keys and out-of-range values are InputErrors naming the key); angles in
// the JSON are in degrees ("start_angle_quick_deg", ...), lengths in m; rebound "body": "seed" | "sphere";
// every test "plate": "wall" | "bed" with "bed_diameter" and "bed_margin" (m).
void from_json(const nlohmann::json& j, ReboundConfig& c);
void from_json(const nlohmann::json& j, InclineConfig& c);
void from_json(const nlohmann::json& j, RollingConfig& c);

}  // namespace demcal::lab
