// System's neighbour list: periodic images, the cell grid, the Verlet list, renumbering, cross lines.
#include "demcal/dem/system.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <exception>
#include <fmt/format.h>
#include <limits>
#include <numeric>
#include <type_traits>
#include <omp.h>

#include "demcal/core/error.hpp"
#include "system_internal.hpp"

namespace demcal::dem {

using core::InputError;
using detail::jkr_length_of;
using detail::parallel_threshold;

namespace {
// The image code of periodic shifts s ∈ {−1, 0, 1}³ (System::image_shift turns it back into a vector).
std::uint8_t image_code(const int s[3]) {
  return static_cast<std::uint8_t>((s[0] + 1) + 3 * (s[1] + 1) + 9 * (s[2] + 1));
}
}  // namespace

void System::renumber_slots(const std::vector<std::uint32_t>& order) {
  const std::size_t n = order.size();
  ++reorders_;
  std::vector<std::uint32_t> new_of(n);
  for (std::size_t k = 0; k < n; ++k) new_of[order[k]] = static_cast<std::uint32_t>(k);
  // Per-particle arrays hold `stride` entries a particle (per wall or mesh); lazily sized ones of
  // another size are recomputed on use and left alone.
  auto permute = [&](auto& v, std::size_t stride) {
    if (stride == 0 || v.size() != n * stride) return;
    std::remove_reference_t<decltype(v)> out(v.size());
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t c = 0; c < stride; ++c) out[k * stride + c] = std::move(v[order[k] * stride + c]);
    v.swap(out);
  };
  const std::size_t nw = walls_.size(), nm = meshes_.size();
  permute(x_, 1), permute(v_, 1), permute(w_, 1), permute(f_, 1), permute(t_, 1), permute(roll_moment_, 1), permute(x_build_, 1);
  permute(external_f_, 1), permute(radius_, 1), permute(mass_, 1), permute(inv_mass_, 1);
  permute(inv_inertia_, 1), permute(material_, 1), permute(fixed_, 1), permute(group_of_, 1);
  permute(body_of_, 1), permute(body_offset_, 1), permute(mesh_hist_, 1), permute(id_of_, 1), permute(group_ref_, 1);
  permute(wall_hist_, nw), permute(wall_slot_, nw), permute(wall_active_, nw), permute(wall_jkr_len_, nw);
  permute(mesh_slot_, nm), permute(mesh_jkr_len_, nm);
  for (std::size_t k = 0; k < n; ++k) slot_of_[id_of_[k]] = static_cast<std::uint32_t>(k);
  for (Body& b : bodies_) b.first = new_of[b.first];  // members stay contiguous and in order
  for (KinematicGroup& g : groups_) {
    for (std::uint32_t& m : g.members) m = new_of[m];
    g.near.clear();  // chosen anew by the build that follows
  }

  // The old pair list in the new numbering, as far as the build that follows reads it to carry the
  // contact histories over: rows by the smaller slot, sorted by the other end (row_start_, pair_j_),
  // with pair_active_ and the histories. A pair whose ends swap sees δ_t and the type C spring from
  // the other side: both change sign. The rest of the list is rebuilt from scratch and is cleared.
  const std::size_t np = pair_j_.size();
  auto low_end = [&](std::uint32_t p) { return std::min(new_of[pair_i_[p]], new_of[pair_j_[p]]); };
  auto high_end = [&](std::uint32_t p) { return std::max(new_of[pair_i_[p]], new_of[pair_j_[p]]); };
  std::vector<std::uint32_t> start(n + 1, 0), from(np), pj(np);
  for (std::uint32_t p = 0; p < np; ++p) ++start[low_end(p) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t p = 0; p < np; ++p) from[fill[low_end(p)]++] = p;
  }
  for (std::size_t i = 0; i < n; ++i)
    std::sort(from.begin() + start[i], from.begin() + start[i + 1],
              [&](std::uint32_t p, std::uint32_t q) { return high_end(p) < high_end(q); });
  for (std::size_t q = 0; q < np; ++q) pj[q] = high_end(from[q]);
  auto gather = [&](auto& v) {
    if (v.size() != np) return;
    std::remove_reference_t<decltype(v)> out(np);
    for (std::size_t q = 0; q < np; ++q) out[q] = std::move(v[from[q]]);
    v.swap(out);
  };
  std::vector<char> flip(np);
  for (std::uint32_t p = 0; p < np; ++p) flip[p] = new_of[pair_i_[p]] > new_of[pair_j_[p]];
  gather(pair_hist_), gather(pair_spring_), gather(pair_active_), gather(flip);
  for (std::size_t q = 0; q < np; ++q) {
    if (!flip[q]) continue;
    if (q < pair_hist_.size()) {
      pair_hist_[q].tangential = -pair_hist_[q].tangential;
      pair_hist_[q].rolling = -pair_hist_[q].rolling;
    }
    if (q < pair_spring_.size()) pair_spring_[q] = -pair_spring_[q];
  }
  pair_j_.swap(pj);
  row_start_.swap(start);
  pair_i_.clear(), pair_shift_.clear(), pair_cut2_.clear(), pair_jkr_len_.clear(), pair_slot_.clear();
}

