#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>

#include "demcal/core/error.hpp"
#include "demcal/dem/system.hpp"

using namespace demcal::dem;

namespace {
const Material glass{"glass", 2e8, 0.25, 2500};
constexpr double R = 1e-3;

System make(const PairParams& p) {
  InteractionTable t({glass});
  t.set_pair(0, 0, p);
  return System(std::move(t));
}

// A flat square of side 2·half in the plane z = 0, split into triangles on an n × n grid, so that
// a sphere crosses shared edges and vertices.
TriangleMesh flat_square(double half, int n) {
  std::vector<std::array<Eigen::Vector3d, 3>> tris;
  const double h = 2 * half / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector3d a(-half + i * h, -half + j * h, 0), b = a + Eigen::Vector3d(h, 0, 0),
                            c = a + Eigen::Vector3d(h, h, 0), d = a + Eigen::Vector3d(0, h, 0);
      tris.push_back({a, b, c});
      tris.push_back({a, c, d});
    }
  return TriangleMesh(tris);
}

struct Bounce {
  double rebound_speed, contact_time;
};

Bounce drop(bool on_mesh, const Vec3& start_xy_velocity) {
  PairParams p;
  p.restitution = 0.6;
  p.static_friction = 0.3;
  System s = make(p);
  if (on_mesh) s.add_mesh(MeshWall{flat_square(0.01, 10), 0});
  else s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 0});
  SphereSpec sp;
  sp.radius = R;
  // Centred over a vertex of the grid (x = y = 0), where six triangles meet.
  sp.position = Vec3(0, 0, R + 1e-5);
  sp.velocity = start_xy_velocity + Vec3(0, 0, -0.5);
  s.add_sphere(sp);
  s.set_gravity(Vec3::Zero());
  s.set_time_step(0.05 * s.rayleigh_time());
  double contact = 0;
  std::size_t most_contacts = 0;
  for (int k = 0; k < 200000 && !(s.velocity(0).z() > 0 && s.contact_count() == 0); ++k) {
    s.step();
    if (s.contact_count() > 0) contact += s.time_step();
    most_contacts = std::max(most_contacts, s.contact_count());
  }
  CHECK(most_contacts == 1);  // one physical contact, however many triangles share the vertex
  return {s.velocity(0).z(), contact};
}
}  // namespace

TEST_CASE("a sphere bouncing on a vertex of a flat mesh behaves as on a plane") {
  const Bounce plane = drop(false, Vec3::Zero()), mesh = drop(true, Vec3::Zero());
  MESSAGE(fmt::format("plane: rebound {:.5f} m/s, contact {:.4g} s; mesh: {:.5f} m/s, {:.4g} s", plane.rebound_speed,
                      plane.contact_time, mesh.rebound_speed, mesh.contact_time));
  CHECK(mesh.rebound_speed == doctest::Approx(0.6 * 0.5).epsilon(0.03));
  CHECK(mesh.rebound_speed == doctest::Approx(plane.rebound_speed).epsilon(1e-6));
  CHECK(mesh.contact_time == doctest::Approx(plane.contact_time).epsilon(1e-6));
}

TEST_CASE("a sphere sliding across shared edges of a flat mesh keeps one contact and a smooth path") {
  PairParams p;
  p.restitution = 0.5;
  p.static_friction = 0.2;
  System s = make(p);
  s.add_mesh(MeshWall{flat_square(0.02, 8), 0});
  SphereSpec sp;
  sp.radius = R;
  sp.rotation_locked = true;  // slides, so the friction decelerates it at μ·g exactly
  const double estar = effective_youngs_modulus(glass, glass);
  const double m = glass.density * 4.0 / 3.0 * M_PI * R * R * R;
  sp.position = Vec3(-0.015, 0.003, R - std::pow(m * 9.81 / (4.0 / 3.0 * estar * std::sqrt(R)), 2.0 / 3.0));
  sp.velocity = Vec3(0.3, 0, 0);  // stops after v²/(2μg) = 23 mm, inside the 40 mm square
  s.add_sphere(sp);
  s.set_time_step(0.2 * s.rayleigh_time());
  double z_min = 1, z_max = -1;
  std::size_t most = 0;
  const double t_stop = 0.3 / (0.2 * 9.81);
  while (s.time() < 0.8 * t_stop) {
    s.run(50);
    z_min = std::min(z_min, s.position(0).z());
    z_max = std::max(z_max, s.position(0).z());
    most = std::max(most, s.contact_count());
  }
  MESSAGE(fmt::format("slid {:.4g} m over 8x8 cells: z range {:.3g} m, speed {:.4f} m/s (expected {:.4f})",
                      s.position(0).x() + 0.015, z_max - z_min, s.velocity(0).x(), 0.3 - 0.2 * 9.81 * s.time()));
  CHECK(most == 1);
  CHECK(z_max - z_min < 1e-3 * R);
  CHECK(s.velocity(0).x() == doctest::Approx(0.3 - 0.2 * 9.81 * s.time()).epsilon(0.01));
}

