// System's forces: compute_forces, its plain-kernel and general-law passes, plane-wall and mesh contacts.
#include "demcal/dem/system.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <omp.h>

#include "system_internal.hpp"
#include "system_plain_kernel.hpp"

namespace demcal::dem {

using detail::flat_half_kick;
using detail::jkr_length_of;
using detail::parallel_threshold;
using detail::PlainPairInputs;
using detail::plain_hertz_pairs;
using detail::rigid_velocity;

// The half-kicks of free spheres moved by F/m + g alone, over flat arrays (3 doubles a particle),
// so that GCC vectorises them: v += Δt/2·(F/m + g) (v unchanged where 1/m = 0, a fixed sphere with
// a velocity), ω += Δt/2·T/I then type A's slowing, as System::half_kick.
struct FlatKickArrays {
  double* x;
  double* v;
  double* w;
  const double* f;
  const double* t;
  const double* x_build;
  const double* inv_mass;
  const double* inv_inertia;
  const double* roll_moment;
  double half;
  Vec3 g;
};

namespace {
// An array of Vec3 (or of PlainPairResult) as plain doubles, for the vectorised loops.
template <class V>
auto flat(V& v) {
  using D = std::conditional_t<std::is_const_v<std::remove_pointer_t<decltype(v.data())>>, const double, double>;
  return reinterpret_cast<D*>(v.data());
}

// Four doubles as one vector (GCC's vector extension: one AVX register where the build has AVX),
// for the plain kernel's row sums.
using Quad = double __attribute__((vector_size(32)));
// One pair's result (System::PlainPairResult's line: F, δ, n × F_t, 0) into a row's sums (F, ·)
// and (T, ·): F ± the pair's force on i, T −= (R − δ/2)·(n × F_t) with R the row particle's
// radius: two loads and three vector operations per pair; lane 3 of f collects ±δ and is not used.
template <bool j_side>
[[gnu::always_inline]] inline void add_pair_result(const double* line, double r, Quad& f, Quad& t) {
  Quad a, m;
  std::memcpy(&a, line, sizeof a);
  std::memcpy(&m, line + 4, sizeof m);
  f = j_side ? f - a : f + a;
  t -= (r - 0.5 * a[3]) * m;
}
inline Quad quad(const Vec3& v) { return Quad{v[0], v[1], v[2], 0.0}; }
inline Vec3 vec3(const Quad& q) { return Vec3(q[0], q[1], q[2]); }

// How many rows ahead the row pass fetches a particle's wall histories: 16 rows take several
// memory latencies, so the fetch has arrived when its row is summed.
constexpr std::size_t wall_prefetch_rows = 16;
// One of the two half-kicks over particles [i0, i1). The opening one (opening = true) also drifts,
// x += Δt·v, and returns the largest |x − x_build|² [m²]; the closing one returns 0 if x, v and ω
// of every particle are finite, else 1 (by the sum of u − u, which is NaN for a non-finite u).
template <bool opening, bool implicit_rolling>
double flat_half_kicks_with(const FlatKickArrays& a, std::size_t i0, std::size_t i1, double dt) {
  double result = 0.0;
  double* __restrict x = a.x;
  double* __restrict v = a.v;
  double* __restrict w = a.w;
  const double* __restrict f = a.f;
  const double* __restrict t = a.t;
  const double* __restrict xb = a.x_build;
  const double* __restrict im = a.inv_mass;
  const double* __restrict ii = a.inv_inertia;
  const double* __restrict rm = a.roll_moment;
#pragma omp simd reduction(max : result)
  for (std::size_t i = i0; i < i1; ++i) {
    flat_half_kick<implicit_rolling>(v + 3 * i, w + 3 * i, f + 3 * i, t + 3 * i, im[i], ii[i], implicit_rolling ? rm[i] : 0.0,
                                      a.half, a.g);
    double r = 0.0;
    for (int c = 0; c < 3; ++c) {
      if constexpr (opening) {
        x[3 * i + c] += dt * v[3 * i + c];
        const double d = x[3 * i + c] - xb[3 * i + c];
        r += d * d;
      } else {
        r += (x[3 * i + c] - x[3 * i + c]) + (v[3 * i + c] - v[3 * i + c]) + (w[3 * i + c] - w[3 * i + c]);
      }
    }
    // The closing kick's r is NaN if anything is not finite; as 1 it survives the max reduction.
    result = std::max(result, opening ? r : (r == 0.0 ? 0.0 : 1.0));
  }
  return result;
}
// Without implicit type A (roll_moment null) the kick skips its per-particle square root.
template <bool opening>
double flat_half_kicks(const FlatKickArrays& a, std::size_t i0, std::size_t i1, double dt) {
  return a.roll_moment ? flat_half_kicks_with<opening, true>(a, i0, i1, dt) : flat_half_kicks_with<opening, false>(a, i0, i1, dt);
}
}  // namespace

FlatKickArrays System::flat_kick_arrays() {
  return FlatKickArrays{flat(x_), flat(v_), flat(w_), flat(f_), flat(t_), flat(x_build_),
                        inv_mass_.data(), inv_inertia_.data(), implicit_rolling_ ? roll_moment_.data() : nullptr, 0.5 * dt_,
                        options_.gravity};
}

[[gnu::always_inline]] inline bool System::near_a_plane_wall(std::size_t i) const {
  const std::size_t nw = walls_.size();
  for (std::size_t k = 0; k < nw; ++k) {
    const std::size_t s = i * nw + k;
    if (wall_active_[s] || wall_overlap(i, walls_[k]) > jkr::scaled_gap_min * wall_jkr_len_[s]) return true;
  }
  return false;
}

[[gnu::always_inline]] inline bool System::near_a_mesh(std::size_t i) const {
  const std::size_t nm = meshes_.size();
  if (!mesh_near_valid_) return nm > 0;
  for (std::size_t k = 0; k < nm; ++k)
    if (mesh_near_[i * nm + k]) return true;
  return false;
}

ContactInput System::wall_contact_input(std::size_t i, const Vec3& normal, double overlap, const Vec3& v_wall,
                                        double jkr_length) const {
  ContactInput in;
  in.n = normal;
  in.overlap = overlap;
  in.r_eff = radius_[i];
  in.lever_i = radius_[i] - 0.5 * overlap;
  in.lever_j = 0.0;
  in.w_i = w_[i];
  in.w_j = Vec3::Zero();
  in.v_rel = v_[i] - in.lever_i * w_[i].cross(normal) - v_wall;
  in.inv_mass_i = inv_mass_[i];
  in.inv_mass_j = 0.0;
  in.inv_inertia_i = inv_inertia_[i];
  in.inv_inertia_j = 0.0;
  in.dt = dt_;
  in.jkr_length = jkr_length;
  return in;
}

void System::add_plane_walls(std::size_t i, Vec3& f, Vec3& t, double& moment, double& worst, std::size_t& count) {
  const std::size_t nw = walls_.size();
  const double ri = radius_[i];
  for (std::size_t k = 0; k < nw; ++k) {
    const PlaneWall& wall = walls_[k];
    const std::size_t s = i * nw + k;
    const double len = wall_jkr_len_[s];
    const double overlap = wall_overlap(i, wall);
    bool act = false;
    ContactOutput out;
    ContactInput in;
    if (overlap > jkr::scaled_gap_min * len) {
      worst = std::max(worst, overlap / ri);
      const Vec3 contact_point = x_[i] - (ri - 0.5 * overlap) * wall.normal;
      in = wall_contact_input(i, wall.normal, overlap, rigid_velocity(wall, contact_point), len);
      act = evaluate_contact(table_.pair(material_[i], wall.material), in, wall_hist_[s], out);
    } else if (wall_active_[s]) {
      wall_hist_[s] = ContactHistory{};
    }
    wall_active_[s] = act;
    if (act) {
      f += out.force;
      t += out.roll_torque_i - in.lever_i * in.n.cross(out.force);
      moment += out.roll_moment_i;
      wall_slot_[s] = out.force;
      ++count;
    } else {
      wall_slot_[s].setZero();
    }
  }
}

// The history of this contact at the last step: on the same triangle, or else on a triangle of the
// same mesh that no contact of this step is on, whose normal was within mesh_smooth_angle of this one.
ContactHistory System::carried_mesh_history(const std::vector<MeshContactState>& hist, const MeshContactState& now,
                                            const std::vector<MeshContact>& contacts) {
  static const double min_cos = std::cos(mesh_smooth_angle);
  const MeshContactState* best = nullptr;
  double best_cos = min_cos;
  for (const auto& h : hist) {
    if (h.mesh != now.mesh) continue;
    if (h.triangle == now.triangle) return h.history;
    const bool still_touched = std::any_of(contacts.begin(), contacts.end(), [&](const MeshContact& c) { return c.triangle == static_cast<int>(h.triangle); });
    const double c = h.normal.dot(now.normal);
    if (!still_touched && c >= best_cos) best = &h, best_cos = c;
  }
  return best ? best->history : ContactHistory{};
}

void System::add_mesh_contacts(std::size_t i, Vec3& f, Vec3& t, double& moment, double& worst,
                               std::size_t& count) {
  // The plain kernel's rows call this on every row, without testing first: their loop is kept short of
  // extra work for its registers (docs/dem-kernel.md); the general law's rows test near_a_mesh before.
  if (!near_a_mesh(i)) return;
  const std::size_t nm = meshes_.size();
  const double ri = radius_[i];
  for (std::size_t k = 0; k < nm; ++k) {
    Vec3& slot = mesh_slot_[i * nm + k];
    slot.setZero();
    const auto& box = mesh_box_[k];
    const bool near = (!mesh_near_valid_ || mesh_near_[i * nm + k]) &&
                      (x_[i].array() >= box.first.array()).all() && (x_[i].array() <= box.second.array()).all();
    auto& hist = mesh_hist_[i];
    if (!near) {
      if (!hist.empty())
        std::erase_if(hist, [&](const MeshContactState& c) { return c.mesh == k; });
      continue;
    }
    const MeshWall& mw = meshes_[k];
    const PairConstants& pc = table_.pair(material_[i], mw.material);
    const double len = mesh_jkr_len_[i * nm + k];
    const double range = -jkr::scaled_gap_min * len;
    // Per thread and reused: a step's mesh contacts allocate nothing once these have grown.
    thread_local TriangleMesh::ContactScratch scratch;
    thread_local std::vector<MeshContactState> kept;
    kept.clear();
    const auto& contacts = mw.mesh.sphere_contacts(x_[i], ri, range, scratch);
    for (const MeshContact& mc : contacts) {
      const double overlap = ri - mc.distance;
      if (!(overlap > jkr::scaled_gap_min * len)) continue;
      MeshContactState state{static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(mc.triangle), ContactHistory{}, mc.normal};
      state.history = carried_mesh_history(hist, state, contacts);
      worst = std::max(worst, overlap / ri);
      const ContactInput in = wall_contact_input(i, mc.normal, overlap, rigid_velocity(mw, mc.point), len);
      ContactOutput out;
      if (!evaluate_contact(pc, in, state.history, out)) continue;
      f += out.force;
      t += out.roll_torque_i - in.lever_i * in.n.cross(out.force);
      moment += out.roll_moment_i;
      slot += out.force;
      ++count;
      state.overlap = overlap;
      state.force = out.force;
      kept.push_back(state);
    }
    std::erase_if(hist, [&](const MeshContactState& c) { return c.mesh == k; });
    hist.insert(hist.end(), kept.begin(), kept.end());
  }
}

// What one call of compute_forces hands to its passes, inside or outside the parallel region.
struct System::ForcePass {
  const FlatKickArrays& kick;
  const PlainPairInputs& plain_in;
  const std::array<Vec3, 27>& shifts;  // image_shift of every image code
  const double* pair_lines;            // pair_out_ as doubles, 8 a line
  double dt;
  std::size_t nw, nm, n_rows, n_shares;
  bool parallel, plain, closing_kick, opening_kick;
};

bool System::compute_forces(bool closing_kick, bool opening_kick) {
  const std::size_t n = x_.size(), nw = walls_.size(), nm = meshes_.size();
  prepare_wall_and_mesh_contacts();
  std::array<Vec3, 27> shifts;
  for (int c = 0; c < 27; ++c) shifts[c] = image_shift(static_cast<std::uint8_t>(c));
  const double dt = dt_;
  const int nt = team_size();
  // Plain Hertz–Mindlin between particles (no JKR, e(v) or rolling in any pair, plain_pairs_): a
  // first pass evaluates every pair on its own, vectorised across pairs (plain_hertz_pairs), and the
  // row passes below only sum its results. Walls and meshes keep the general law (a few % of the
  // contacts).
  const bool plain = plain_pairs_;
  const std::size_t n_rows = force_rows_.size();
  const std::size_t n_pairs = pair_j_.size();
  const bool parallel = n_rows >= parallel_threshold && nt > 1;
  const std::size_t n_shares = parallel ? static_cast<std::size_t>(nt) : 1;
  if (force_share_.size() != n_shares + 1) split_force_rows(n_shares);
  // The plain kernel's results: a line per pair, then the copies of the cross lines.
  if (plain) pair_out_.resize(n_pairs + cross_lines_.size()), pair_spring_next_.resize(n_pairs);
  alignas(32) std::array<double, 4 * 27> shift_quads;  // the shifts as the pair blocks load them
  if (plain)
    for (int c = 0; c < 27; ++c)
      for (int a = 0; a < 4; ++a) shift_quads[4 * c + a] = a < 3 ? shifts[c][a] : 0.0;
  const PlainPairInputs plain_in{{pair_i_.data(), pair_j_.data(), pair_shift_.data(), shift_quads.data(),
                                  flat(x_), flat(v_), flat(w_), radius_inv_mass_.data()},
                                 material_.data(), &table_.pair(0, 0), table_.size(), dt,
                                 flat(pair_spring_), flat(pair_spring_next_), flat(pair_out_)};
  reset_force_chunks(n_shares);
  // The kernel stores and add_pair_result reads the line by offset: (F, δ) at 0, n × F_t at 4.
  static_assert(offsetof(PlainPairResult, overlap) == 3 * sizeof(double) &&
                offsetof(PlainPairResult, moment) == 4 * sizeof(double) && sizeof(PlainPairResult) == 8 * sizeof(double));
  const double* pair_lines = flat(pair_out_);
  // The closing kick runs over each chunk of rows, which are then particles (every particle has a
  // row and force_rows_ is 0, 1, …, n − 1), right after its last sums: the thread kicks the
  // particles whose forces it has just made, while the rows of the others read only pair results
  // (the plain kernel's, or the general law's pair slots in pass 2) and their own particles.
  if (closing_kick && !(n_rows == n && moving_.size() == n && bodies_.empty()))
    throw std::logic_error("compute_forces: the fused closing kick needs every particle a moving free sphere");
  if (opening_kick && !closing_kick) throw std::logic_error("compute_forces: the fused opening kick comes with the closing one");
  const FlatKickArrays kick = flat_kick_arrays();
  drift_slots_.resize(n_shares);
  const ForcePass pass{kick, plain_in, shifts, pair_lines, dt, nw, nm, n_rows, n_shares,
                       parallel, plain, closing_kick, opening_kick};
  double worst = 0.0, probe = 0.0;
  std::size_t count = 0;
  if (parallel) {
#pragma omp parallel num_threads(nt) reduction(max : worst, probe) reduction(+ : count)
    run_force_passes(pass, worst, count, probe);
  } else {
    run_force_passes(pass, worst, count, probe);
  }
  if (opening_kick && !drift_within_skin(n_shares)) return false;
  if (plain) std::swap(pair_spring_, pair_spring_next_);
  worst_overlap_ratio_ = worst;
  contact_count_ = count;
  if (closing_kick) non_finite_ = !(probe == 0.0);
  return true;
}

// The meshes' search grids (after a mesh moved or a larger sphere came), and the JKR lengths of
// every particle with every wall and mesh (after particles, walls or meshes were added).
void System::prepare_wall_and_mesh_contacts() {
  const std::size_t n = x_.size(), nw = walls_.size(), nm = meshes_.size();
  if (nm > 0 && mesh_reach_ < 0.0) prepare_meshes();
  if (mesh_jkr_len_.size() != n * nm) {
    mesh_jkr_len_.resize(n * nm);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < nm; ++k)
        mesh_jkr_len_[i * nm + k] = jkr_length_of(table_.pair(material_[i], meshes_[k].material), radius_[i]);
  }
  if (wall_jkr_len_.size() != n * nw) {
    wall_jkr_len_.resize(n * nw);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < nw; ++k)
        wall_jkr_len_[i * nw + k] = jkr_length_of(table_.pair(material_[i], walls_[k].material), radius_[i]);
  }
}

