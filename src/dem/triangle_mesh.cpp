#include "demcal/dem/triangle_mesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <sstream>

#include "demcal/core/error.hpp"
#include "demcal/core/input_file.hpp"

namespace demcal::dem {

using Eigen::Vector3d;
using core::InputError;

ClosestPoint closest_point_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  // Regions of the plane by the signs of the projections on the edges (barycentric Voronoi regions).
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {a, MeshFeature::vertex, 0};
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {b, MeshFeature::vertex, 1};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return {a + d1 / (d1 - d3) * ab, MeshFeature::edge, 0};
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {c, MeshFeature::vertex, 2};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return {a + d2 / (d2 - d6) * ac, MeshFeature::edge, 2};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return {b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b), MeshFeature::edge, 1};
  const double denom = 1.0 / (va + vb + vc);
  return {a + ab * (vb * denom) + ac * (vc * denom), MeshFeature::face, 0};
}

TriangleMesh::TriangleMesh(const std::vector<std::array<Vector3d, 3>>& triangles, double weld_tolerance) {
  if (triangles.empty()) throw InputError("mesh", "has no triangles");
  Vector3d lo = Vector3d::Constant(INFINITY), hi = Vector3d::Constant(-INFINITY);
  for (const auto& t : triangles)
    for (const auto& v : t) {
      if (!v.allFinite()) throw InputError("mesh", "a vertex coordinate is not finite");
      lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    }
  const double tol = std::max(weld_tolerance * (hi - lo).norm(), 1e-300);
  std::map<std::array<long long, 3>, int> index;
  const auto weld = [&](const Vector3d& v) {
    const std::array<long long, 3> key{std::llround((v.x() - lo.x()) / tol), std::llround((v.y() - lo.y()) / tol),
                                       std::llround((v.z() - lo.z()) / tol)};
    // A vertex within tol may round into a neighbouring key: look there too.
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = index.find({key[0] + dx, key[1] + dy, key[2] + dz});
          if (it != index.end() && (vertices_[it->second] - v).norm() <= tol) return it->second;
        }
    const int id = static_cast<int>(vertices_.size());
    vertices_.push_back(v);
    index[key] = id;
    return id;
  };
  for (const auto& t : triangles) {
    const std::array<int, 3> f{weld(t[0]), weld(t[1]), weld(t[2])};
    const double twice_area = (t[1] - t[0]).cross(t[2] - t[0]).norm();
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2] || twice_area <= tol * tol) {
      ++dropped_degenerate_;
      continue;
    }
    faces_.push_back(f);
  }
  if (faces_.empty()) throw InputError("mesh", "every triangle is degenerate (zero area)");
  vertex_triangles_.assign(vertices_.size(), {});
  for (std::size_t t = 0; t < faces_.size(); ++t)
    for (int v : faces_[t]) vertex_triangles_[static_cast<std::size_t>(v)].push_back(static_cast<int>(t));
}

TriangleMesh TriangleMesh::read_stl(const std::string& path, double scale) {
  std::ifstream in = core::open_input_file(path, path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!(scale > 0) || !std::isfinite(scale)) throw InputError(path, "the STL scale must be a positive number");
  std::vector<std::array<Vector3d, 3>> tris;
  bool binary = false;
  if (bytes.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    binary = bytes.size() == 84 + 50ull * n;
  }
  if (binary) {
    std::uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    for (std::uint32_t t = 0; t < n; ++t) {
      std::array<Vector3d, 3> tri;
      for (int v = 0; v < 3; ++v) {
        float xyz[3];
        std::memcpy(xyz, bytes.data() + 84 + 50ull * t + 12 + 12 * v, 12);
        tri[v] = Vector3d(xyz[0], xyz[1], xyz[2]) * scale;
      }
      tris.push_back(tri);
    }
  } else {
    if (bytes.compare(0, 5, "solid") != 0)
      throw InputError(path, fmt::format("is neither binary STL (size {} is not 84 + 50 n) nor ASCII STL (no 'solid')", bytes.size()));
    std::istringstream ss(bytes);
    std::string word;
    std::vector<Vector3d> verts;
    while (ss >> word)
      if (word == "vertex") {
        Vector3d v;
        if (!(ss >> v.x() >> v.y() >> v.z()))
          throw InputError(path, fmt::format("vertex {} has no three numbers", verts.size() + 1));
        verts.push_back(v * scale);
      }
    if (verts.empty() || verts.size() % 3 != 0)
      throw InputError(path, fmt::format("holds {} vertices; an ASCII STL needs three per facet", verts.size()));
    for (std::size_t i = 0; i < verts.size(); i += 3) tris.push_back({verts[i], verts[i + 1], verts[i + 2]});
  }
  try {
    return TriangleMesh(tris);
  } catch (const InputError& e) {
    throw InputError(path, e.what());
  }
}

