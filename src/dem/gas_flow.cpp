#include "demcal/dem/gas_flow.hpp"

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <string>

#include "demcal/core/error.hpp"
#include "demcal/dem/system.hpp"

namespace demcal::dem {

using core::InputError;

namespace {
constexpr const char* axis_name[3] = {"x", "y", "z"};
constexpr const char* face_name[6] = {"x_low", "x_high", "y_low", "y_high", "z_low", "z_high"};
int wrap(int i, int n) { return ((i % n) + n) % n; }
}  // namespace

const char* keyword(GasBoundaryKind kind) {
  switch (kind) {
    case GasBoundaryKind::wall: return "wall";
    case GasBoundaryKind::inlet: return "inlet";
    case GasBoundaryKind::outlet: return "outlet";
    case GasBoundaryKind::periodic: return "periodic";
  }
  return "?";
}

GasFlow::GasFlow(const GasGrid& grid, GasFlowOptions options) : grid_(grid), options_(std::move(options)) {
  if (!(std::isfinite(grid.cell_size) && grid.cell_size > 0.0))
    throw InputError("gas.grid.cell_size", fmt::format("must be a positive length [m], got {}", grid.cell_size));
  if (!grid.origin.allFinite()) throw InputError("gas.grid.origin", "must be finite");
  long long total = 1;
  for (int a = 0; a < 3; ++a) {
    core::require_in_range(fmt::format("gas.grid.cells[{}]", a), static_cast<long long>(grid.cells[a]), 1LL, 1LL << 20);
    total *= grid.cells[a];
  }
  if (total > (1LL << 30)) throw InputError("gas.grid.cells", fmt::format("{} cells exceed the limit 2^30", total));
  core::require_in_range("gas.density", options_.density, 1e-6, 1e4);
  core::require_in_range("gas.viscosity", options_.viscosity, 1e-10, 1e3);
  core::require_in_range("gas.eddy_viscosity", options_.eddy_viscosity, 0.0, 1e3);
  if (!(options_.min_voidage > 0.0 && options_.min_voidage < 1.0))
    throw InputError("gas.min_voidage", fmt::format("must lie in (0, 1), got {}", options_.min_voidage));
  if (!(options_.cfl > 0.0 && options_.cfl <= 1.0))
    throw InputError("gas.cfl", fmt::format("must lie in (0, 1], got {}", options_.cfl));
  if (!(std::isfinite(options_.max_time_step) && options_.max_time_step > 0.0))
    throw InputError("gas.max_time_step", fmt::format("must be a positive time [s], got {}", options_.max_time_step));
  core::require_in_range("gas.pressure_tolerance", options_.pressure_tolerance, 1e-15, 1e-2);
  core::require_in_range("gas.pressure_max_iterations", static_cast<long long>(options_.pressure_max_iterations), 1LL, 1LL << 30);
  if (turbulent()) {
    core::require_in_range("gas.turbulence.inlet_intensity", options_.turbulence.inlet_intensity, 1e-4, 1.0);
    core::require_in_range("gas.turbulence.inlet_length_scale", options_.turbulence.inlet_length_scale, 0.0, 1e3);
    if (options_.eddy_viscosity != 0.0)
      throw InputError("gas.eddy_viscosity", fmt::format("must be 0 with k–ε (μ_t comes from k and ε), got {} Pa·s", options_.eddy_viscosity));
  }
  set_body_force(options_.body_force);

  const auto n = static_cast<std::size_t>(total);
  solid_.assign(n, 0);
  voidage_.assign(n, 1.0);
  previous_voidage_.assign(n, 1.0);
  pressure_.assign(n, 0.0);
  exchange_k_.assign(n, 0.0);
  mu_eff_.assign(n, options_.viscosity + options_.eddy_viscosity);
  mu_wall_ = mu_eff_;
  max_mu_eff_ = mu_eff_[0];
  wall_sides_.assign(n, 0);
  for (int a = 0; a < 3; ++a) {
    exchange_ku_[a].assign(n, 0.0);
    std::size_t nf = 1;
    for (int b = 0; b < 3; ++b) nf *= static_cast<std::size_t>(grid_.cells[b] + (a == b ? 1 : 0));
    u_[a].assign(nf, 0.0);
    u_star_[a].assign(nf, 0.0);
    face_a_[a].assign(nf, 0.0);
    u_mean_[a].assign(nf, 0.0);
    face_type_[a].assign(nf, FaceType::wall);
  }
}

void GasFlow::set_boundary(BoxFace face, GasBoundary boundary) {
  const int id = static_cast<int>(face);
  const std::string field = fmt::format("gas.boundary.{}", face_name[id]);
  if (id < 0 || id > 5) throw InputError("gas.boundary", "face must be one of x_low ... z_high");
  if (boundary.kind == GasBoundaryKind::periodic) {
    set_periodic(id / 2);
    return;
  }
  if (periodic_[id / 2])
    throw InputError(field, fmt::format("axis {} is periodic; a {} face needs a non-periodic axis", axis_name[id / 2], keyword(boundary.kind)));
  if (!boundary.velocity.allFinite()) throw InputError(field + ".velocity", "must be finite");
  boundary_[id] = std::move(boundary);
  classified_ = false;
}

void GasFlow::set_periodic(int axis) {
  core::require_in_range("gas.periodic.axis", static_cast<long long>(axis), 0LL, 2LL);
  periodic_[axis] = true;
  boundary_[2 * axis] = GasBoundary{GasBoundaryKind::periodic, Vec3::Zero(), {}};
  boundary_[2 * axis + 1] = boundary_[2 * axis];
  classified_ = false;
}

void GasFlow::mark_solid(const std::function<bool(const Vec3&)>& inside) {
  if (!inside) throw InputError("gas.solid", "the predicate is empty");
  for (std::size_t c = 0; c < solid_.size(); ++c)
    if (inside(cell_centre(c))) solid_[c] = 1;
  classified_ = false;
}

void GasFlow::set_body_force(const Vec3& f) {
  if (!f.allFinite()) throw InputError("gas.body_force", "must be finite [N/m³]");
  options_.body_force = f;
}

std::size_t GasFlow::cell_index(int i, int j, int k) const {
  return static_cast<std::size_t>(i) + static_cast<std::size_t>(grid_.cells[0]) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(grid_.cells[1]) * static_cast<std::size_t>(k));
}

