// Triangle-mesh walls: closest points, STL round trips, contacts counted once.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "demcal/core/error.hpp"
#include "demcal/dem/mesh_shapes.hpp"
#include "demcal/dem/triangle_mesh.hpp"

using namespace demcal::dem;
using Eigen::Vector3d;

namespace {
// A flat square [0, L]² at z = 0 split into n×n cells of two triangles each.
TriangleMesh flat_square(double L, int n) {
  std::vector<std::array<Vector3d, 3>> t;
  const double h = L / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Vector3d a(i * h, j * h, 0), b((i + 1) * h, j * h, 0), c((i + 1) * h, (j + 1) * h, 0), d(i * h, (j + 1) * h, 0);
      t.push_back({a, b, c});
      t.push_back({a, c, d});
    }
  return TriangleMesh(t);
}
}  // namespace

TEST_CASE("closest point on a triangle in each region") {
  const Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  auto cp = closest_point_on_triangle({0.2, 0.2, 1}, a, b, c);
  CHECK(cp.feature == MeshFeature::face);
  CHECK((cp.point - Vector3d(0.2, 0.2, 0)).norm() < 1e-12);
  cp = closest_point_on_triangle({0.5, -1, 0.3}, a, b, c);
  CHECK(cp.feature == MeshFeature::edge);
  CHECK(cp.local_index == 0);
  CHECK((cp.point - Vector3d(0.5, 0, 0)).norm() < 1e-12);
  cp = closest_point_on_triangle({1, 1, 0}, a, b, c);
  CHECK(cp.feature == MeshFeature::edge);
  CHECK(cp.local_index == 1);
  CHECK((cp.point - Vector3d(0.5, 0.5, 0)).norm() < 1e-12);
  cp = closest_point_on_triangle({-1, 0.5, 0}, a, b, c);
  CHECK(cp.local_index == 2);
  cp = closest_point_on_triangle({-1, -1, 2}, a, b, c);
  CHECK(cp.feature == MeshFeature::vertex);
  CHECK(cp.local_index == 0);
  cp = closest_point_on_triangle({2, -0.5, 0}, a, b, c);
  CHECK(cp.feature == MeshFeature::vertex);
  CHECK(cp.local_index == 1);
}

TEST_CASE("STL files round-trip, ASCII and binary, with welded vertices") {
  const auto m = flat_square(1e-2, 3);
  CHECK(m.triangle_count() == 18);
  CHECK(m.vertex_count() == 16);
  CHECK(m.area() == doctest::Approx(1e-4));
  const auto dir = std::filesystem::temp_directory_path();
  m.write_stl_ascii(dir / "demcal_mesh_a.stl");
  m.write_stl_binary(dir / "demcal_mesh_b.stl");
  const auto a = TriangleMesh::read_stl(dir / "demcal_mesh_a.stl");
  const auto b = TriangleMesh::read_stl(dir / "demcal_mesh_b.stl", 1000.0);  // metres -> millimetres
  CHECK(a.triangle_count() == 18);
  CHECK(a.vertex_count() == 16);
  CHECK(b.vertex_count() == 16);
  CHECK(b.area() == doctest::Approx(100.0).epsilon(1e-6));
  std::ofstream(dir / "demcal_bad.stl") << "solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0\n";
  CHECK_THROWS_AS(TriangleMesh::read_stl(dir / "demcal_bad.stl"), demcal::core::InputError);
  std::ofstream(dir / "demcal_junk.stl") << "hello";
  CHECK_THROWS_WITH_AS(TriangleMesh::read_stl(dir / "demcal_junk.stl"), doctest::Contains("neither binary"), demcal::core::InputError);
  CHECK_THROWS_AS(TriangleMesh::read_stl(dir / "no_such_file.stl"), demcal::core::InputError);
}