// Every parallel loop over particles gives each thread one contiguous share (the same in every
// loop: the force passes' shares force_share_, which the flat kicks use too), and the plain
// kernel runs over the pairs of the same shares of rows, so that a thread reads the positions,
// velocities, forces and pair results it wrote itself, not lines another core has just written.
// The shares are of equal work, not of equal rows: rows in cell order put a heap's dense bottom
// on the first thread and its sparse top on the last. A row weighs 2 + 4·(its pairs) + (its j
// sides), since a pair of its own costs its force (the plain kernel's or the general law's) and a
// j side only a sum. Each loop then runs its shares with work stealing (core::StealingShares),
// which evens out what the weights miss and a vCPU that is slower for a while.
void System::split_force_rows(std::size_t n_shares) {
  const std::size_t n_rows = force_rows_.size();
  auto weight = [&](std::size_t r) {
    const std::size_t i = force_rows_[r];
    return 2.0 + 4.0 * (row_start_[i + 1] - row_start_[i]) + (tr_start_[i + 1] - tr_start_[i]);
  };
  double total = 0.0;
  for (std::size_t r = 0; r < n_rows; ++r) total += weight(r);
  force_share_.assign(n_shares + 1, n_rows);
  force_share_[0] = 0;
  double sum = 0.0;
  for (std::size_t r = 0, k = 1; r < n_rows && k < n_shares; ++r) {
    sum += weight(r);
    while (k < n_shares && sum >= total * static_cast<double>(k) / static_cast<double>(n_shares)) force_share_[k++] = r + 1;
  }
  if (plain_pairs_) place_cross_lines(n_shares);
}