TEST_CASE("a moving mesh carries a resting sphere, and a particle inside a mesh at start is an error") {
  PairParams p;
  p.restitution = 0.3;
  p.static_friction = 0.5;
  System s = make(p);
  const std::size_t k = s.add_mesh(MeshWall{flat_square(0.01, 2), 0});
  SphereSpec sp;
  sp.radius = R;
  sp.position = Vec3(0.002, 0.001, R + 1e-6);
  s.add_sphere(sp);
  s.set_time_step(0.2 * s.rayleigh_time());
  s.run(static_cast<long>(0.05 / s.time_step()));
  s.set_mesh_motion(k, Vec3(0, 0, 0.05), Vec3::Zero(), Vec3::Zero());  // a lift at 5 cm/s
  s.run(static_cast<long>(0.1 / s.time_step()));
  MESSAGE(fmt::format("lifted sphere: vz {:.4f} m/s, force on mesh {:.4g} N (weight {:.4g} N)", s.velocity(0).z(),
                      s.mesh_force(k).z(), s.mass(0) * 9.81));
  CHECK(s.velocity(0).z() == doctest::Approx(0.05).epsilon(0.02));
  CHECK(-s.mesh_force(k).z() == doctest::Approx(s.mass(0) * 9.81).epsilon(0.05));

  System bad = make(p);
  bad.add_mesh(MeshWall{flat_square(0.01, 2), 0});
  SphereSpec inside = sp;
  inside.position = Vec3(0.002, 0.001, 0.5 * R);
  bad.add_sphere(inside);
  CHECK_THROWS_AS(bad.check_no_overlaps(), demcal::core::InputError);
  CHECK_THROWS_AS(bad.add_mesh(MeshWall{TriangleMesh{}, 0}), demcal::core::InputError);
}

TEST_CASE("a mesh that moves up to a sphere resting in mid-air far above it lifts it") {
  // The sphere does not move (no gravity), so no build follows from its drift: the mesh must still
  // find it once the mesh has come within reach, although the last build saw it far from every triangle.
  PairParams p;
  p.restitution = 0.3;
  System s = make(p);
  const std::size_t k = s.add_mesh(MeshWall{flat_square(0.01, 4), 0});
  SphereSpec sp;
  sp.radius = R;
  sp.position = Vec3(0.001, 0.002, 6 * R);
  s.add_sphere(sp);
  s.set_gravity(Vec3::Zero());
  s.set_time_step(0.2 * s.rayleigh_time());
  s.run(10);
  CHECK(s.contact_count() == 0);
  s.set_mesh_motion(k, Vec3(0, 0, 0.2), Vec3::Zero(), Vec3::Zero());
  s.run(static_cast<long>(0.05 / s.time_step()));  // 10 mm of travel: the plate passes z = 5 R
  MESSAGE(fmt::format("sphere after the plate's rise: z {:.4g} m, vz {:.4f} m/s", s.position(0).z(), s.velocity(0).z()));
  CHECK(s.velocity(0).z() > 0.2);      // struck by the plate (a rebound off a plate at 0.2 m/s)
  CHECK(s.position(0).z() > 6 * R);
}

TEST_CASE("a sphere dropped from far above a static mesh lands on it as on a plane wall") {
  // From eight heights a fraction of the skin apart, so that the last build before the impact finds the
  // sphere at every distance within its last half-skin of travel.
  auto land = [](bool on_mesh, double height) {
    PairParams p;
    p.restitution = 0.5;
    p.static_friction = 0.3;
    System s = make(p);
    if (on_mesh) s.add_mesh(MeshWall{flat_square(0.01, 4), 0});
    else s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 0});
    SphereSpec sp;
    sp.radius = R;
    sp.position = Vec3(0.0013, 0.0021, height);  // over a face: many builds on the way down
    s.add_sphere(sp);
    s.set_time_step(0.2 * s.rayleigh_time());
    double first_contact = -1;
    for (long n = 0; n < static_cast<long>(0.06 / s.time_step()) || (first_contact < 0 && n < 10'000'000); ++n) {
      s.step();
      if (first_contact < 0 && s.contact_count() > 0) first_contact = s.time();
    }
    return std::pair{first_contact, s.position(0).z()};
  };
  for (int k = 0; k < 8; ++k) {
    const double height = (5 + 0.0127 * k) * R;
    const auto [t_mesh, z_mesh] = land(true, height);
    const auto [t_wall, z_wall] = land(false, height);
    INFO(fmt::format("from {:.5g} m: first contact mesh {:.6g} s, wall {:.6g} s; height at the end {:.6g} / {:.6g} m",
                     height, t_mesh, t_wall, z_mesh, z_wall));
    CHECK(t_mesh > 0);
    CHECK(t_mesh == doctest::Approx(t_wall).epsilon(1e-9));
    CHECK(z_mesh == doctest::Approx(z_wall).epsilon(1e-6));
  }
}