std::array<int, 3> GasFlow::cell_coordinates(std::size_t c) const {
  const auto nx = static_cast<std::size_t>(grid_.cells[0]), ny = static_cast<std::size_t>(grid_.cells[1]);
  return {static_cast<int>(c % nx), static_cast<int>((c / nx) % ny), static_cast<int>(c / (nx * ny))};
}

Vec3 GasFlow::cell_centre(std::size_t c) const {
  const auto ijk = cell_coordinates(c);
  return grid_.origin + grid_.cell_size * Vec3(ijk[0] + 0.5, ijk[1] + 0.5, ijk[2] + 0.5);
}

long GasFlow::cell_of(const Vec3& x) const {
  std::array<int, 3> ijk{};
  for (int a = 0; a < 3; ++a) {
    const double s = (x[a] - grid_.origin[a]) / grid_.cell_size;
    if (!std::isfinite(s)) return -1;
    int i = static_cast<int>(std::floor(s));
    if (periodic_[a]) i = wrap(i, grid_.cells[a]);
    else if (i < 0 || i >= grid_.cells[a]) return -1;
    ijk[a] = i;
  }
  return static_cast<long>(cell_index(ijk[0], ijk[1], ijk[2]));
}

CellStencil GasFlow::stencil(const Vec3& x) const {
  CellStencil st;
  std::array<std::array<int, 2>, 3> idx{};
  std::array<std::array<double, 2>, 3> w{};
  for (int a = 0; a < 3; ++a) {
    const int n = grid_.cells[a];
    const double rel = (x[a] - grid_.origin[a]) / grid_.cell_size;
    if (!std::isfinite(rel)) return st;
    if (!periodic_[a] && (rel < 0.0 || rel > n)) return st;
    const double s = rel - 0.5;
    const int i0 = static_cast<int>(std::floor(s));
    const double t = s - i0;
    if (periodic_[a]) {
      idx[a] = {wrap(i0, n), wrap(i0 + 1, n)};
    } else {
      // Within half a cell of a box face only the boundary layer of centres is there.
      idx[a] = {std::clamp(i0, 0, n - 1), std::clamp(i0 + 1, 0, n - 1)};
    }
    w[a] = {1.0 - t, t};
  }
  double sum = 0.0;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        const double wt = w[0][i] * w[1][j] * w[2][k];
        if (wt <= 0.0) continue;
        const std::size_t c = cell_index(idx[0][i], idx[1][j], idx[2][k]);
        if (solid_[c]) continue;
        int e = 0;  // clamped or wrapped stencils can name a cell twice: merge
        while (e < st.count && st.entries[e].cell != c) ++e;
        if (e == st.count) st.entries[st.count++] = CellWeight{c, 0.0};
        st.entries[e].weight += wt;
        sum += wt;
      }
  if (sum <= 0.0) {
    st.count = 0;
    return st;
  }
  for (int e = 0; e < st.count; ++e) st.entries[e].weight /= sum;
  return st;
}