void System::place_cross_lines(std::size_t n_shares) {
  const std::size_t n_pairs = pair_j_.size();
  std::vector<std::uint32_t> share_of(x_.size(), 0);
  for (std::size_t s = 0; s < n_shares; ++s)
    for (std::size_t r = force_share_[s]; r < force_share_[s + 1]; ++r) share_of[force_rows_[r]] = static_cast<std::uint32_t>(s);
  tr_line_.assign(tr_pair_.begin(), tr_pair_.end());
  cross_lines_.clear();
  auto next = static_cast<std::uint32_t>(n_pairs);
  for (const std::uint32_t i : force_rows_)
    for (std::uint32_t q = tr_start_[i]; q < tr_start_[i + 1]; ++q) {
      const std::uint32_t p = tr_pair_[q];
      if (share_of[pair_i_[p]] == share_of[i]) continue;
      tr_line_[q] = next;
      cross_lines_.push_back(CrossLine{p, next++});
    }
  std::sort(cross_lines_.begin(), cross_lines_.end(), [](const CrossLine& a, const CrossLine& b) { return a.pair < b.pair; });
}

// One neighbour build's cell grid and per-particle scratch, shared by the stages of
// rebuild_neighbours: cells at least the interaction range wide, numbered with axis ax[0] fastest
// and ax[2] slowest.
struct System::NeighbourBuild {
  std::size_t n = 0;
  // Per particle, the periods its clump or group puts it outside the box (empty when no clump or
  // group is wrapped whole); it is binned by its image that many periods back.
  std::vector<std::array<std::int8_t, 3>> member_wrap;
  double gap_max = 0.0;  // the largest JKR release gap [m]
  double cutoff = 0.0;   // 2R_max + gap_max + skin, the smallest cell size [m]
  Vec3 lo, hi;
  std::array<int, 3> nc{1, 1, 1};
  Vec3 cell;
  std::array<int, 3> ax{0, 1, 2};
  std::array<bool, 3> periodic{false, false, false};
  std::size_t ncell = 0, stride1 = 0, stride2 = 0;
  std::vector<std::uint32_t> cell_of;  // per particle

  int cell_coord(const Vec3& p, int a) const {
    return std::clamp(static_cast<int>((p[a] - lo[a]) / cell[a]), 0, nc[a] - 1);
  }
  std::size_t cell_index(const int* c) const {
    return static_cast<std::size_t>(c[ax[0]]) + stride1 * c[ax[1]] + stride2 * c[ax[2]];
  }
  // visit(cell index, s) for each of the 27 cells around cell c0 (fewer at a non-periodic edge),
  // s the periodic shift of that cell's image per axis.
  template <class Visit>
  void for_each_neighbour_cell(std::uint32_t c0, Visit&& visit) const {
    int ci[3];
    ci[ax[0]] = static_cast<int>(c0 % stride1);
    ci[ax[1]] = static_cast<int>((c0 / stride1) % nc[ax[1]]);
    ci[ax[2]] = static_cast<int>(c0 / stride2);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int d[3] = {dx, dy, dz};
          int c[3], s[3];
          bool skip = false;
          for (int a = 0; a < 3 && !skip; ++a) {
            c[a] = ci[a] + d[a];
            s[a] = 0;
            if (c[a] >= 0 && c[a] < nc[a]) continue;
            if (!periodic[a]) skip = true;
            s[a] = c[a] < 0 ? -1 : 1;
            c[a] -= s[a] * nc[a];
          }
          if (!skip) visit(cell_index(c), s);
        }
  }
};

