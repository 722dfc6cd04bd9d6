// Triangle-mesh walls: STL input (ASCII and binary), rigid motion, and sphere–mesh contacts
// counted once. Closest point q(p) on triangle abc by barycentric regions; a contact exists when
// ‖p − q‖ < R + range, with normal n = (p − q)/‖p − q‖ and overlap δ = R − ‖p − q‖ [m].
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace demcal::dem {

// Which part of a triangle the closest point lies on: contacts on a shared edge or vertex are
// one contact, however many triangles report them.
enum class MeshFeature { face, edge, vertex };

struct ClosestPoint {
  Eigen::Vector3d point;
  MeshFeature feature = MeshFeature::face;
  int local_index = 0;  // edge i joins corners i and (i+1)%3; vertex i is corner i
};
ClosestPoint closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

struct MeshContact {
  int triangle = 0;
  MeshFeature feature = MeshFeature::face;
  Eigen::Vector3d point;   // closest point on the mesh
  Eigen::Vector3d normal;  // unit, from the mesh towards the sphere centre
  double distance = 0;     // centre to point [m]
};

class TriangleMesh {
public:
  TriangleMesh() = default;
  // Vertices closer than weld_tolerance × bounding-box diagonal are merged, so that triangles
  // from an STL (which repeats every vertex) share edges and vertices.
  TriangleMesh(const std::vector<std::array<Eigen::Vector3d, 3>>& triangles, double weld_tolerance = 1e-9);

  // ASCII or binary STL, detected from the content; InputError naming the file and what is wrong.
  static TriangleMesh read_stl(const std::string& path, double scale = 1.0);
  void write_stl_ascii(const std::string& path, const std::string& name = "demcal") const;
  void write_stl_binary(const std::string& path) const;

  std::size_t vertex_count() const { return vertices_.size(); }
  std::size_t triangle_count() const { return faces_.size(); }
  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  const std::vector<std::array<int, 3>>& faces() const { return faces_; }
  std::array<Eigen::Vector3d, 3> triangle(std::size_t t) const;
  Eigen::Vector3d face_normal(std::size_t t) const;  // (b − a) × (c − a), normalised
  double area() const;

  void translate(const Eigen::Vector3d& d);
  // Rotation by `angle` [rad] about the axis through `origin` along `axis` (right-handed).
  void rotate(const Eigen::Vector3d& origin, const Eigen::Vector3d& axis, double angle);

  // Contacts of a sphere (centre, radius) within `range` beyond touching, each physical contact
  // once: every face contact, and an edge or vertex contact unless a triangle sharing that edge or
  // vertex is nearer (one contact on a flat or convex patch, however many triangles meet there).
  // Uses the search grid of prepare() when it covers radius + range, else tests every triangle.
  std::vector<MeshContact> sphere_contacts(const Eigen::Vector3d& centre, double radius, double range = 0) const;
  // Whether any triangle comes within `distance` of `centre` (a cheaper question than the contacts':
  // the first near triangle answers it). Uses the grid as sphere_contacts does.
  bool any_within(const Eigen::Vector3d& centre, double distance) const;
  // The same into buffers the caller keeps (one per thread), so that a query in the force loop
  // allocates nothing once they have grown; returns scratch.contacts.
  struct ContactScratch {
    struct Candidate { int triangle; ClosestPoint closest; double distance; };
    std::vector<int> triangles;
    std::vector<Candidate> candidates;
    std::vector<MeshContact> contacts;
  };
  const std::vector<MeshContact>& sphere_contacts(const Eigen::Vector3d& centre, double radius, double range,
                                                  ContactScratch& scratch) const;
  // Bins the triangles on a grid of cells no smaller than `reach` (the largest radius + range);
  // call after every motion and before querying from several threads (queries only read).
  void prepare(double reach);
  std::size_t dropped_degenerate() const { return dropped_degenerate_; }

private:
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::array<int, 3>> faces_;
  std::vector<std::vector<int>> vertex_triangles_;  // the triangles holding each vertex
  std::size_t dropped_degenerate_ = 0;
  // Calls visit(cell's triangle list) for each cell of the grid within reach of centre (reach ≤ the
  // cell size: a 2×2×2 block at most) until visit returns true; returns whether it did.
  template <class Visit>
  bool visit_cells_near(const Eigen::Vector3d& centre, double reach, Visit&& visit) const;
  // Search grid: triangles listed in every cell their bounding box touches.
  double cell_ = 0;
  Eigen::Vector3d grid_origin_ = Eigen::Vector3d::Zero();
  std::array<int, 3> grid_dims_{0, 0, 0};
  std::vector<std::vector<int>> cells_;
  bool grid_valid_ = false;
};

}  // namespace demcal::dem