// The plain kernel goes in chunks of 512 pairs (those of the row shares), rows in chunks of 128;
// serial, each loop is one call over everything. Nothing is allocated here: a small system's step
// (a falling seed's) is so short that making the shares anew would be a large part of it.
void System::reset_force_chunks(std::size_t n_shares) {
  const std::size_t n_rows = force_rows_.size();
  const std::size_t n_pairs = pair_j_.size();
  auto row_share = [&](std::size_t c) { return force_share_[c]; };
  row_chunks_.reset(n_shares, 128, row_share);
  if (plain_pairs_) {
    kernel_chunks_.reset(n_shares, 512, [&](std::size_t c) {
      return force_share_[c] < n_rows ? std::size_t{row_start_[force_rows_[force_share_[c]]]} : n_pairs;
    });
  } else {
    j_side_chunks_.reset(n_shares, 128, row_share);
  }
}

// Whether the list still holds after the fused opening kick: the largest drift of any share's
// particles (drift_slots_), against the skin.
bool System::drift_within_skin(std::size_t n_shares) const {
  double max_disp2 = 0.0;
  for (std::size_t s = 0; s < n_shares; ++s) max_disp2 = std::max(max_disp2, drift_slots_[s].max_disp2);
  return list_holds_after(max_disp2);
}

