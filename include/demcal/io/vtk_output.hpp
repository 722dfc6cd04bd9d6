// Snapshots of a dem::System for ParaView (XML VTK PolyData .vtp + a .pvd time collection) and CSV
// time series (energies, contact count, tracked particles and clumps, wall and mesh forces). No
// equation: output only.
//
// Particles are written as vertices with point data radius [m], velocity [m/s], angular_velocity
// [rad/s], force [N], material (index), id (particle index) and body (clump index, −1 for a free
// sphere): in ParaView, a Glyph filter with "Sphere", scale array "radius" and scale factor 2 draws
// them at their true size.
#pragma once
#include <cstddef>
#include <fstream>
#include <string>
#include <vector>

#include "demcal/dem/system.hpp"

namespace demcal::io {

// How the DataArrays are stored: ascii (text, 17 significant digits: exact on reading back) or
// binary (raw little-endian values in an <AppendedData encoding="raw"> section, header_type UInt64,
// bit-exact and several times faster to write and read).
enum class VtkFormat { ascii, binary };

// XML PolyData of every particle of `system` (one vertex per particle).
void write_particles_vtp(const std::string& path, const dem::System& system, VtkFormat format = VtkFormat::binary);

// XML PolyData of the system's plane walls, each drawn as a square of side `size` [m] centred
// on the wall's point (a disc wall as the square around its disc), with cell data wall (index) and
// force [N] (exerted by the particles on the wall).
void write_walls_vtp(const std::string& path, const dem::System& system, double size,
                     VtkFormat format = VtkFormat::binary);

// XML PolyData of the system's triangle meshes at their current position: every mesh's
// vertices and triangles, with point data velocity [m/s] (of the rigid motion at the vertex) and
// cell data mesh (index) and mesh_force [N] (the total force of the particles on that mesh,
// repeated on each of its triangles).
void write_meshes_vtp(const std::string& path, const dem::System& system, VtkFormat format = VtkFormat::binary);

// One state of a system for ParaView: <stem>.vtp (its particles) and, when it has meshes,
// <stem>_meshes.vtp; returns the paths written (lab::SnapshotWriter's form).
std::vector<std::string> write_system_snapshot(const std::string& stem, const dem::System& system);

// A ParaView .pvd collection: one DataSet entry per snapshot with its simulated time. The file is
// rewritten on every add(), so a run stopped part way still leaves a readable collection.
class PvdCollection {
public:
  explicit PvdCollection(std::string path);
  // `file` is written as given: relative to the .pvd's directory.
  void add(double time, const std::string& file);
  const std::string& path() const { return path_; }

private:
  void write() const;
  std::string path_;
  std::vector<std::pair<double, std::string>> entries_;
};

// energy.csv: time [s], particles, kinetic, rotational, gravitational, elastic [J], contacts, then
// for each tracked particle i: p<i>_x, p<i>_y, p<i>_z [m], p<i>_vx, p<i>_vy, p<i>_vz [m/s],
// p<i>_wx, p<i>_wy, p<i>_wz [rad/s], p<i>_fx, p<i>_fy, p<i>_fz [N], then for each tracked body
// (clump) b: c<b>_x, c<b>_y, c<b>_z (centre of mass) [m], c<b>_vx, c<b>_vy, c<b>_vz [m/s], c<b>_wx,
// c<b>_wy, c<b>_wz [rad/s], c<b>_fx, c<b>_fy, c<b>_fz [N], c<b>_tx, c<b>_ty, c<b>_tz [N·m].
// The forces are totals: contacts + gravity m·g + the external force (set_external_force), so a
// free fall shows m·g and a body at rest 0; the clump torque is about its centre of mass.
class EnergyCsv {
public:
  // Throws core::InputError naming the path if it cannot be created, or a tracked particle or body
  // index that the system does not hold.
  EnergyCsv(const std::string& path, std::vector<std::size_t> tracked, const dem::System& system,
            std::vector<std::size_t> tracked_bodies = {});
  void write_row(const dem::System& system);

private:
  std::ofstream out_;
  std::vector<std::size_t> tracked_, tracked_bodies_;
};

// contacts.csv: time [s], contacts, then for each wall k: wall<k>_fx, wall<k>_fy, wall<k>_fz [N],
// then for each mesh k: mesh<k>_fx, mesh<k>_fy, mesh<k>_fz [N] (forces of the particles on them).
class ContactsCsv {
public:
  ContactsCsv(const std::string& path, const dem::System& system);
  void write_row(const dem::System& system);

private:
  std::ofstream out_;
  std::size_t walls_ = 0, meshes_ = 0;
};

// contact_pairs.csv: one row per contact at each output time: time [s], particle, other (a particle
// index, "wall:k" or "mesh:k"), overlap δ [m], fn_x, fn_y, fn_z (normal force) and ft_x, ft_y, ft_z
// (tangential force) on `particle` [N], contact_radius a [m] (System::for_each_contact). A particle
// pair is written lower index first; rows are sorted by particle, then other.
class ContactPairsCsv {
public:
  explicit ContactPairsCsv(const std::string& path);
  void write_row(const dem::System& system);  // every contact of the last force evaluation

private:
  std::ofstream out_;
};

}  // namespace demcal::io
