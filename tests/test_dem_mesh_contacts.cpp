// Mesh contacts against the analytic plane: on a flat mesh a contact at any face, edge or vertex,
// oblique impacts from 5° to 85° and rolling across edges and vertices give the plane's result
// (several triangulations: a fan of 8 around a vertex, a grid, long thin triangles); a convex edge
// or vertex is one contact; the tangential history follows a contact onto the next triangle.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <functional>
#include <numbers>

#include "demcal/dem/system.hpp"

using namespace demcal::dem;
using Eigen::Vector3d;

namespace {

// Aluminium oxide (Chung & Ooi's oblique-impact sphere): E 380 GPa, ν 0.23, ρ 4000 kg/m³.
const Material alumina{"alumina", 380e9 / (2 * 1.23), 0.23, 4000};
constexpr double R = 2.5e-3;
constexpr double half = 0.02;  // every floor is the square [−half, half]² at z = 0

using Triangles = std::vector<std::array<Vector3d, 3>>;

// Eight triangles about the vertex at the origin, corners on the square's edge.
TriangleMesh fan_of_eight() {
  std::vector<Vector3d> rim;
  for (int k = 0; k < 8; ++k) {
    const double a = k * std::numbers::pi / 4;
    const double s = half / std::max(std::abs(std::cos(a)), std::abs(std::sin(a)));
    rim.emplace_back(s * std::cos(a), s * std::sin(a), 0);
  }
  Triangles t;
  for (int k = 0; k < 8; ++k) t.push_back({Vector3d::Zero(), rim[k], rim[(k + 1) % 8]});
  return TriangleMesh(t);
}

// n × n cells, each split along a diagonal: vertices where six triangles meet.
TriangleMesh grid(int n) {
  Triangles t;
  const double h = 2 * half / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Vector3d a(-half + i * h, -half + j * h, 0), b = a + Vector3d(h, 0, 0), c = a + Vector3d(h, h, 0), d = a + Vector3d(0, h, 0);
      t.push_back({a, b, c});
      t.push_back({a, c, d});
    }
  return TriangleMesh(t);
}

// Strips 0.5 mm wide along y, each split along its 40 mm diagonal: triangles of aspect 80, whose
// long edges pass close to the origin at a shallow angle.
TriangleMesh long_thin() {
  Triangles t;
  const int n = 80;
  const double w = 2 * half / n;
  for (int i = 0; i < n; ++i) {
    const double x = -half + i * w;
    t.push_back({Vector3d(x, -half, 0), Vector3d(x + w, -half, 0), Vector3d(x + w, half, 0)});
    t.push_back({Vector3d(x, -half, 0), Vector3d(x + w, half, 0), Vector3d(x, half, 0)});
  }
  return TriangleMesh(t);
}

struct Floor {
  std::string name;
  std::function<TriangleMesh()> make;
};
const std::vector<Floor> floors{{"fan of 8", fan_of_eight}, {"grid 8x8", [] { return grid(8); }}, {"long thin", long_thin}};

System alumina_system(double friction, double rolling_friction = 0) {
  InteractionTable table({alumina});
  PairParams p;
  p.restitution = 0.9;
  p.static_friction = friction;
  p.rolling_friction = rolling_friction;
  if (rolling_friction > 0) p.rolling = RollingModel::constant_torque;
  table.set_pair(0, 0, p);
  return System(std::move(table));
}

void add_floor(System& s, const TriangleMesh* mesh) {
  if (mesh) s.add_mesh(MeshWall{*mesh, 0});
  else s.add_wall(PlaneWall{Vector3d::Zero(), Vector3d::UnitZ(), 0});
}

struct Impact {
  Vec3 velocity, spin;
  std::size_t most_contacts = 0;
};

// A sphere hits the floor at `speed`, `incidence` from the normal, moving along +x, its first touch
// at (x, y); no gravity. Returned after it leaves the floor.
Impact oblique(const TriangleMesh* mesh, double speed, double incidence, double x, double y) {
  System s = alumina_system(0.092);
  add_floor(s, mesh);
  SphereSpec sp;
  sp.radius = R;
  const Vec3 v(speed * std::sin(incidence), 0, -speed * std::cos(incidence));
  const double lead = 1e-6;  // starts 1 µm above touching
  sp.position = Vec3(x - v.x() * lead / -v.z(), y, R + lead);
  sp.velocity = v;
  s.add_sphere(sp);
  s.set_gravity(Vec3::Zero());
  s.set_time_step(0.02 * s.rayleigh_time());
  Impact out;
  bool touched = false;
  for (long k = 0; k < 2'000'000; ++k) {
    s.step();
    out.most_contacts = std::max(out.most_contacts, s.contact_count());
    touched = touched || s.contact_count() > 0;
    if (touched && s.contact_count() == 0) break;
  }
  REQUIRE(touched);
  out.velocity = s.velocity(0);
  out.spin = s.angular_velocity(0);
  return out;
}