// Pass 1, by rows: particle i owns its row, so its side of every pair (and its walls) is
// summed without races; the general law puts the j side in the pair's slot, and pass 2 adds the
// j sides through the transpose list (the plain kernel's are all known before pass 1, which
// adds them itself). The order of every sum is fixed, and no pair's result
// depends on another's, so any thread count gives the same bits.
// The passes are orphaned work-sharing loops: a small system calls them outside any parallel
// region, because a one-thread OpenMP team still pays futex calls at every barrier, many times
// the force work of a single falling seed. Every thread of the region calls
// this once; worst, count and probe are its own (the region's reductions).
void System::run_force_passes(const ForcePass& c, double& worst, std::size_t& count, double& probe) {
  const std::size_t me = c.parallel ? static_cast<std::size_t>(omp_get_thread_num()) : 0;
  const auto team = static_cast<std::uint32_t>(c.parallel ? omp_get_num_threads() : 1);
  // The opening kick goes over the same shares as the passes (rows are particles here), a share per
  // thread without stealing: a chunk taken by the other thread would have its lines read back by
  // its owner in the kernel straight after. Each share's largest drift goes to its slot, and every thread
  // decides from all slots, after the barrier, whether the list still holds.
  if (c.opening_kick) {
    for (std::size_t s = me; s < c.n_shares; s += team)
      drift_slots_[s].max_disp2 = flat_half_kicks<true>(c.kick, force_share_[s], force_share_[s + 1], c.dt);
    pass_barrier_.arrive_and_wait(team);
    if (!drift_within_skin(c.n_shares)) return;
  }
  if (c.plain) {
    plain_kernel_pass(c, me, worst, count);
    pass_barrier_.arrive_and_wait(team);
    plain_row_pass(c, me, worst, count, probe);
    return;
  }
  general_row_pass(c, me, worst, count);
  // Pass 2: the j sides, once every pair's slot is written.
  pass_barrier_.arrive_and_wait(team);
  j_side_pass(c, me, probe);
}