// One thread share's new pairs (rows in order, each row's partners sorted), or, joined, the whole
// list: the pair's rows pi (the joined list only), partners pj, image codes ps, and the general
// law's cut² pc, JKR length pl, history ph and activity pa, or the plain kernel's spring psp.
struct System::PairRows {
  std::vector<std::uint32_t> pi, pj, ps;
  std::vector<double> pc, pl;
  std::vector<ContactHistory> ph;
  std::vector<Vec3> psp;
  std::vector<char> pa;
  std::exception_ptr failure;  // a share's search that threw, rethrown after the parallel loop
};

void System::rebuild_neighbours() {
  NeighbourBuild nb;
  nb.n = x_.size();
  ++rebuilds_;
  sync_groups();
  wrap_into_periodic_box(nb);
  lay_out_cell_grid(nb);
  assign_cells(nb);
  if (options_.reorder_interval > 0 && nb.n >= options_.reorder_min_particles && rebuilds_ >= next_reorder_rebuild_)
    renumber_in_cell_order(nb);
  bin_into_cells(nb, all_cells_, false);
  if (!groups_.empty()) {
    bin_into_cells(nb, free_cells_, true);
    mark_cells_near_free(nb);
  }
  build_pair_list(nb);
  build_transpose();
  choose_moving_and_force_rows();
  // The plain kernel's (R, 1/m) per particle, in the order just built (every change of a radius or
  // a mass comes with a rebuild: add_sphere and add_clump invalidate the list).
  if (plain_pairs_) {
    const std::size_t n = nb.n;
    radius_inv_mass_.resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) radius_inv_mass_[2 * i] = radius_[i], radius_inv_mass_[2 * i + 1] = inv_mass_[i];
  }
  x_build_ = x_;
  mark_particles_near_meshes();
  list_valid_ = true;
}

void System::mark_particles_near_meshes() {
  const std::size_t n = x_.size(), nm = meshes_.size();
  mesh_near_valid_ = false;
  if (nm == 0) return;
  if (mesh_grid_skin_ < skin_) mesh_reach_ = -1.0;  // the grid's cells must hold reach + skin
  prepare_wall_and_mesh_contacts();
  mesh_near_.assign(n * nm, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < nm; ++k) {
      const std::size_t s = i * nm + k;
      const double reach = radius_[i] - jkr::scaled_gap_min * mesh_jkr_len_[s] + skin_;
      // The box first: a mesh too large for a search grid tests every triangle in any_within.
      const auto& box = mesh_box_[k];
      const bool in_box = (x_[i].array() >= box.first.array() - skin_).all() && (x_[i].array() <= box.second.array() + skin_).all();
      mesh_near_[s] = in_box && meshes_[k].mesh.any_within(x_[i], reach);
      // A particle this far had no contact at the last step; clear what would otherwise go stale.
      if (!mesh_near_[s]) {
        if (!mesh_hist_[i].empty()) std::erase_if(mesh_hist_[i], [&](const MeshContactState& c) { return c.mesh == k; });
        mesh_slot_[s].setZero();
      }
    }
  mesh_near_valid_ = true;
}