std::size_t GasFlow::face_index(int axis, const std::array<int, 3>& idx) const {
  std::array<std::size_t, 3> n{};
  for (int b = 0; b < 3; ++b) n[b] = static_cast<std::size_t>(grid_.cells[b] + (b == axis ? 1 : 0));
  return static_cast<std::size_t>(idx[0]) + n[0] * (static_cast<std::size_t>(idx[1]) + n[1] * static_cast<std::size_t>(idx[2]));
}

long GasFlow::neighbour_cell(std::size_t c, int axis, int side) const {
  auto ijk = cell_coordinates(c);
  ijk[axis] += side;
  if (ijk[axis] < 0 || ijk[axis] >= grid_.cells[axis]) {
    if (!periodic_[axis]) return -1;
    ijk[axis] = wrap(ijk[axis], grid_.cells[axis]);
  }
  return static_cast<long>(cell_index(ijk[0], ijk[1], ijk[2]));
}

std::size_t GasFlow::cell_face(std::size_t c, int axis, int side) const {
  auto ijk = cell_coordinates(c);
  if (side > 0) ijk[axis] += 1;
  if (periodic_[axis] && ijk[axis] == grid_.cells[axis]) ijk[axis] = 0;
  return face_index(axis, ijk);
}

void GasFlow::require_classified() {
  if (!classified_) classify_faces();
}

void GasFlow::classify_faces() {
  has_outlet_ = false;
  for (int a = 0; a < 3; ++a) {
    const int na = grid_.cells[a];
    for_each_face(a, [&](const std::array<int, 3>& idx, std::size_t f) {
      FaceType type = FaceType::closed;
      double value = 0.0;
      if (periodic_[a] && idx[a] == na) {
        type = FaceType::image;
      } else {
        std::array<int, 3> lo = idx, hi = idx;
        lo[a] -= 1;
        long low = -1, high = -1;
        if (lo[a] >= 0) low = static_cast<long>(cell_index(lo[0], lo[1], lo[2]));
        else if (periodic_[a]) low = static_cast<long>(cell_index(a == 0 ? na - 1 : lo[0], a == 1 ? na - 1 : lo[1], a == 2 ? na - 1 : lo[2]));
        if (hi[a] < na) high = static_cast<long>(cell_index(hi[0], hi[1], hi[2]));
        if (low >= 0 && high >= 0) {
          const bool fl = !solid_[low], fh = !solid_[high];
          type = fl && fh ? FaceType::free : (fl || fh ? FaceType::wall : FaceType::closed);
        } else {
          const long inside = low >= 0 ? low : high;
          if (!solid_[inside]) {
            const GasBoundary& bc = boundary_[2 * a + (high < 0 ? 1 : 0)];
            Vec3 centre = grid_.origin;
            for (int b = 0; b < 3; ++b) centre[b] += grid_.cell_size * (b == a ? idx[b] : idx[b] + 0.5);
            switch (bc.kind) {
              case GasBoundaryKind::inlet:
                if (!bc.region || bc.region(centre)) {
                  type = FaceType::inlet;
                  value = bc.velocity[a];
                } else {
                  type = FaceType::wall;
                }
                break;
              case GasBoundaryKind::outlet: type = FaceType::outlet; has_outlet_ = true; break;
              default: type = FaceType::wall; break;
            }
          }
        }
      }
      face_type_[a][f] = type;
      if (type == FaceType::wall || type == FaceType::closed || type == FaceType::inlet) u_[a][f] = value;
    });
  }
  for (std::size_t c = 0; c < solid_.size(); ++c) {
    if (solid_[c]) voidage_[c] = previous_voidage_[c] = 1.0;
    wall_sides_[c] = 0;
    if (solid_[c]) continue;
    for (int a = 0; a < 3; ++a)
      for (int side : {-1, 1})
        if (face_type_[a][cell_face(c, a, side)] == FaceType::wall) wall_sides_[c] |= static_cast<unsigned char>(1u << (2 * a + (side > 0)));
  }
  classified_ = true;
  pressure_solver_.reset();
  if (turbulent()) initialise_turbulence();
}