// The plain kernel over thread me's chunks of pairs.
void System::plain_kernel_pass(const ForcePass& c, std::size_t me, double& worst, std::size_t& count) {
  kernel_chunks_.run(me, [&](std::size_t p0, std::size_t p1) {
    // One material: the pair constants are the same in every lane (no gathers for them).
    if (table_.size() == 1) plain_hertz_pairs<true>(c.plain_in, p0, p1, worst, count);
    else plain_hertz_pairs<false>(c.plain_in, p0, p1, worst, count);
    // This chunk's cross lines, copied while this core still holds them in its cache.
    auto cl = std::lower_bound(cross_lines_.begin(), cross_lines_.end(), p0,
                               [](const CrossLine& a, std::size_t p) { return a.pair < p; });
    for (; cl != cross_lines_.end() && cl->pair < p1; ++cl)
      std::memcpy(&pair_out_[cl->copy], &pair_out_[cl->pair], sizeof(PlainPairResult));
  });
}

// The plain kernel's rows: a row sums its own pairs' lines, its walls and meshes, then its
// j sides (the order the general law's two passes add them in). The general law's body is
// not in this loop: inlined, it left the loop short of registers (its sums went through the
// stack).
void System::plain_row_pass(const ForcePass& c, std::size_t me, double& worst, std::size_t& count, double& probe) {
  row_chunks_.run(me, [&](std::size_t r0, std::size_t r1) {
    for (std::size_t r = r0; r < r1; ++r) sum_plain_row(c, r, worst, count);
    if (c.closing_kick) probe = std::max(probe, flat_half_kicks<false>(c.kick, r0, r1, 0.0));
  });
}