// |a − b| within `rel` of the larger magnitude of the plane's quantity, or 1e-9 of `scale`.
bool close(double mesh, double plane, double rel, double scale) {
  return std::abs(mesh - plane) <= rel * std::abs(plane) + 1e-9 * scale;
}

}  // namespace

TEST_CASE("an oblique impact on a flat mesh's face, edge or vertex gives the plane's rebound and spin, from 5 to 85 degrees") {
  const double speed = 3.9;
  for (const auto& floor : floors) {
    const TriangleMesh mesh = floor.make();
    // The vertex at the origin (8 triangles in the fan, 6 on the grid, 4 of the thin strips), a
    // point on an edge near it, and a face point.
    const std::vector<std::pair<std::string, Vector3d>> spots{{"vertex", {0, 0, 0}}, {"edge", {2.5e-4, 2.5e-4, 0}}, {"face", {1.7e-3, 0.6e-3, 0}}};
    for (double deg : {5.0, 20.0, 45.0, 70.0, 85.0}) {
      const double inc = deg * std::numbers::pi / 180;
      for (const auto& [where, p] : spots) {
        const Impact plane = oblique(nullptr, speed, inc, p.x(), p.y()), m = oblique(&mesh, speed, inc, p.x(), p.y());
        const double en_plane = plane.velocity.z() / (speed * std::cos(inc)), en_mesh = m.velocity.z() / (speed * std::cos(inc));
        CAPTURE(floor.name);
        CAPTURE(where);
        CAPTURE(deg);
        CHECK(m.most_contacts == 1);
        CHECK(close(en_mesh, en_plane, 0.005, 1));
        CHECK(close(m.velocity.x(), plane.velocity.x(), 0.005, speed));
        CHECK(close(m.spin.y(), plane.spin.y(), 0.005, speed / R));
        CHECK(std::abs(m.velocity.y()) < 1e-6 * speed);
        if (deg == 45.0 && where == "vertex")
          MESSAGE(fmt::format("{} vertex, 45 deg: e_n {:.6f} (plane {:.6f}), v_t {:.6f} m/s ({:.6f}), spin {:.3f} rad/s ({:.3f})", floor.name,
                              en_mesh, en_plane, m.velocity.x(), plane.velocity.x(), m.spin.y(), plane.spin.y()));
      }
    }
  }
}

TEST_CASE("a sphere rolling across a flat mesh's edges and vertices keeps the plane's overlap and no vertical motion") {
  for (const auto& floor : floors) {
    const TriangleMesh mesh = floor.make();
    // Along the x axis through the origin vertex, and along a line crossing edges at shallow angles.
    for (double y : {0.0, 3.1e-4}) {
      System sp = alumina_system(0.5, 0.01), sm = alumina_system(0.5, 0.01);
      add_floor(sp, nullptr);
      add_floor(sm, &mesh);
      const double m = alumina.density * 4.0 / 3.0 * std::numbers::pi * R * R * R;
      const double estar = effective_youngs_modulus(alumina, alumina);
      const double rest = std::pow(m * 9.81 / (4.0 / 3.0 * estar * std::sqrt(R)), 2.0 / 3.0);  // static Hertz overlap
      for (System* s : {&sp, &sm}) {
        SphereSpec b;
        b.radius = R;
        b.position = Vec3(-0.006, y, R - rest);
        b.velocity = Vec3(0.2, 0, 0);
        b.angular_velocity = Vec3(0, 0.2 / R, 0);  // rolling without slip
        s->add_sphere(b);
        s->set_time_step(0.1 * s->rayleigh_time());
      }
      double worst_overlap = 0, worst_vz = 0;
      std::size_t most = 0;
      while (sp.position(0).x() < 0.006) {
        sp.run(20);
        sm.run(20);
        const double dp = R - sp.position(0).z(), dm = R - sm.position(0).z();
        worst_overlap = std::max(worst_overlap, std::abs(dm - dp) / dp);
        worst_vz = std::max(worst_vz, std::abs(sm.velocity(0).z() - sp.velocity(0).z()));
        most = std::max(most, sm.contact_count());
      }
      CAPTURE(floor.name);
      CAPTURE(y);
      MESSAGE(fmt::format("{} at y {:.2g}: overlap within {:.2g} of the plane's, vertical speed within {:.2g} m/s, x {:.6f} vs {:.6f} m",
                          floor.name, y, worst_overlap, worst_vz, sm.position(0).x(), sp.position(0).x()));
      CHECK(most == 1);
      CHECK(worst_overlap < 0.01);
      CHECK(worst_vz < 1e-5);
      CHECK(sm.position(0).x() == doctest::Approx(sp.position(0).x()).epsilon(1e-4));
      CHECK(sm.velocity(0).x() == doctest::Approx(sp.velocity(0).x()).epsilon(1e-3));
    }
  }
}