double GasFlow::face_voidage(int axis, std::size_t f) const {
  // The face's cells: from the face's coordinates.
  const std::array<int, 3> n{grid_.cells[0] + (axis == 0), grid_.cells[1] + (axis == 1), grid_.cells[2] + (axis == 2)};
  std::array<int, 3> idx{static_cast<int>(f % n[0]), static_cast<int>((f / n[0]) % n[1]), static_cast<int>(f / (static_cast<std::size_t>(n[0]) * n[1]))};
  double sum = 0.0;
  int count = 0;
  for (int side : {-1, 0}) {
    std::array<int, 3> c = idx;
    c[axis] += side;
    if (c[axis] < 0 || c[axis] >= grid_.cells[axis]) {
      if (!periodic_[axis]) continue;
      c[axis] = wrap(c[axis], grid_.cells[axis]);
    }
    const std::size_t cell = cell_index(c[0], c[1], c[2]);
    if (solid_[cell]) continue;
    sum += voidage_[cell];
    ++count;
  }
  return count ? sum / count : 1.0;
}

void GasFlow::set_voidage(std::span<const double> voidage) {
  if (voidage.size() != voidage_.size())
    throw InputError("gas.voidage", fmt::format("needs one value per cell ({}), got {}", voidage_.size(), voidage.size()));
  for (std::size_t c = 0; c < voidage.size(); ++c) {
    if (!std::isfinite(voidage[c])) throw InputError("gas.voidage", fmt::format("cell {} is not finite", c));
    voidage_[c] = solid_[c] ? 1.0 : std::clamp(voidage[c], options_.min_voidage, 1.0);
  }
  if (steps_ == 0) previous_voidage_ = voidage_;
}

void GasFlow::set_momentum_exchange(std::span<const double> coefficient, std::span<const Vec3> coefficient_times_particle_velocity) {
  if (coefficient.size() != exchange_k_.size() || coefficient_times_particle_velocity.size() != exchange_k_.size())
    throw InputError("gas.momentum_exchange", fmt::format("needs one K and one K·u_p per cell ({}), got {} and {}", exchange_k_.size(),
                                                          coefficient.size(), coefficient_times_particle_velocity.size()));
  for (std::size_t c = 0; c < coefficient.size(); ++c) {
    if (!(std::isfinite(coefficient[c]) && coefficient[c] >= 0.0))
      throw InputError("gas.momentum_exchange.coefficient", fmt::format("cell {}: K must be finite and ≥ 0, got {}", c, coefficient[c]));
    if (!coefficient_times_particle_velocity[c].allFinite())
      throw InputError("gas.momentum_exchange.coefficient_times_particle_velocity", fmt::format("cell {} is not finite", c));
    exchange_k_[c] = coefficient[c];
    for (int a = 0; a < 3; ++a) exchange_ku_[a][c] = coefficient_times_particle_velocity[c][a];
  }
}

double GasFlow::face_exchange(int axis, std::size_t f, const std::vector<double>& per_cell) const {
  const std::array<int, 3> n{grid_.cells[0] + (axis == 0), grid_.cells[1] + (axis == 1), grid_.cells[2] + (axis == 2)};
  std::array<int, 3> idx{static_cast<int>(f % n[0]), static_cast<int>((f / n[0]) % n[1]), static_cast<int>(f / (static_cast<std::size_t>(n[0]) * n[1]))};
  // Half of each adjacent cell's exchange goes to each of its two faces normal to the axis, so a
  // cell's K·u over its faces is K·(cell-centre velocity): the adjoint of the trilinear interpolation.
  double sum = 0.0;
  for (int side : {-1, 0}) {
    std::array<int, 3> c = idx;
    c[axis] += side;
    if (c[axis] < 0 || c[axis] >= grid_.cells[axis]) {
      if (!periodic_[axis]) continue;
      c[axis] = wrap(c[axis], grid_.cells[axis]);
    }
    sum += 0.5 * per_cell[cell_index(c[0], c[1], c[2])];
  }
  return sum;
}