// Row r's force and torque from the plain kernel's lines, its walls and meshes.
[[gnu::always_inline]] inline void System::sum_plain_row(const ForcePass& c, std::size_t r, double& worst,
                                                         std::size_t& count) {
  const std::size_t nw = c.nw, nm = c.nm, n_rows = c.n_rows;
  const double* pair_lines = c.pair_lines;
  const std::size_t i = force_rows_[r];
  // The wall histories (72 B a particle and wall) of a bed's floor layer are every ~8th
  // particle's, read once a step, and in a large bed they have left the cache by then; fetched
  // some rows ahead, they are there when the row needs them. The first wall's entry: its spring
  // (first bytes) and its last fields. Only in the plain kernel's rows, where it was shown to help
  // (experiments/kernel-split/README.md).
  if (nw > 0 && r + wall_prefetch_rows < n_rows) {
    const auto* ahead = reinterpret_cast<const char*>(&wall_hist_[force_rows_[r + wall_prefetch_rows] * nw]);
    __builtin_prefetch(ahead);
    __builtin_prefetch(ahead + sizeof(ContactHistory) - 1);
  }
  const double ri = radius_[i];
  Quad fq{}, tq{};
  double moment = 0.0;  // walls only: the plain kernel's pairs have no rolling friction
  for (std::uint32_t p = row_start_[i]; p < row_start_[i + 1]; ++p)
    add_pair_result<false>(pair_lines + 8 * std::size_t{p}, ri, fq, tq);
  if (group_of_[i] < 0) {  // a glued bed does not touch the walls it is glued to
    const bool walls = nw > 0 && near_a_plane_wall(i);
    if (walls || nm > 0) {
      Vec3 f = vec3(fq), t = vec3(tq);
      if (walls) add_plane_walls(i, f, t, moment, worst, count);
      if (nm > 0) add_mesh_contacts(i, f, t, moment, worst, count);
      fq = quad(f), tq = quad(t);
    }
  }
  for (std::uint32_t q = tr_start_[i]; q < tr_start_[i + 1]; ++q)
    add_pair_result<true>(pair_lines + 8 * std::size_t{tr_line_[q]}, ri, fq, tq);
  f_[i] = vec3(fq);
  t_[i] = vec3(tq);
  roll_moment_[i] = moment;
}