// Into the periodic box: a free sphere by its centre, a clump by its centre of mass with all its
// members, a kinematic group by its pose's origin with all its members (they then may lie outside
// the box by up to the clump's or group's size). They are binned by
// their wrapped image, member_wrap periods away, and their pairs' image shifts count it.
void System::wrap_into_periodic_box(NeighbourBuild& nb) {
  const std::size_t n = nb.n;
  std::vector<std::array<std::int8_t, 3>>& member_wrap = nb.member_wrap;
  for (int a = 0; a < 3; ++a) {
    if (!periodic_[a]) continue;
    const double len = box_hi_[a] - box_lo_[a];
    auto periods = [&](double x) { return std::floor((x - box_lo_[a]) / len); };
    for (std::size_t i = 0; i < n; ++i)
      if (body_of_[i] < 0 && group_of_[i] < 0) x_[i][a] -= len * periods(x_[i][a]);
    for (Body& b : bodies_) {
      const double shift = -len * periods(b.x[a]);
      if (shift == 0.0) continue;
      b.x[a] += shift;
      for (std::uint32_t k = b.first; k < b.first + b.count; ++k) x_[k][a] += shift;
    }
    for (KinematicGroup& g : groups_) {  // a kinematic group likewise, by its pose's origin
      const double shift = -len * periods(g.origin[a]);
      if (shift == 0.0) continue;
      g.origin[a] += shift;
      g.pivot[a] += shift;
      for (std::uint32_t k : g.members) x_[k][a] += shift;
    }
    if (bodies_.empty() && groups_.empty()) continue;
    member_wrap.resize(n, {0, 0, 0});
    auto count_periods = [&](std::uint32_t k, const char* kind, std::size_t index) {
      const double m = periods(x_[k][a]);
      if (std::abs(m) > 1.0)
        throw InputError("periodic", fmt::format("axis {}: the period {} m is too short for {} {} (a member lies more "
                                                 "than a period outside the box)", a, len, kind, index));
      member_wrap[k][a] = static_cast<std::int8_t>(m);
    };
    for (std::size_t c = 0; c < bodies_.size(); ++c)
      for (std::uint32_t k = bodies_[c].first; k < bodies_[c].first + bodies_[c].count; ++k) count_periods(k, "clump", c);
    for (std::size_t q = 0; q < groups_.size(); ++q)
      for (std::uint32_t k : groups_[q].members) count_periods(k, "kinematic group", q);
  }
}

// The skin, the interaction range and the grid: its extent (the box along a periodic axis, else the
// particles'), its cells per axis and their size, and the order in which the cells are numbered.
void System::lay_out_cell_grid(NeighbourBuild& nb) {
  const std::size_t n = nb.n;
  double rmax = 0.0;
  for (double r : radius_) rmax = std::max(rmax, r);
  skin_ = options_.skin_fraction * rmax;
  const double gap_max = table_.max_jkr_gap_coefficient() * std::cbrt(rmax);
  const double cutoff = 2.0 * rmax + gap_max + skin_;
  nb.gap_max = gap_max;
  nb.cutoff = cutoff;

  Vec3& lo = nb.lo;
  Vec3& hi = nb.hi;
  std::array<int, 3>& nc = nb.nc;
  Vec3& cell = nb.cell;
  for (int a = 0; a < 3; ++a) {
    if (periodic_[a]) {
      lo[a] = box_lo_[a];
      hi[a] = box_hi_[a];
    } else {
      lo[a] = std::numeric_limits<double>::infinity();
      hi[a] = -lo[a];
      for (const Vec3& p : x_) {
        lo[a] = std::min(lo[a], p[a]);
        hi[a] = std::max(hi[a], p[a]);
      }
      if (n == 0) lo[a] = hi[a] = 0.0;
    }
    const double len = hi[a] - lo[a];
    nc[a] = std::max(1, static_cast<int>(std::min(len / cutoff, 1e5)));
    if (periodic_[a] && nc[a] < 3)
      throw InputError("periodic",
                       fmt::format("axis {}: the period {} m must be at least 3 interaction ranges ({} m)",
                                   a, len, 3.0 * cutoff));
    cell[a] = len > 0.0 ? len / nc[a] : 1.0;
  }
  nb.periodic = periodic_;
  nb.ncell = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
  order_cell_axes(nb);
}