void GasFlow::set_velocity(const std::function<Vec3(const Vec3&)>& velocity) {
  if (!velocity) throw InputError("gas.velocity", "the field is empty");
  require_classified();
  for (int a = 0; a < 3; ++a)
    for_each_face(a, [&](const std::array<int, 3>& idx, std::size_t f) {
      if (face_type_[a][f] != FaceType::free && face_type_[a][f] != FaceType::outlet) return;
      const auto [i, j, k] = idx;
      const Vec3 centre = grid_.origin + grid_.cell_size * Vec3(i + (a == 0 ? 0.0 : 0.5), j + (a == 1 ? 0.0 : 0.5), k + (a == 2 ? 0.0 : 0.5));
      const Vec3 v = velocity(centre);
      if (!v.allFinite()) throw InputError("gas.velocity", fmt::format("not finite at ({}, {}, {})", centre.x(), centre.y(), centre.z()));
      u_[a][f] = v[a];
    });
  for (int a = 0; a < 3; ++a) u_star_[a] = u_[a];
  project(1.0, true);
}

double GasFlow::max_abs_velocity(int axis) const {
  double m = 0.0;
  for (double v : u_[axis]) m = std::max(m, std::abs(v));
  return m;
}

double GasFlow::stable_time_step() const {
  double advective = 0.0;
  for (int a = 0; a < 3; ++a) advective += max_abs_velocity(a) / grid_.cell_size;
  double eps_low = 1.0;
  for (std::size_t c = 0; c < voidage_.size(); ++c)
    if (!solid_[c]) eps_low = std::min({eps_low, voidage_[c], previous_voidage_[c]});
  // The diffusive flux carries ε of an interface and the face's inertia ε of the face; their ratio is
  // at most 1/ε_low.
  const double nu = max_mu_eff_ / options_.density;
  const double diffusive = 6.0 * nu / (eps_low * grid_.cell_size * grid_.cell_size);
  return std::min(options_.max_time_step, options_.cfl / (advective + diffusive));
}

double GasFlow::tangential_value(int a, const std::array<int, 3>& idx, int b, int side, bool* wall) const {
  const std::size_t f = face_index(a, idx);
  const double own = u_[a][f];
  if (wall) *wall = false;
  std::array<int, 3> nb = idx;
  nb[b] += side;
  if (nb[b] < 0 || nb[b] >= grid_.cells[b]) {
    if (periodic_[b]) {
      nb[b] = wrap(nb[b], grid_.cells[b]);
    } else {
      const GasBoundary& bc = boundary_[2 * b + (side > 0 ? 1 : 0)];
      switch (bc.kind) {
        case GasBoundaryKind::outlet: return own;  // zero gradient
        case GasBoundaryKind::inlet: {
          Vec3 edge = grid_.origin;
          for (int d = 0; d < 3; ++d)
            edge[d] += grid_.cell_size * (d == a ? idx[d] : (d == b ? (side > 0 ? grid_.cells[b] : 0) : idx[d] + 0.5));
          if (!bc.region || bc.region(edge)) return 2.0 * bc.velocity[a] - own;
          if (wall) *wall = true;
          return -own;
        }
        default:  // no-slip wall half a cell away
          if (wall) *wall = true;
          return -own;
      }
    }
  }
  const std::size_t g = face_index(a, nb);
  if (face_type_[a][g] == FaceType::closed) {  // a solid block: the wall lies between
    if (wall) *wall = true;
    return -own;
  }
  return u_[a][g];
}