void TriangleMesh::write_stl_ascii(const std::string& path, const std::string& name) const {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot open the file for writing");
  out << "solid " << name << "\n";
  for (std::size_t t = 0; t < faces_.size(); ++t) {
    const Vector3d n = face_normal(t);
    out << fmt::format("  facet normal {:.9g} {:.9g} {:.9g}\n    outer loop\n", n.x(), n.y(), n.z());
    for (int v : faces_[t]) out << fmt::format("      vertex {:.17g} {:.17g} {:.17g}\n", vertices_[v].x(), vertices_[v].y(), vertices_[v].z());
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid " << name << "\n";
}

void TriangleMesh::write_stl_binary(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path, "cannot open the file for writing");
  char header[80] = "demcal binary STL";
  out.write(header, 80);
  const auto n = static_cast<std::uint32_t>(faces_.size());
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (std::size_t t = 0; t < faces_.size(); ++t) {
    const Vector3d nrm = face_normal(t);
    float rec[12] = {float(nrm.x()), float(nrm.y()), float(nrm.z())};
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) rec[3 + 3 * v + k] = static_cast<float>(vertices_[faces_[t][v]][k]);
    out.write(reinterpret_cast<const char*>(rec), 48);
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

std::array<Vector3d, 3> TriangleMesh::triangle(std::size_t t) const {
  const auto& f = faces_.at(t);
  return {vertices_[f[0]], vertices_[f[1]], vertices_[f[2]]};
}

Vector3d TriangleMesh::face_normal(std::size_t t) const {
  const auto tr = triangle(t);
  return (tr[1] - tr[0]).cross(tr[2] - tr[0]).normalized();
}

double TriangleMesh::area() const {
  double a = 0;
  for (std::size_t t = 0; t < faces_.size(); ++t) {
    const auto tr = triangle(t);
    a += 0.5 * (tr[1] - tr[0]).cross(tr[2] - tr[0]).norm();
  }
  return a;
}

void TriangleMesh::translate(const Vector3d& d) {
  for (auto& v : vertices_) v += d;
  grid_valid_ = false;
}

void TriangleMesh::rotate(const Vector3d& origin, const Vector3d& axis, double angle) {
  if (!(axis.norm() > 0)) throw InputError("mesh rotation axis", "must be a non-zero vector");
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  for (auto& v : vertices_) v = origin + r * (v - origin);
  grid_valid_ = false;
}

void TriangleMesh::prepare(double reach) {
  if (!(reach > 0)) throw InputError("mesh search reach", "must be positive");
  Vector3d lo = Vector3d::Constant(INFINITY), hi = Vector3d::Constant(-INFINITY);
  for (const auto& v : vertices_) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  cell_ = reach;
  grid_origin_ = lo - Vector3d::Constant(reach);
  for (int k = 0; k < 3; ++k)
    grid_dims_[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo[k] + 2 * reach) / cell_)));
  const long long total = 1LL * grid_dims_[0] * grid_dims_[1] * grid_dims_[2];
  if (total > 50'000'000) {  // a tiny reach on a huge mesh: fall back to testing every triangle
    grid_valid_ = false;
    cells_.clear();
    return;
  }
  cells_.assign(static_cast<std::size_t>(total), {});
  for (std::size_t t = 0; t < faces_.size(); ++t) {
    const auto tr = triangle(t);
    const Vector3d tlo = tr[0].cwiseMin(tr[1]).cwiseMin(tr[2]), thi = tr[0].cwiseMax(tr[1]).cwiseMax(tr[2]);
    std::array<int, 3> a{}, b{};
    for (int k = 0; k < 3; ++k) {
      a[k] = std::clamp(static_cast<int>((tlo[k] - grid_origin_[k]) / cell_), 0, grid_dims_[k] - 1);
      b[k] = std::clamp(static_cast<int>((thi[k] - grid_origin_[k]) / cell_), 0, grid_dims_[k] - 1);
    }
    for (int i = a[0]; i <= b[0]; ++i)
      for (int j = a[1]; j <= b[1]; ++j)
        for (int l = a[2]; l <= b[2]; ++l)
          cells_[(static_cast<std::size_t>(i) * grid_dims_[1] + j) * grid_dims_[2] + l].push_back(static_cast<int>(t));
  }
  grid_valid_ = true;
}