// Cell index order: axis ax[0] fastest, ax[2] slowest. In cell order the threads' shares are
// slabs across the slowest axis, so that axis is the one whose cross-section (twice it if
// periodic: a slab then has two faces with the other share) holds the fewest cells: fewer pairs
// span two threads' particles. A 25 × 25 × 8-cell bed periodic in x and y is cut along y (x ties;
// 2 × 200 cells) rather than z (625); a heap on a floor, taller than wide, is still cut along z.
void System::order_cell_axes(NeighbourBuild& nb) const {
  const std::array<int, 3>& nc = nb.nc;
  const std::size_t ncell = nb.ncell;
  auto faces = [&](int a) {
    return static_cast<double>(ncell) / nc[a] * (periodic_[a] ? 2.0 : 1.0);
  };
  int slow = 2;
  for (int a : {1, 0})
    if (faces(a) < faces(slow)) slow = a;
  const int o1 = (slow + 1) % 3, o2 = (slow + 2) % 3;
  // The smaller of the other two fastest: a cell's neighbours then sit fewer cells away.
  nb.ax = nc[o1] <= nc[o2] ? std::array<int, 3>{o1, o2, slow} : std::array<int, 3>{o2, o1, slow};
  nb.stride1 = static_cast<std::size_t>(nc[nb.ax[0]]);
  nb.stride2 = nb.stride1 * nc[nb.ax[1]];
}

// Each particle's cell, by its image in the box.
void System::assign_cells(NeighbourBuild& nb) const {
  const std::size_t n = nb.n;
  const std::vector<std::array<std::int8_t, 3>>& member_wrap = nb.member_wrap;
  auto binned = [&](std::size_t i) {
    Vec3 p = x_[i];
    if (!member_wrap.empty())
      for (int a = 0; a < 3; ++a) p[a] -= member_wrap[i][a] * (box_hi_[a] - box_lo_[a]);
    return p;
  };
  nb.cell_of.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p = binned(i);
    const int c[3] = {nb.cell_coord(p, 0), nb.cell_coord(p, 1), nb.cell_coord(p, 2)};
    nb.cell_of[i] = static_cast<std::uint32_t>(nb.cell_index(c));
  }
}

// Renumbers the storage in cell order (ax[0] fastest), a clump at the cell of the first of its
// members met in that order, and carries the build's per-particle scratch over.
void System::renumber_in_cell_order(NeighbourBuild& nb) {
  const std::size_t n = nb.n;
  next_reorder_rebuild_ = rebuilds_ + static_cast<std::size_t>(options_.reorder_interval);
  bin_into_cells(nb, all_cells_, false);
  std::vector<std::uint32_t> order;
  order.reserve(n);
  std::vector<char> placed(bodies_.size(), 0);
  for (const std::uint32_t i : all_cells_.list) {
    const long b = body_of_[i];
    if (b < 0) {
      order.push_back(i);
    } else if (!placed[b]) {
      placed[b] = 1;
      for (std::uint32_t k = bodies_[b].first; k < bodies_[b].first + bodies_[b].count; ++k) order.push_back(k);
    }
  }
  bool identity = true;
  for (std::size_t k = 0; k < n && identity; ++k) identity = order[k] == k;
  if (identity) return;
  renumber_slots(order);
  std::vector<std::array<std::int8_t, 3>>& member_wrap = nb.member_wrap;
  if (!member_wrap.empty()) {
    std::vector<std::array<std::int8_t, 3>> moved(n);
    for (std::size_t k = 0; k < n; ++k) moved[k] = member_wrap[order[k]];
    member_wrap.swap(moved);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t c = nb.cell_of[order[k]];
    order[k] = c;  // reuse: the cells in the new slot order
  }
  nb.cell_of.swap(order);
}