void GasFlow::predict(double dt) {
  const double rho = options_.density;
  const bool uniform_viscosity = !turbulent();
  const double mu = options_.viscosity + options_.eddy_viscosity;
  const double h = grid_.cell_size, area = h * h, volume = h * h * h;
  for (int a = 0; a < 3; ++a) {
    std::array<int, 3> dims{grid_.cells[0], grid_.cells[1], grid_.cells[2]};
    dims[a] += 1;
    const std::vector<FaceType>& type = face_type_[a];
    // Threads only pay off on grids far larger than the tests' few thousand faces.
#pragma omp parallel for schedule(static) collapse(2) if (type.size() > 100000)
    for (int k = 0; k < dims[2]; ++k)
      for (int j = 0; j < dims[1]; ++j)
        for (int i = 0; i < dims[0]; ++i) {
          const std::array<int, 3> idx{i, j, k};
          const std::size_t f = face_index(a, idx);
          if (type[f] != FaceType::free) continue;
          std::array<int, 3> lo = idx;
          lo[a] -= 1;
          if (lo[a] < 0) lo[a] = grid_.cells[a] - 1;  // only on a periodic axis
          const std::size_t cl = cell_index(lo[0], lo[1], lo[2]);
          const std::size_t ch = cell_index(idx[0], idx[1], idx[2]);
          const double uf = u_[a][f];
          double net_out = 0.0;  // advective momentum flux out of the control volume [N]
          double diffusion = 0.0;  // viscous force into it [N]
          // Along the component's own axis: the control volume's sides are the cell centres.
          for (int side : {-1, 1}) {
            const std::size_t cell = side > 0 ? ch : cl;
            const std::size_t fo = cell_face(cell, a, side);
            const double uo = u_[a][fo];
            const double transport = 0.5 * (u_[a][cell_face(cell, a, -1)] + u_[a][cell_face(cell, a, 1)]);
            const double mass = rho * previous_voidage_[cell] * transport * area;
            const double upwind = (transport > 0.0) == (side > 0) ? uf : uo;
            net_out += side * mass * upwind;
            diffusion += mu_eff_[cell] * voidage_[cell] * (uo - uf) * h;
          }
          // Across the other two axes: the sides are cell edges.
          for (int b = 0; b < 3; ++b) {
            if (b == a) continue;
            for (int side : {-1, 1}) {
              const double transport = 0.5 * (u_[b][cell_face(cl, b, side)] + u_[b][cell_face(ch, b, side)]);
              double eps_sum = 0.0, eps_old_sum = 0.0, eps_mu_sum = 0.0;
              int count = 0;
              for (std::size_t cell : {cl, ch}) {
                eps_sum += voidage_[cell];
                eps_old_sum += previous_voidage_[cell];
                eps_mu_sum += voidage_[cell] * mu_eff_[cell];
                ++count;
                const long nb = neighbour_cell(cell, b, side);
                if (nb >= 0 && !solid_[nb]) {
                  eps_sum += voidage_[nb];
                  eps_old_sum += previous_voidage_[nb];
                  eps_mu_sum += voidage_[nb] * mu_eff_[nb];
                  ++count;
                }
              }
              bool wall = false;
              const double uo = tangential_value(a, idx, b, side, &wall);
              const double mass = rho * (eps_old_sum / count) * transport * area;
              const double upwind = (transport > 0.0) == (side > 0) ? uf : uo;
              net_out += side * mass * upwind;
              // The edge's viscosity: the cells around it, or at a wall the wall functions' viscosity.
              const double eps_mu = uniform_viscosity ? mu * (eps_sum / count)
                                                      : (wall ? 0.5 * (mu_wall_[cl] + mu_wall_[ch]) * (eps_sum / count) : eps_mu_sum / count);
              diffusion += eps_mu * (uo - uf) * h;
            }
          }
          const double eps_old = 0.5 * (previous_voidage_[cl] + previous_voidage_[ch]);
          const double eps_new = 0.5 * (voidage_[cl] + voidage_[ch]);
          const double k_face = face_exchange(a, f, exchange_k_);
          const double ku_face = face_exchange(a, f, exchange_ku_[a]);
          const double momentum = eps_old * rho * uf + dt * ((diffusion - net_out) / volume + options_.body_force[a]);
          face_a_[a][f] = eps_new * rho + dt * k_face;
          u_star_[a][f] = (momentum + dt * ku_face) / face_a_[a][f];
        }
  }
  // Outlets: zero-gradient normal velocity, corrected by the pressure of the projection.
  for (int a = 0; a < 3; ++a)
    for_each_face(a, [&](const std::array<int, 3>& face, std::size_t f) {
      const FaceType t = face_type_[a][f];
      if (t == FaceType::outlet) {
        const auto [i, j, k] = face;
        std::array<int, 3> idx = face;
        const bool high = idx[a] == grid_.cells[a];
        idx[a] += high ? -1 : 1;
        const std::size_t inner = face_index(a, idx);
        const std::size_t cell = cell_index(high ? idx[0] : i, high ? idx[1] : j, high ? idx[2] : k);
        u_star_[a][f] = face_type_[a][inner] == FaceType::free ? u_star_[a][inner] : u_[a][inner];
        face_a_[a][f] = voidage_[cell] * options_.density + dt * 0.5 * exchange_k_[cell];
      } else if (t != FaceType::free) {
        u_star_[a][f] = u_[a][f];
      }
    });
}