TEST_CASE("a sphere over a shared edge or vertex of a flat mesh touches it once") {
  auto m = flat_square(1.0, 2);
  const double r = 0.1;
  for (bool grid : {false, true}) {
    if (grid) m.prepare(0.25);
    // Over the diagonal of a cell (an edge shared by two triangles): face region of neither, or both.
    auto c = m.sphere_contacts({0.25, 0.25, 0.08}, r);
    REQUIRE(c.size() == 1);
    CHECK(c[0].distance == doctest::Approx(0.08));
    CHECK(c[0].normal.z() == doctest::Approx(1));
    // Over the centre vertex shared by six triangles.
    c = m.sphere_contacts({0.5, 0.5, 0.05}, r);
    REQUIRE(c.size() == 1);
    CHECK(c[0].distance == doctest::Approx(0.05));
    // Beyond the outer edge (convex rim): the edge contact, once.
    c = m.sphere_contacts({1.05, 0.3, 0.0}, r);
    REQUIRE(c.size() == 1);
    CHECK(c[0].feature == MeshFeature::edge);
    CHECK(c[0].distance == doctest::Approx(0.05));
    CHECK(m.sphere_contacts({0.3, 0.3, 0.2}, r).empty());
    CHECK(m.sphere_contacts({0.3, 0.3, 0.15}, r, 0.06).size() == 1);  // within the interaction range
  }
}

TEST_CASE("a sphere in a concave corner touches both faces, rigid motion moves the contact") {
  std::vector<std::array<Vector3d, 3>> t{{Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(1, 1, 0)},
                                         {Vector3d(0, 0, 0), Vector3d(1, 1, 0), Vector3d(0, 1, 0)},
                                         {Vector3d(0, 0, 0), Vector3d(0, 1, 0), Vector3d(0, 1, 1)},
                                         {Vector3d(0, 0, 0), Vector3d(0, 1, 1), Vector3d(0, 0, 1)}};
  TriangleMesh m(t);
  auto c = m.sphere_contacts({0.09, 0.6, 0.09}, 0.1);
  CHECK(c.size() == 2);
  // Tilt the floor+wall by 30° about the y axis through the origin: the contact follows.
  m.rotate(Vector3d::Zero(), Vector3d::UnitY(), -M_PI / 6);
  const Vector3d p(0.5 * std::cos(M_PI / 6), 0.5, 0.5 * std::sin(M_PI / 6) + 0.05);
  c = m.sphere_contacts(p, 0.1);
  REQUIRE(c.size() == 1);
  CHECK(c[0].distance == doctest::Approx(0.05 * std::cos(M_PI / 6)).epsilon(1e-9));
  m.translate(Vector3d(0, 0, 0.02));
  CHECK(m.sphere_contacts(p, 0.1)[0].distance < 0.05 * std::cos(M_PI / 6));
  CHECK_THROWS_AS(m.rotate(Vector3d::Zero(), Vector3d::Zero(), 1.0), demcal::core::InputError);
}

TEST_CASE("any_within agrees with the distance to the nearest triangle, with and without the grid") {
  // A cylinder's side (the repose test's pedestal), queried on a lattice of points inside, outside and
  // around its rim; the nearest distance is computed here over every triangle.
  const TriangleMesh raw = frustum_mesh(0.05, 0.05, -0.01, 0.0, 96);
  TriangleMesh gridded = raw;
  gridded.prepare(0.002);
  auto nearest = [&](const Vector3d& p) {
    double best = INFINITY;
    for (std::size_t t = 0; t < raw.triangle_count(); ++t) {
      const auto tr = raw.triangle(t);
      best = std::min(best, (p - closest_point_on_triangle(p, tr[0], tr[1], tr[2]).point).norm());
    }
    return best;
  };
  int near = 0, far = 0, wrong_raw = 0, wrong_grid = 0;
  for (double x = -0.056; x <= 0.056; x += 0.0035)
    for (double y = -0.003; y <= 0.003; y += 0.0015)
      for (double z = -0.013; z <= 0.004; z += 0.0017) {
        const Vector3d p(x, y, z);
        const double d = nearest(p);
        for (double q : {0.0005, 0.0015, 0.002, 0.01}) {
          const bool expect = d < q;
          wrong_raw += raw.any_within(p, q) != expect;      // every triangle
          wrong_grid += gridded.any_within(p, q) != expect;  // the grid (q ≤ its cell), all triangles beyond
          (expect ? near : far) += 1;
        }
      }
  CHECK(wrong_raw == 0);
  CHECK(wrong_grid == 0);
  CHECK(near > 50);
  CHECK(far > 50);
}