// One of the two cell lists: every particle, or those in no kinematic group (free_only). A group
// member's row needs only partners outside groups, so a glued bed's rows scan the few moving
// bodies, not the bed. The arrays are kept between rebuilds: an apparatus-sized grid has 10⁵–10⁶
// cells, and fresh arrays would fault their pages in anew at every rebuild.
void System::bin_into_cells(const NeighbourBuild& nb, CellList& c, bool free_only) const {
  const std::size_t n = nb.n, ncell = nb.ncell;
  const std::vector<std::uint32_t>& cell_of = nb.cell_of;
  c.start.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (!free_only || group_of_[i] < 0) ++c.start[cell_of[i] + 1];
  std::partial_sum(c.start.begin(), c.start.end(), c.start.begin());
  c.list.resize(c.start.back());
  // Fill each cell from its end: start[cell + 1] counts down to start[cell], so no copy is needed.
  for (std::size_t i = n; i-- > 0;)
    if (!free_only || group_of_[i] < 0) c.list[--c.start[cell_of[i] + 1]] = static_cast<std::uint32_t>(i);
  // Now start[cell + 1] holds the cell's own first index; shift back so start[cell] does.
  std::copy(c.start.begin() + 1, c.start.end(), c.start.begin());
  c.start[ncell] = static_cast<std::uint32_t>(c.list.size());
}

// Cells with a particle outside every group in or next to them: a group member anywhere else has
// no partner, and its row is not scanned (a glued bed of 10⁵–10⁶ spheres under one seed would
// otherwise scan 27 cells per sphere at every build).
void System::mark_cells_near_free(const NeighbourBuild& nb) {
  near_free_.assign(nb.ncell, 0);
  for (std::size_t i = 0; i < nb.n; ++i)
    if (group_of_[i] < 0)
      nb.for_each_neighbour_cell(nb.cell_of[i], [&](std::size_t cc, const int*) { near_free_[cc] = 1; });
}

// New list; history carried over by merging sorted rows of the old list. Row i's pairs depend
// only on the positions and the old list, so the threads search contiguous shares of rows into
// buffers of their own, joined in row order: the same list for any thread count.
void System::build_pair_list(const NeighbourBuild& nb) {
  const std::size_t n = nb.n;
  const bool plain = plain_pairs_;
  const int nt = team_size();
  const bool parallel = n >= parallel_threshold && nt > 1;
  const std::size_t n_shares = parallel ? static_cast<std::size_t>(nt) : 1;
  std::vector<PairRows> shares(n_shares);
  std::vector<std::uint32_t> row_start(n + 1, 0);  // row lengths first, offsets after the join
  if (parallel) {
#pragma omp parallel for num_threads(nt) schedule(static, 1)
    for (std::size_t share = 0; share < n_shares; ++share)
      search_pair_share(nb, share, n_shares, shares[share], row_start);
  } else {
    search_pair_share(nb, 0, n_shares, shares[0], row_start);
  }
  for (const PairRows& b : shares)
    if (b.failure) std::rethrow_exception(b.failure);
  std::partial_sum(row_start.begin(), row_start.end(), row_start.begin());
  const std::size_t n_pairs = row_start[n];
  PairRows list;
  list.pi.resize(n_pairs), list.pj.resize(n_pairs), list.ps.resize(n_pairs);
  list.pc.resize(plain ? 0 : n_pairs), list.pl.resize(plain ? 0 : n_pairs);
  list.ph.resize(plain ? 0 : n_pairs);
  list.psp.resize(plain ? n_pairs : 0);
  list.pa.resize(plain ? 0 : n_pairs);
  if (parallel) {
#pragma omp parallel for num_threads(nt) schedule(static, 1)
    for (std::size_t share = 0; share < n_shares; ++share)
      join_pair_share(n, share, n_shares, shares[share], row_start, list);
  } else {
    join_pair_share(n, 0, n_shares, shares[0], row_start, list);
  }
  row_start_ = std::move(row_start);
  pair_i_ = std::move(list.pi);
  pair_j_ = std::move(list.pj);
  pair_shift_ = std::move(list.ps);
  pair_cut2_ = std::move(list.pc);
  pair_jkr_len_ = std::move(list.pl);
  pair_hist_ = std::move(list.ph);
  pair_spring_ = std::move(list.psp);
  pair_active_ = std::move(list.pa);
  // The general law's j sides and activity; the plain kernel writes every pair's result anew instead.
  pair_slot_.assign(plain ? 0 : pair_i_.size(), PairSlot{Vec3::Zero(), Vec3::Zero()});
}