void GasFlow::solve_pressure(double dt, bool initial) {
  const double h = grid_.cell_size, area = h * h, volume = h * h * h;
  const std::size_t n = voidage_.size();
  std::vector<long> unknown(n, -1);
  long count = 0;
  for (std::size_t c = 0; c < n; ++c)
    if (!solid_[c]) unknown[c] = count++;
  if (count == 0) return;
  const long pinned = has_outlet_ ? -1 : 0;
  Eigen::VectorXd rhs(count);
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(count) * 7);
  for (std::size_t c = 0; c < n; ++c) {
    const long r = unknown[c];
    if (r < 0) continue;
    double out_flux = 0.0;
    double diag = 0.0;
    for (int a = 0; a < 3; ++a)
      for (int side : {-1, 1}) {
        const std::size_t f = cell_face(c, a, side);
        const FaceType t = face_type_[a][f];
        const double eps = face_voidage(a, f);
        out_flux += side * eps * area * u_star_[a][f];
        const double inertia = initial ? eps * options_.density : face_a_[a][f];
        if (t == FaceType::free) {
          const double coef = eps * h * dt / inertia;
          diag += coef;
          const long m = unknown[static_cast<std::size_t>(neighbour_cell(c, a, side))];
          if (m != r && m != pinned && r != pinned) triplets.emplace_back(r, m, -coef);
          if (m == r) diag -= coef;  // one-cell periodic axis: the face is its own neighbour
        } else if (t == FaceType::outlet) {
          diag += 2.0 * eps * h * dt / inertia;
        }
      }
    const double source = initial ? 0.0 : volume * (voidage_[c] - previous_voidage_[c]) / dt;
    rhs[r] = -(out_flux + source);
    triplets.emplace_back(r, r, r == pinned ? 1.0 : (diag > 0.0 ? diag : 1.0));
  }
  if (pinned >= 0) {
    rhs.array() -= rhs.mean();  // a closed box: the sources must add up to zero
    rhs[pinned] = 0.0;
  }
  Eigen::SparseMatrix<double> matrix(count, count);
  matrix.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::VectorXd guess(count);
  for (std::size_t c = 0; c < n; ++c)
    if (unknown[c] >= 0) guess[unknown[c]] = initial ? 0.0 : pressure_[c];
  // Eigen runs sparse products on an OpenMP team, whose barriers cost more than the work on these
  // grids (10⁴–10⁵ cells): the solve runs on one thread and restores Eigen's setting after.
  struct OneEigenThread {
    int saved = Eigen::nbThreads();
    OneEigenThread() { Eigen::setNbThreads(1); }
    ~OneEigenThread() { Eigen::setNbThreads(saved); }
  } one_thread;
  Eigen::VectorXd solution = guess;
  PressureSolver::Result result =
      pressure_solver_.solve(matrix, rhs, solution, options_.pressure_tolerance, options_.pressure_max_iterations);
  if (!result.converged) {  // a stale preconditioner is never the reason to fail: rebuild it and retry
    pressure_solver_.reset();
    solution = guess;
    result = pressure_solver_.solve(matrix, rhs, solution, options_.pressure_tolerance, options_.pressure_max_iterations);
  }
  last_iterations_ = result.iterations;
  if (!result.converged)
    throw InstabilityError(fmt::format("gas.pressure: conjugate gradient did not reach the relative residual {} in {} iterations (reached {})",
                                       options_.pressure_tolerance, options_.pressure_max_iterations, result.relative_residual));
  for (std::size_t c = 0; c < n; ++c)
    if (unknown[c] >= 0) pressure_[c] = solution[unknown[c]];
}