TEST_CASE("a convex edge or vertex of a mesh is one contact, a concave corner two") {
  // A ridge along y (two faces sloping down at 20 degrees), a four-sided pyramid, a cube's corner.
  const double s = std::tan(20.0 * std::numbers::pi / 180);
  const Triangles ridge{{Vector3d(0, -1, 0), Vector3d(0, 1, 0), Vector3d(-1, 1, -s)}, {Vector3d(0, -1, 0), Vector3d(-1, 1, -s), Vector3d(-1, -1, -s)},
                        {Vector3d(0, -1, 0), Vector3d(1, -1, -s), Vector3d(1, 1, -s)}, {Vector3d(0, -1, 0), Vector3d(1, 1, -s), Vector3d(0, 1, 0)}};
  const Vector3d apex(0, 0, 0.3);
  Triangles pyramid;
  const std::array<Vector3d, 4> base{Vector3d(1, 1, 0), Vector3d(-1, 1, 0), Vector3d(-1, -1, 0), Vector3d(1, -1, 0)};
  for (int k = 0; k < 4; ++k) pyramid.push_back({apex, base[k], base[(k + 1) % 4]});
  const Triangles corner{{Vector3d(0, 0, 0), Vector3d(-1, 0, 0), Vector3d(0, -1, 0)}, {Vector3d(0, 0, 0), Vector3d(0, -1, 0), Vector3d(0, 0, -1)},
                         {Vector3d(0, 0, 0), Vector3d(0, 0, -1), Vector3d(-1, 0, 0)}};
  for (bool binned : {false, true}) {
    TriangleMesh r(ridge), p(pyramid), c(corner);
    if (binned) r.prepare(0.2), p.prepare(0.2), c.prepare(0.2);
    const auto on_ridge = r.sphere_contacts({0, 0.2, 0.09}, 0.1);
    REQUIRE(on_ridge.size() == 1);
    CHECK(on_ridge[0].normal.z() == doctest::Approx(1));
    CHECK(on_ridge[0].distance == doctest::Approx(0.09));
    CHECK(r.sphere_contacts({0.01, 0.2, 0.09}, 0.1).size() == 1);
    const auto on_apex = p.sphere_contacts({0, 0, 0.38}, 0.1);
    REQUIRE(on_apex.size() == 1);
    CHECK(on_apex[0].distance == doctest::Approx(0.08));
    CHECK(p.sphere_contacts({0.004, 0.002, 0.38}, 0.1).size() == 1);
    const auto on_corner = c.sphere_contacts({0.05, 0.05, 0.05}, 0.1);
    REQUIRE(on_corner.size() == 1);
    CHECK(on_corner[0].distance == doctest::Approx(std::sqrt(3 * 0.05 * 0.05)));
  }
  // Inside a V-groove (the ridge upside down), the sphere touches both faces.
  Triangles groove = ridge;
  for (auto& t : groove)
    for (auto& v : t) v.z() = -v.z();
  const auto in_groove = TriangleMesh(groove).sphere_contacts({0, 0.2, 0.1}, 0.1);
  CHECK(in_groove.size() == 2);
}

TEST_CASE("the tangential history follows a contact rolling onto the next triangle of a flat mesh") {
  // Gravity tilted by atan 0.2: the sphere rolls down without slipping, its tangential spring holding
  // the friction force (2/7)·m·g_x, stretched by about 0.2 nm, while it crosses edges and the fan's
  // vertex. A spring restarted at each crossing lets the contact slip by that stretch.
  for (const auto& floor : floors) {
    const TriangleMesh mesh = floor.make();
    System sp = alumina_system(0.5), sm = alumina_system(0.5);
    add_floor(sp, nullptr);
    add_floor(sm, &mesh);
    const double m = alumina.density * 4.0 / 3.0 * std::numbers::pi * R * R * R;
    const double estar = effective_youngs_modulus(alumina, alumina);
    const double rest = std::pow(m * 9.81 / (4.0 / 3.0 * estar * std::sqrt(R)), 2.0 / 3.0);
    for (System* s : {&sp, &sm}) {
      SphereSpec b;
      b.radius = R;
      b.position = Vec3(-0.006, 1e-4, R - rest);
      s->add_sphere(b);
      s->set_gravity(Vec3(2.0, 0, -9.81));
      s->set_time_step(0.2 * s->rayleigh_time());
    }
    double worst = 0;
    while (sp.position(0).x() < 0.006) {
      sp.run(50);
      sm.run(50);
      worst = std::max(worst, (sm.position(0) - sp.position(0)).norm());
    }
    CAPTURE(floor.name);
    MESSAGE(fmt::format("{}: rolling sphere within {:.3g} m of the plane's after {:.4g} s", floor.name, worst, sp.time()));
    CHECK(worst < 1e-3 * rest);
  }
}
