// ParaView snapshots (particles, walls, meshes as .vtp; .pvd collections) and the energy / contacts CSV series.
#include "demcal/io/vtk_output.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <tuple>

#include "demcal/core/error.hpp"
#include "vtk_arrays.hpp"

namespace demcal::io {

using core::InputError;
using dem::Vec3;

namespace {

std::ofstream open_for_writing(const std::string& path) {
  std::ofstream out(path, std::ios::binary);  // binary VTK files hold raw bytes after their XML
  if (!out) throw InputError(path, "cannot create the output file");
  return out;
}

void finish(std::ofstream& out, const std::string& path) {
  out.flush();
  if (!out) throw InputError(path, "writing the output file failed");
}

// Torque on clump b about its centre of mass from its members' contact forces and torques [N·m]
// (gravity and an external force act at the centre of mass and add none).
Vec3 body_torque(const dem::System& s, std::size_t b) {
  Vec3 t = Vec3::Zero();
  const std::size_t first = s.body_first_member(b);
  for (std::size_t i = first; i < first + s.body_member_count(b); ++i)
    t += s.torque(i) + (s.position(i) - s.body_position(b)).cross(s.force(i));
  return t;
}

constexpr const char* piece_format = "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
                           "NumberOfPolys=\"{}\">\n";

}  // namespace

void write_particles_vtp(const std::string& path, const dem::System& s, VtkFormat format) {
  std::ofstream out = open_for_writing(path);
  detail::VtkArrays a(out, format);
  const std::size_t n = s.size();
  a.open_polydata();
  out << fmt::format(piece_format, n, n, 0);
  out << "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  a.scalars<double>("radius", n, [&](std::size_t i) { return s.radius(i); });
  a.vectors("velocity", n, [&](std::size_t i) { return s.velocity(i); });
  a.vectors("angular_velocity", n, [&](std::size_t i) { return s.angular_velocity(i); });
  a.vectors("force", n, [&](std::size_t i) { return s.force(i); });
  a.scalars<std::int32_t>("material", n, [&](std::size_t i) { return s.material(i); });
  a.scalars<std::int64_t>("id", n, [&](std::size_t i) { return i; });
  a.scalars<std::int64_t>("body", n, [&](std::size_t i) { return s.body_of(i); });
  out << "      </PointData>\n      <Points>\n";
  a.vectors("position", n, [&](std::size_t i) { return s.position(i); });
  out << "      </Points>\n      <Verts>\n";
  a.scalars<std::int64_t>("connectivity", n, [](std::size_t i) { return i; });
  a.scalars<std::int64_t>("offsets", n, [](std::size_t i) { return i + 1; });
  out << "      </Verts>\n";
  a.close_polydata();
  finish(out, path);
}

void write_walls_vtp(const std::string& path, const dem::System& s, double size, VtkFormat format) {
  if (!std::isfinite(size) || size <= 0.0) throw InputError("wall_quad_size", fmt::format("value {} must be > 0", size));
  std::ofstream out = open_for_writing(path);
  const std::size_t nw = s.wall_count();
  std::vector<Vec3> corners;
  for (std::size_t k = 0; k < nw; ++k) {
    const dem::PlaneWall& w = s.wall(k);
    const Vec3 n = w.normal.normalized();
    // Any unit vector not parallel to n gives the first in-plane direction.
    const Vec3 helper = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    const Vec3 u = n.cross(helper).normalized(), v = n.cross(u);
    const double half = w.radius > 0.0 ? w.radius : 0.5 * size;
    for (const auto& [a, b] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) corners.push_back(w.point + half * (a * u + b * v));
  }
  detail::VtkArrays a(out, format);
  a.open_polydata();
  out << fmt::format(piece_format, corners.size(), 0, nw);
  out << "      <CellData Scalars=\"wall\" Vectors=\"force\">\n";
  a.scalars<std::int32_t>("wall", nw, [](std::size_t k) { return k; });
  a.vectors("force", nw, [&](std::size_t k) { return s.wall_force(k); });
  out << "      </CellData>\n      <Points>\n";
  a.vectors("position", corners.size(), [&](std::size_t i) { return corners[i]; });
  out << "      </Points>\n      <Polys>\n";
  a.scalars<std::int64_t>("connectivity", corners.size(), [](std::size_t i) { return i; });
  a.scalars<std::int64_t>("offsets", nw, [](std::size_t k) { return 4 * (k + 1); });
  out << "      </Polys>\n";
  a.close_polydata();
  finish(out, path);
}

std::vector<std::string> write_system_snapshot(const std::string& stem, const dem::System& system) {
  std::vector<std::string> written{stem + ".vtp"};
  write_particles_vtp(written.back(), system);
  if (system.mesh_count() > 0) {
    written.push_back(stem + "_meshes.vtp");
    write_meshes_vtp(written.back(), system);
  }
  return written;
}

void write_meshes_vtp(const std::string& path, const dem::System& s, VtkFormat format) {
  std::ofstream out = open_for_writing(path);
  std::vector<Vec3> points, point_velocity;
  std::vector<std::size_t> connectivity, cell_mesh;
  for (std::size_t k = 0; k < s.mesh_count(); ++k) {
    const dem::MeshWall& m = s.mesh(k);
    const std::size_t base = points.size();
    for (const Vec3& v : m.mesh.vertices()) {
      points.push_back(v);
      point_velocity.push_back(m.velocity + m.angular_velocity.cross(v - m.pivot));
    }
    for (const auto& f : m.mesh.faces()) {
      for (int c : f) connectivity.push_back(base + static_cast<std::size_t>(c));
      cell_mesh.push_back(k);
    }
  }
  std::vector<Vec3> mesh_force;
  for (std::size_t k = 0; k < s.mesh_count(); ++k) mesh_force.push_back(s.mesh_force(k));
  const std::size_t np = points.size(), nc = cell_mesh.size();
  detail::VtkArrays a(out, format);
  a.open_polydata();
  out << fmt::format(piece_format, np, 0, nc);
  out << "      <PointData Vectors=\"velocity\">\n";
  a.vectors("velocity", np, [&](std::size_t i) { return point_velocity[i]; });
  out << "      </PointData>\n      <CellData Scalars=\"mesh\" Vectors=\"mesh_force\">\n";
  a.scalars<std::int32_t>("mesh", nc, [&](std::size_t c) { return cell_mesh[c]; });
  a.vectors("mesh_force", nc, [&](std::size_t c) { return mesh_force[cell_mesh[c]]; });
  out << "      </CellData>\n      <Points>\n";
  a.vectors("position", np, [&](std::size_t i) { return points[i]; });
  out << "      </Points>\n      <Polys>\n";
  a.scalars<std::int64_t>("connectivity", connectivity.size(), [&](std::size_t i) { return connectivity[i]; });
  a.scalars<std::int64_t>("offsets", nc, [](std::size_t c) { return 3 * (c + 1); });
  out << "      </Polys>\n";
  a.close_polydata();
  finish(out, path);
}

PvdCollection::PvdCollection(std::string path) : path_(std::move(path)) { write(); }

void PvdCollection::add(double time, const std::string& file) {
  entries_.emplace_back(time, file);
  write();
}

void PvdCollection::write() const {
  std::ofstream out = open_for_writing(path_);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
         "  <Collection>\n";
  for (const auto& [t, file] : entries_)
    out << fmt::format("    <DataSet timestep=\"{:.17g}\" group=\"\" part=\"0\" file=\"{}\"/>\n", t, file);
  out << "  </Collection>\n</VTKFile>\n";
  finish(out, path_);
}

EnergyCsv::EnergyCsv(const std::string& path, std::vector<std::size_t> tracked, const dem::System& s,
                     std::vector<std::size_t> tracked_bodies)
    : out_(open_for_writing(path)), tracked_(std::move(tracked)), tracked_bodies_(std::move(tracked_bodies)) {
  for (std::size_t k = 0; k < tracked_.size(); ++k)
    if (tracked_[k] >= s.size())
      throw InputError(fmt::format("tracked_particles[{}]", k),
                       fmt::format("index {} must be < {} (particles in the system)", tracked_[k], s.size()));
  for (std::size_t k = 0; k < tracked_bodies_.size(); ++k)
    if (tracked_bodies_[k] >= s.body_count())
      throw InputError(fmt::format("tracked_clumps[{}]", k),
                       fmt::format("index {} must be < {} (clumps in the system)", tracked_bodies_[k], s.body_count()));
  out_ << "time,particles,kinetic,rotational,gravitational,elastic,contacts";
  for (std::size_t i : tracked_)
    out_ << fmt::format(",p{0}_x,p{0}_y,p{0}_z,p{0}_vx,p{0}_vy,p{0}_vz,p{0}_wx,p{0}_wy,p{0}_wz,p{0}_fx,p{0}_fy,p{0}_fz", i);
  for (std::size_t b : tracked_bodies_)
    out_ << fmt::format(",c{0}_x,c{0}_y,c{0}_z,c{0}_vx,c{0}_vy,c{0}_vz,c{0}_wx,c{0}_wy,c{0}_wz,c{0}_fx,c{0}_fy,c{0}_fz"
                        ",c{0}_tx,c{0}_ty,c{0}_tz",
                        b);
  out_ << "\n";
}

void EnergyCsv::write_row(const dem::System& s) {
  out_ << fmt::format("{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{}", s.time(), s.size(), s.kinetic_energy(),
                      s.rotational_energy(), s.gravitational_energy(), s.elastic_energy(), s.contact_count());
  const auto vec = [&](const Vec3& a) { out_ << fmt::format(",{:.9g},{:.9g},{:.9g}", a.x(), a.y(), a.z()); };
  for (std::size_t i : tracked_) {
    const Vec3& x = s.position(i);
    out_ << fmt::format(",{:.12g},{:.12g},{:.12g}", x.x(), x.y(), x.z());
    vec(s.velocity(i));
    vec(s.angular_velocity(i));
    vec(s.force(i) + s.mass(i) * s.gravity() + s.external_force(i));
  }
  for (std::size_t b : tracked_bodies_) {
    const Vec3& x = s.body_position(b);
    out_ << fmt::format(",{:.12g},{:.12g},{:.12g}", x.x(), x.y(), x.z());
    vec(s.body_velocity(b));
    vec(s.body_angular_velocity(b));
    vec(s.body_force(b) + s.body_mass(b) * s.gravity() + s.body_external_force(b));
    vec(body_torque(s, b));
  }
  out_ << "\n";
  out_.flush();
}

ContactsCsv::ContactsCsv(const std::string& path, const dem::System& s)
    : out_(open_for_writing(path)), walls_(s.wall_count()), meshes_(s.mesh_count()) {
  out_ << "time,contacts";
  for (std::size_t k = 0; k < walls_; ++k) out_ << fmt::format(",wall{0}_fx,wall{0}_fy,wall{0}_fz", k);
  for (std::size_t k = 0; k < meshes_; ++k) out_ << fmt::format(",mesh{0}_fx,mesh{0}_fy,mesh{0}_fz", k);
  out_ << "\n";
}

void ContactsCsv::write_row(const dem::System& s) {
  out_ << fmt::format("{:.9g},{}", s.time(), s.contact_count());
  for (std::size_t k = 0; k < walls_; ++k) {
    const Vec3 f = s.wall_force(k);
    out_ << fmt::format(",{:.9g},{:.9g},{:.9g}", f.x(), f.y(), f.z());
  }
  for (std::size_t k = 0; k < meshes_; ++k) {
    const Vec3 f = s.mesh_force(k);
    out_ << fmt::format(",{:.9g},{:.9g},{:.9g}", f.x(), f.y(), f.z());
  }
  out_ << "\n";
  out_.flush();
}

ContactPairsCsv::ContactPairsCsv(const std::string& path) : out_(open_for_writing(path)) {
  out_ << "time,particle,other,overlap,fn_x,fn_y,fn_z,ft_x,ft_y,ft_z,contact_radius\n";
}

void ContactPairsCsv::write_row(const dem::System& s) {
  using With = dem::ContactRecord::With;
  std::vector<dem::ContactRecord> contacts;
  contacts.reserve(s.contact_count());
  s.for_each_contact([&](const dem::ContactRecord& c) {
    dem::ContactRecord r = c;
    if (r.with == With::particle && r.other < r.i) {  // the same contact seen from the other particle
      std::swap(r.i, r.other);
      r.normal = -r.normal;
      r.normal_force = -r.normal_force;
      r.tangential_force = -r.tangential_force;
    }
    contacts.push_back(r);
  });
  // Storage order changes when the system renumbers its particles; the file should not.
  std::sort(contacts.begin(), contacts.end(), [](const dem::ContactRecord& a, const dem::ContactRecord& b) {
    return std::tuple(a.i, a.with, a.other, a.triangle) < std::tuple(b.i, b.with, b.other, b.triangle);
  });
  for (const dem::ContactRecord& c : contacts) {
    const std::string other = c.with == With::particle ? fmt::format("{}", c.other)
                              : c.with == With::wall   ? fmt::format("wall:{}", c.other)
                                                       : fmt::format("mesh:{}", c.other);
    const Vec3 &fn = c.normal_force, &ft = c.tangential_force;
    out_ << fmt::format("{:.9g},{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", s.time(), c.i, other,
                        c.overlap, fn.x(), fn.y(), fn.z(), ft.x(), ft.y(), ft.z(), c.contact_radius);
  }
  out_.flush();
}

}  // namespace demcal::io