template <class Visit>
bool TriangleMesh::visit_cells_near(const Vector3d& centre, double reach, Visit&& visit) const {
  std::array<int, 3> a{}, b{};
  for (int k = 0; k < 3; ++k) {
    a[k] = std::clamp(static_cast<int>(std::floor((centre[k] - reach - grid_origin_[k]) / cell_)), 0, grid_dims_[k] - 1);
    b[k] = std::clamp(static_cast<int>(std::floor((centre[k] + reach - grid_origin_[k]) / cell_)), 0, grid_dims_[k] - 1);
  }
  for (int i = a[0]; i <= b[0]; ++i)
    for (int j = a[1]; j <= b[1]; ++j)
      for (int l = a[2]; l <= b[2]; ++l)
        if (visit(cells_[(static_cast<std::size_t>(i) * grid_dims_[1] + j) * grid_dims_[2] + l])) return true;
  return false;
}

bool TriangleMesh::any_within(const Vector3d& centre, double distance) const {
  auto near = [&](int t) {
    const auto& f = faces_[t];
    const ClosestPoint cp = closest_point_on_triangle(centre, vertices_[f[0]], vertices_[f[1]], vertices_[f[2]]);
    return (centre - cp.point).squaredNorm() < distance * distance;
  };
  if (!(grid_valid_ && distance <= cell_)) {
    for (std::size_t t = 0; t < faces_.size(); ++t)
      if (near(static_cast<int>(t))) return true;
    return false;
  }
  return visit_cells_near(centre, distance, [&](const std::vector<int>& cell) {
    return std::any_of(cell.begin(), cell.end(), near);
  });
}

std::vector<MeshContact> TriangleMesh::sphere_contacts(const Vector3d& centre, double radius, double range) const {
  ContactScratch scratch;
  return sphere_contacts(centre, radius, range, scratch);
}

const std::vector<MeshContact>& TriangleMesh::sphere_contacts(const Vector3d& centre, double radius, double range,
                                                              ContactScratch& scratch) const {
  const double reach = radius + range;
  std::vector<int>& candidates = scratch.triangles;
  candidates.clear();
  if (grid_valid_ && reach <= cell_) {
    // The sphere's reach fits in one cell, so the 2×2×2 block of cells around it holds every triangle it can touch.
    visit_cells_near(centre, reach, [&](const std::vector<int>& cell) {
      candidates.insert(candidates.end(), cell.begin(), cell.end());
      return false;
    });
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  } else {
    candidates.resize(faces_.size());
    for (std::size_t t = 0; t < faces_.size(); ++t) candidates[t] = static_cast<int>(t);
  }

  using Raw = ContactScratch::Candidate;
  std::vector<Raw>& raw = scratch.candidates;
  raw.clear();
  for (int t : candidates) {
    const auto& f = faces_[t];
    const ClosestPoint cp = closest_point_on_triangle(centre, vertices_[f[0]], vertices_[f[1]], vertices_[f[2]]);
    const double d = (centre - cp.point).norm();
    if (d < reach && d > 0) raw.push_back({t, cp, d});
  }
  // An edge or vertex point p of triangle T lies on every triangle N sharing that edge or vertex, so
  // N's closest point q is p (the same contact) or a nearer one. T is dropped when a sharing N has
  // another q, or the same and is listed first; any triangle is dropped when one listed before it
  // reports the same point (at a shared point the triangles call it face, edge or vertex by
  // round-off). Points are compared, not distances: near a vertex the distances differ only at
  // second order in the offset. This leaves one contact on a flat or convex patch, the nearest point
  // of the surface, and keeps the faces of a concave corner, which share no point.
  const double same = 1e-9 * reach;
  const auto closest_of = [&](int tri) -> const Raw* {
    for (const auto& r : raw)
      if (r.triangle == tri) return &r;
    return nullptr;
  };
  const auto shadowed = [&](const Raw& r) {
    for (const auto& o : raw)
      if (o.triangle < r.triangle && (o.closest.point - r.closest.point).norm() <= same) return true;
    if (r.closest.feature == MeshFeature::face) return false;
    const auto& f = faces_[r.triangle];
    const int u = f[r.closest.local_index];
    const int v = r.closest.feature == MeshFeature::edge ? f[(r.closest.local_index + 1) % 3] : u;
    for (int n : vertex_triangles_[static_cast<std::size_t>(u)]) {
      const auto& g = faces_[n];
      if (n == r.triangle || (v != u && std::find(g.begin(), g.end(), v) == g.end())) continue;  // not sharing the edge
      const Raw* o = closest_of(n);
      if (o && (o->closest.point - r.closest.point).norm() > same) return true;
    }
    return false;
  };
  std::vector<MeshContact>& out = scratch.contacts;
  out.clear();
  for (const auto& r : raw)
    if (!shadowed(r)) out.push_back({r.triangle, r.closest.feature, r.closest.point, (centre - r.closest.point) / r.distance, r.distance});
  return out;
}

}  // namespace demcal::dem