void GasFlow::project(double dt, bool initial) {
  std::vector<double> saved;
  if (initial) saved = pressure_;
  solve_pressure(dt, initial);
  const double h = grid_.cell_size;
  for (int a = 0; a < 3; ++a) {
    for_each_face(a, [&](const std::array<int, 3>& face, std::size_t f) {
      const FaceType t = face_type_[a][f];
      if (t != FaceType::free && t != FaceType::outlet) return;
      std::array<int, 3> idx = face;
      const double inertia = initial ? face_voidage(a, f) * options_.density : face_a_[a][f];
      double gradient = 0.0;
      if (t == FaceType::free) {
        std::array<int, 3> lo = idx;
        lo[a] -= 1;
        if (lo[a] < 0) lo[a] = grid_.cells[a] - 1;
        gradient = (pressure_[cell_index(idx[0], idx[1], idx[2])] - pressure_[cell_index(lo[0], lo[1], lo[2])]) / h;
      } else if (idx[a] == grid_.cells[a]) {
        idx[a] -= 1;
        gradient = (0.0 - pressure_[cell_index(idx[0], idx[1], idx[2])]) / (0.5 * h);
      } else {
        gradient = (pressure_[cell_index(idx[0], idx[1], idx[2])] - 0.0) / (0.5 * h);
      }
      u_[a][f] = u_star_[a][f] - dt / inertia * gradient;
    });
    if (periodic_[a]) {
      std::array<int, 3> dims2{grid_.cells[0], grid_.cells[1], grid_.cells[2]};
      dims2[a] = 1;
      for (int k = 0; k < dims2[2]; ++k)
        for (int j = 0; j < dims2[1]; ++j)
          for (int i = 0; i < dims2[0]; ++i) {
            std::array<int, 3> image{i, j, k};
            image[a] = grid_.cells[a];
            u_[a][face_index(a, image)] = u_[a][face_index(a, {i, j, k})];
          }
    }
  }
  if (initial) pressure_ = std::move(saved);
  // Continuity residual, relative to max|u|/Δ.
  const double area = h * h, volume = h * h * h;
  double umax = 1e-300;
  for (int a = 0; a < 3; ++a) umax = std::max(umax, max_abs_velocity(a));
  double worst = 0.0;
  for (std::size_t c = 0; c < voidage_.size(); ++c) {
    if (solid_[c]) continue;
    double out = initial ? 0.0 : volume * (voidage_[c] - previous_voidage_[c]) / dt;
    for (int a = 0; a < 3; ++a)
      for (int side : {-1, 1}) {
        const std::size_t f = cell_face(c, a, side);
        out += side * face_voidage(a, f) * area * u_[a][f];
      }
    worst = std::max(worst, std::abs(out) / (area * umax));
  }
  max_divergence_ = worst;
}

void GasFlow::step(double dt) {
  require_classified();
  if (turbulent() && k_.empty())
    throw InputError("gas.turbulence", "k–ε needs initial k and ε: call set_turbulence(k, ε) or give the box an inlet");
  const double limit = stable_time_step();
  if (!(std::isfinite(dt) && dt > 0.0 && dt <= limit * (1.0 + 1e-12))) {
    double umax = 0.0;
    for (int a = 0; a < 3; ++a) umax = std::max(umax, max_abs_velocity(a));
    throw InputError("gas.time_step", fmt::format("Δt = {} s is outside the stable range (0, {}] s (CFL {}, max|u| = {} m/s, Δ = {} m)", dt,
                                                  limit, options_.cfl, umax, grid_.cell_size));
  }
  predict(dt);
  project(dt, false);
  if (turbulent()) update_turbulence(dt);
  for (int a = 0; a < 3; ++a)
    for (std::size_t f = 0; f < u_[a].size(); ++f) {
      if (!std::isfinite(u_[a][f]))
        throw InstabilityError(fmt::format("gas.velocity: component {} on face {} is not finite at t = {} s", axis_name[a], f, time_));
      u_mean_[a][f] += dt * u_[a][f];
    }
  mean_span_ += dt;
  previous_voidage_ = voidage_;
  time_ += dt;
  last_dt_ = dt;
  ++steps_;
}

void GasFlow::advance(double dt_total) {
  if (!(std::isfinite(dt_total) && dt_total > 0.0))
    throw InputError("gas.advance", fmt::format("the interval must be a positive time [s], got {}", dt_total));
  require_classified();
  for (auto& m : u_mean_) std::fill(m.begin(), m.end(), 0.0);
  mean_span_ = 0.0;
  double done = 0.0;
  while (done < dt_total) {
    const double remaining = dt_total - done;
    const double limit = stable_time_step();
    const double pieces = std::ceil(remaining / limit * (1.0 - 1e-12));
    const double dt = pieces <= 1.0 ? remaining : remaining / pieces;
    step(dt);
    done = pieces <= 1.0 ? dt_total : done + dt;
  }
}

}  // namespace demcal::dem