// The rows of one share (rows share·n/n_shares .. (share + 1)·n/n_shares) into b, and each row's
// length into row_lengths[i + 1]; run by one thread of build_pair_list's loop.
void System::search_pair_share(const NeighbourBuild& nb, std::size_t share, std::size_t n_shares, PairRows& b,
                               std::vector<std::uint32_t>& row_lengths) const {
  try {
    const std::size_t n = nb.n;
    const std::size_t n_old = row_start_.empty() ? 0 : row_start_.size() - 1;
    const std::size_t i0 = share * n / n_shares, i1 = (share + 1) * n / n_shares;
    b.pj.reserve(pair_j_.size() / n_shares + (i1 - i0));
    RowCandidates row;
    for (std::size_t i = i0; i < i1; ++i) {
      if (group_of_[i] >= 0 && !near_free_[nb.cell_of[i]]) continue;
      collect_row_candidates(nb, i, row);
      std::sort(row.begin(), row.end());
      append_row_pairs(i, row, n_old, b);
      row_lengths[i + 1] = static_cast<std::uint32_t>(row.size());
    }
  } catch (...) {  // an exception must not leave an OpenMP region; rethrown after it
    b.failure = std::current_exception();
  }
}

// Row i's partners j > i within range (and their image codes), unsorted: the particles of the 27
// cells around i's, outside every group if i is a group member, and not of i's own clump.
[[gnu::always_inline]] inline void System::collect_row_candidates(const NeighbourBuild& nb, std::size_t i,
                                                                  RowCandidates& row) const {
  const std::vector<std::array<std::int8_t, 3>>& member_wrap = nb.member_wrap;
  const double gap_max = nb.gap_max;
  row.clear();
  const CellList& cells = group_of_[i] >= 0 ? free_cells_ : all_cells_;  // free_cells_ is binned when there are groups
  nb.for_each_neighbour_cell(nb.cell_of[i], [&](std::size_t cc, const int* s) {
    const std::uint8_t code = image_code(s);
    const Vec3 shift = image_shift(code);
    for (std::uint32_t q = cells.start[cc]; q < cells.start[cc + 1]; ++q) {
      const std::uint32_t j = cells.list[q];
      if (j <= i) continue;
      if (body_of_[i] >= 0 && body_of_[i] == body_of_[j]) continue;
      const double rij = radius_[i] + radius_[j];
      // R_i + R_j + gap_max + skin bounds every pair's range (R* ≤ R_max), so the JKR
      // length (a cube root) is computed only for candidates within it.
      const double bound = rij + gap_max + skin_;
      // The pair's vector: x_i − x_j − (s + w_i − w_j)·period, members wrapped w periods.
      std::uint8_t code_ij = code;
      Vec3 shift_ij = shift;
      if (!member_wrap.empty()) {
        int t[3];
        for (int a = 0; a < 3; ++a) t[a] = s[a] + member_wrap[i][a] - member_wrap[j][a];
        if (std::abs(t[0]) > 1 || std::abs(t[1]) > 1 || std::abs(t[2]) > 1)
          throw InputError("periodic", fmt::format("the period is too short for the clumps: particles {} and {} "
                                                   "meet more than one period apart", id_of_[i], id_of_[j]));
        code_ij = image_code(t);
        shift_ij = image_shift(code_ij);
      }
      const double d2 = (x_[i] - x_[j] - shift_ij).squaredNorm();
      if (!(d2 < bound * bound)) continue;
      const PairConstants& k = table_.pair(material_[i], material_[j]);
      const double gap = -jkr::scaled_gap_min * jkr_length_of(k, effective_radius(radius_[i], radius_[j]));
      const double cut = rij + gap + skin_;
      if (d2 < cut * cut) row.emplace_back(j, code_ij);
    }
  });
}