// The general law's pass 1 over thread me's chunks of rows.
void System::general_row_pass(const ForcePass& c, std::size_t me, double& worst, std::size_t& count) {
  row_chunks_.run(me, [&](std::size_t r0, std::size_t r1) {
    for (std::size_t r = r0; r < r1; ++r) {
      const std::size_t i = force_rows_[r];
      Vec3 f = Vec3::Zero(), t = Vec3::Zero();
      double moment = 0.0;
      add_general_pairs(c, i, f, t, moment, worst, count);
      if (group_of_[i] < 0) {  // a glued bed does not touch the walls it is glued to
        if (c.nw > 0 && near_a_plane_wall(i)) add_plane_walls(i, f, t, moment, worst, count);
        if (c.nm > 0 && near_a_mesh(i)) add_mesh_contacts(i, f, t, moment, worst, count);
      }
      f_[i] = f;
      t_[i] = t;
      roll_moment_[i] = moment;
    }
  });
}

// Row i's pairs under the general law: i's side into f and t, the j side into the pair's slot.
[[gnu::always_inline]] inline void System::add_general_pairs(const ForcePass& c, std::size_t i, Vec3& f, Vec3& t,
                                                             double& moment, double& worst, std::size_t& count) {
  const std::array<Vec3, 27>& shifts = c.shifts;
  const double dt = c.dt;
  const Vec3 xi = x_[i], vi = v_[i], wi = w_[i];
  const double ri = radius_[i];
  const std::uint32_t mi = material_[i];
  for (std::uint32_t p = row_start_[i]; p < row_start_[i + 1]; ++p) {
    const std::uint32_t j = pair_j_[p];
    const Vec3 d = xi - x_[j] - shifts[pair_shift_[p]];
    const double dist2 = d.squaredNorm();
    if (dist2 >= pair_cut2_[p]) {
      if (pair_active_[p]) {
        pair_hist_[p] = ContactHistory{};
        pair_active_[p] = 0;
      }
      continue;
    }
    const double rj = radius_[j];
    const double dist = std::sqrt(dist2);
    ContactInput in;
    in.n = d / dist;
    in.overlap = ri + rj - dist;
    worst = std::max(worst, in.overlap / std::min(ri, rj));
    in.r_eff = ri * rj / (ri + rj);
    in.lever_i = ri - 0.5 * in.overlap;
    in.lever_j = rj - 0.5 * in.overlap;
    in.w_i = wi;
    in.w_j = w_[j];
    in.v_rel = vi - v_[j] - in.lever_i * wi.cross(in.n) - in.lever_j * in.w_j.cross(in.n);
    in.inv_mass_i = inv_mass_[i];
    in.inv_mass_j = inv_mass_[j];
    in.inv_inertia_i = inv_inertia_[i];
    in.inv_inertia_j = inv_inertia_[j];
    in.dt = dt;
    in.jkr_length = pair_jkr_len_[p];
    ContactOutput out;
    const bool act = evaluate_contact(table_.pair(mi, material_[j]), in, pair_hist_[p], out);
    pair_active_[p] = act;
    if (act) {
      const Vec3 nxf = in.n.cross(out.force);
      f += out.force;
      t += out.roll_torque_i - in.lever_i * nxf;
      moment += out.roll_moment_i;
      pair_slot_[p] = PairSlot{-out.force, out.roll_torque_j - in.lever_j * nxf, out.roll_moment_j};
      ++count;
    }
  }
}

// Pass 2 of the general law over thread me's chunks of rows: each row adds its j sides.
void System::j_side_pass(const ForcePass& c, std::size_t me, double& probe) {
  j_side_chunks_.run(me, [&](std::size_t r0, std::size_t r1) {
    for (std::size_t r = r0; r < r1; ++r) {
      const std::size_t i = force_rows_[r];
      Vec3 f = f_[i], t = t_[i];
      double moment = roll_moment_[i];
      for (std::uint32_t q = tr_start_[i]; q < tr_start_[i + 1]; ++q) {
        const std::uint32_t p = tr_pair_[q];
        if (pair_active_[p]) {
          f += pair_slot_[p].force_j;
          t += pair_slot_[p].torque_j;
          moment += pair_slot_[p].roll_moment_j;
        }
      }
      f_[i] = f;
      t_[i] = t;
      roll_moment_[i] = moment;
    }
    if (c.closing_kick) probe = std::max(probe, flat_half_kicks<false>(c.kick, r0, r1, 0.0));
  });
}

}  // namespace demcal::dem