// Row i's sorted partners into b, each with the history of the same pair in the old list (rows
// 0 .. n_old − 1), if it was there.
[[gnu::always_inline]] inline void System::append_row_pairs(std::size_t i, const RowCandidates& row, std::size_t n_old,
                                                            PairRows& b) const {
  const bool plain = plain_pairs_;
  std::size_t q_old = i < n_old ? row_start_[i] : 0, q_end = i < n_old ? row_start_[i + 1] : 0;
  for (const auto& [j, code] : row) {
    b.pj.push_back(j);
    b.ps.push_back(code);
    while (q_old < q_end && pair_j_[q_old] < j) ++q_old;
    const bool kept = q_old < q_end && pair_j_[q_old] == j;
    if (plain) {  // the plain kernel's contact range is R_i + R_j and its history the spring alone
      b.psp.push_back(kept ? pair_spring_[q_old] : Vec3::Zero());
      continue;
    }
    b.pa.push_back(kept ? pair_active_[q_old] : 0);
    const PairConstants& k = table_.pair(material_[i], material_[j]);
    const double len = jkr_length_of(k, effective_radius(radius_[i], radius_[j]));
    const double cut = radius_[i] + radius_[j] - jkr::scaled_gap_min * len;
    b.pc.push_back(cut * cut);
    b.pl.push_back(len);
    b.ph.push_back(kept ? pair_hist_[q_old] : ContactHistory{});
  }
}

// Share `share`'s pairs b into the joined list at its rows' offsets row_start.
void System::join_pair_share(std::size_t n, std::size_t share, std::size_t n_shares, const PairRows& b,
                             const std::vector<std::uint32_t>& row_start, PairRows& list) {
  const std::size_t i0 = share * n / n_shares, i1 = (share + 1) * n / n_shares, at = row_start[i0];
  for (std::size_t i = i0; i < i1; ++i)
    std::fill(list.pi.begin() + row_start[i], list.pi.begin() + row_start[i + 1], static_cast<std::uint32_t>(i));
  std::copy(b.pj.begin(), b.pj.end(), list.pj.begin() + at);
  std::copy(b.ps.begin(), b.ps.end(), list.ps.begin() + at);
  std::copy(b.psp.begin(), b.psp.end(), list.psp.begin() + at);
  std::copy(b.pa.begin(), b.pa.end(), list.pa.begin() + at);
  std::copy(b.pc.begin(), b.pc.end(), list.pc.begin() + at);
  std::copy(b.pl.begin(), b.pl.end(), list.pl.begin() + at);
  std::copy(b.ph.begin(), b.ph.end(), list.ph.begin() + at);
}

// The list's transpose: the pairs whose second particle is j, tr_pair_[tr_start_[j] .. tr_start_[j + 1]).
void System::build_transpose() {
  const std::size_t n = x_.size();
  tr_start_.assign(n + 1, 0);
  for (std::uint32_t j : pair_j_) ++tr_start_[j + 1];
  std::partial_sum(tr_start_.begin(), tr_start_.end(), tr_start_.begin());
  tr_pair_.resize(pair_j_.size());
  std::vector<std::uint32_t> fill(tr_start_.begin(), tr_start_.end() - 1);
  for (std::size_t p = 0; p < pair_j_.size(); ++p) tr_pair_[fill[pair_j_[p]]++] = static_cast<std::uint32_t>(p);
}

// The step's lists for the new pair list: moving_, force_rows_ (the others' F and T zeroed), each
// group's members with a pair and the pose it was built at; the force shares are made anew.
void System::choose_moving_and_force_rows() {
  const std::size_t n = x_.size();
  moving_.clear();
  force_rows_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const auto i32 = static_cast<std::uint32_t>(i);
    if (!fixed_[i] || (group_of_[i] < 0 && v_[i].squaredNorm() > 0.0)) moving_.push_back(i32);
    if (group_of_[i] < 0 || row_start_[i + 1] > row_start_[i] || tr_start_[i + 1] > tr_start_[i]) {
      force_rows_.push_back(i32);
    } else {
      f_[i].setZero();
      t_[i].setZero();
      roll_moment_[i] = 0.0;
    }
  }
  for (KinematicGroup& g : groups_) {
    g.near.clear();
    g.origin_built = g.origin;
    g.turned_built = g.turned;
  }
  for (const std::uint32_t i : force_rows_)
    if (group_of_[i] >= 0) groups_[group_of_[i]].near.push_back(i);
  force_share_.clear();
}

}  // namespace demcal::dem
