#include "demcal/dem/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <exception>
#include <fmt/format.h>
#include <limits>
#include <numeric>
#include <type_traits>
#include <omp.h>

#include "demcal/core/error.hpp"
#include "demcal/dem/pair_block.hpp"
#include "demcal/dem/time_step.hpp"

namespace demcal::dem {

using core::InputError;

// The half-kicks of free spheres moved by F/m + g alone, over flat arrays (3 doubles a particle),
// so that GCC vectorises them: v += Δt/2·(F/m + g) (v unchanged where 1/m = 0, a fixed sphere with
// a velocity), ω += Δt/2·T/I, as System::half_kick.
struct FlatKickArrays {
  double* x;
  double* v;
  double* w;
  const double* f;
  const double* t;
  const double* x_build;
  const double* inv_mass;
  const double* inv_inertia;
  double half;
  Vec3 g;
};

namespace {
// s_δ of a pair (0 if it has no cohesion): the only cube root of the JKR law, cached per pair.
double jkr_length_of(const PairConstants& k, double r_eff) {
  return k.params.normal == NormalModel::jkr && k.params.surface_energy > 0.0
             ? jkr::length_scale(k.e_star, r_eff, k.params.surface_energy)
             : 0.0;
}
constexpr std::uint8_t no_shift = 13;  // code of (0,0,0) in (sx+1) + 3(sy+1) + 9(sz+1)
// The image code of periodic shifts s ∈ {−1, 0, 1}³ (System::image_shift turns it back into a vector).
std::uint8_t image_code(const int s[3]) {
  return static_cast<std::uint8_t>((s[0] + 1) + 3 * (s[1] + 1) + 9 * (s[2] + 1));
}
// Velocity of the point x of something moving rigidly like a PlaneWall (a wall, a mesh, a kinematic
// group): v + ω × (x − pivot) [m/s].
template <class Rigid>
Vec3 rigid_velocity(const Rigid& r, const Vec3& x) {
  return r.velocity + r.angular_velocity.cross(x - r.pivot);
}
// Below this many particles a parallel region costs more than it saves (results are identical).
constexpr std::size_t parallel_threshold = 256;
// The threads of the parallel loops: SystemOptions::threads, or OpenMP's default when 0.
int thread_count(const SystemOptions& o) { return o.threads > 0 ? o.threads : omp_get_max_threads(); }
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

// How many rows ahead the row pass fetches a particle's wall histories: a plain bed's row takes
// 30–60 ns (perf's share of a step), so 16 rows are several memory latencies.
constexpr std::size_t wall_prefetch_rows = 16;
// One particle's half-kick (System::half_kick's and the flat kicks'); v, w, f, t point at its 3
// components.
[[gnu::always_inline]] inline void flat_half_kick(double* v, double* w, const double* f, const double* t, double im,
                                                  double ii, double h, const Vec3& g) {
  const bool moves = im > 0.0;
  for (int c = 0; c < 3; ++c) {
    const double kicked = v[c] + h * (f[c] * im + g[c]);
    v[c] = moves ? kicked : v[c];
    w[c] += (h * ii) * t[c];
  }
}
// One of the two half-kicks over particles [i0, i1). The opening one (opening = true) also drifts,
// x += Δt·v, and returns the largest |x − x_build|² [m²]; the closing one returns 0 if x, v and ω
// of every particle are finite, else 1 (by the sum of u − u, which is NaN for a non-finite u).
template <bool opening>
double flat_half_kicks(const FlatKickArrays& a, std::size_t i0, std::size_t i1, double dt) {
  double result = 0.0;
  double* __restrict x = a.x;
  double* __restrict v = a.v;
  double* __restrict w = a.w;
  const double* __restrict f = a.f;
  const double* __restrict t = a.t;
  const double* __restrict xb = a.x_build;
  const double* __restrict im = a.inv_mass;
  const double* __restrict ii = a.inv_inertia;
#pragma omp simd reduction(max : result)
  for (std::size_t i = i0; i < i1; ++i) {
    flat_half_kick(v + 3 * i, w + 3 * i, f + 3 * i, t + 3 * i, im[i], ii[i], a.half, a.g);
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

// The plain Hertz–Mindlin law on one contact, each step a select (no branch), so that a loop over
// contacts calling it vectorises: F = (4/3 E*·a·δ − η_n v_n) n + F_t with a = √(R*δ),
// η_n = factor·√(2E*·a·m*), F_t = −8G*a·δ_t − η_t v_t capped at μ_s·F_el [N], as mindlin_tangential
// and rotate_into_plane, written out per component. In two stages, each a loop of the pair kernel
// (see plain_hertz_geometry for why): plain_hertz_spring, then plain_hertz_forces.
//
// Stage 1: from the contact point's relative velocity u and the spring δ_t before the step
// (sx, sy, sz) [m], the elastic normal force F_el, η_n, S_t = 8G*a, v_n, the tangential velocity t
// and the spring turned into the contact plane and advanced by t·Δt.
struct PlainSpring {
  double f_el, eta_n, s_t, vn, tx, ty, tz, sx, sy, sz;
};
[[gnu::always_inline]] inline PlainSpring plain_hertz_spring(const PairConstants& pc, double overlap, double r_eff,
                                                            double m_eff, double nx, double ny, double nz,
                                                            double ux, double uy, double uz, double sx, double sy,
                                                            double sz, double dt) {
  const double e_star = pc.e_star;
  const double a = std::sqrt(r_eff * overlap);  // contact radius
  const double f_el = 4.0 / 3.0 * e_star * a * overlap;
  const double vn = ux * nx + uy * ny + uz * nz;
  const double eta_n = pc.damping_factor * std::sqrt(2.0 * e_star * a * m_eff);
  const double tx = ux - vn * nx, ty = uy - vn * ny, tz = uz - vn * nz;
  // rotate_into_plane: project δ_t onto the contact plane and restore its length, here by the
  // exact factor √(|δ_t|²/|δ_t − (n·δ_t)n|²) (a vector loop evaluates every branch of the
  // scalar law's series-or-exact choice, so the series would only add a division).
  const double before = sx * sx + sy * sy + sz * sz;
  const double c = nx * sx + ny * sy + nz * sz;
  sx -= c * nx, sy -= c * ny, sz -= c * nz;
  const double after = sx * sx + sy * sy + sz * sz;
  const double restore = after > 0.0 ? std::sqrt(before / (after > 0.0 ? after : 1.0)) : 1.0;
  return PlainSpring{f_el, eta_n, 8.0 * pc.g_star * a, vn, tx, ty, tz,
                     sx * restore + tx * dt, sy * restore + ty * dt, sz * restore + tz * dt};
}
// Stage 2: the force on i, n × F_t (its moment per unit lever) and the spring after the step, all
// zero out of contact (on = false).
struct PlainContact {
  double fx, fy, fz, mx, my, mz, sx, sy, sz;
};
[[gnu::always_inline]] inline PlainContact plain_hertz_forces(const PairConstants& pc, bool on, const PlainSpring& k,
                                                             double nx, double ny, double nz) {
  const double eta_t = k.eta_n * pc.tangential_damping_ratio, s_t = k.s_t;
  const double tx = k.tx, ty = k.ty, tz = k.tz;
  const double f_max = pc.params.static_friction * k.f_el;
  double fx = -s_t * k.sx - eta_t * tx, fy = -s_t * k.sy - eta_t * ty, fz = -s_t * k.sz - eta_t * tz;
  const double f2 = fx * fx + fy * fy + fz * fz;
  // Slip: cap |F_t| at μ_s·F_el and reset the spring so that spring + dashpot equal the cap.
  // (Folding these two divisions into one reciprocal makes GCC 12 put the stores below under
  // branches, and then not vectorise the loop at all.)
  const bool slip = f2 > f_max * f_max;
  const double cap = slip ? f_max / std::sqrt(slip ? f2 : 1.0) : 1.0;
  const double inv_st = 1.0 / (s_t > 0.0 ? s_t : 1.0);
  fx *= cap, fy *= cap, fz *= cap;
  // Selects into locals, then one plain store each: a store inside a ?: becomes a masked
  // strided store, which GCC cannot vectorise.
  const double s_new_x = on ? (slip ? -(fx + eta_t * tx) * inv_st : k.sx) : 0.0;
  const double s_new_y = on ? (slip ? -(fy + eta_t * ty) * inv_st : k.sy) : 0.0;
  const double s_new_z = on ? (slip ? -(fz + eta_t * tz) * inv_st : k.sz) : 0.0;
  const double fn = on ? k.f_el - k.eta_n * k.vn : 0.0;
  fx = on ? fx : 0.0, fy = on ? fy : 0.0, fz = on ? fz : 0.0;
  return PlainContact{fn * nx + fx, fn * ny + fy, fn * nz + fz,
                      ny * fz - nz * fy, nz * fx - nx * fz, nx * fy - ny * fx,  // the normal part has no moment
                      s_new_x, s_new_y, s_new_z};
}

// The plain Hertz–Mindlin pair kernel (no JKR, e(v) or rolling in any pair) over pairs [p0, p1),
// vectorised across pairs: each pair reads only its own inputs (copied into a PairBlock, so that
// the reads are unit-stride, not gathers) and writes only its own outputs, so the loops have no
// dependence between iterations and no branch (every condition is a select). Per block of pairs:
// fill_pair_block, plain_hertz_geometry, then the law's two stages (plain_hertz_block).
// Output per pair (System::PlainPairResult, one cache line): the force on i, the overlap δ and
// n × F_t (its moment per unit lever), so the row sums can form the levers R − δ/2 themselves; a pair
// out of contact writes zeros and a zero spring (so this kernel needs no pair_active_ flags).
struct PlainPairInputs {
  PairBlockSource pairs;
  const std::uint32_t* __restrict material;
  const PairConstants* __restrict table;
  std::size_t n_materials;
  double dt;
  // δ_t before and after the step, 3 per pair [m]: two arrays, because GCC does not vectorise a
  // strided read and write of the same array.
  const double* __restrict spring_in;
  double* __restrict spring_out;
  double* __restrict out;  // 8 per pair: PlainPairResult's fields in order
};
// A block's contact geometry (plain_hertz_geometry's output): unit normal n, the contact point's
// relative velocity u, overlap δ (0 out of contact), R* and m*.
struct PairGeometry {
  alignas(64) double nx[PairBlock::capacity], ny[PairBlock::capacity], nz[PairBlock::capacity];
  alignas(64) double ux[PairBlock::capacity], uy[PairBlock::capacity], uz[PairBlock::capacity];
  alignas(64) double overlap[PairBlock::capacity], r_eff[PairBlock::capacity], m_eff[PairBlock::capacity];
};
// The kernel is three loops, the geometry and then the law's two stages, because one loop's body
// (~400 vector instructions per 8 pairs, with 5 square roots and 4 divisions in one dependence
// chain) fills the core's reorder window: the next pairs' work could not start while a chain
// waited on its roots. The stages are not inlined, so that a profile shows each (they are called
// once per block of PairBlock::capacity pairs).
[[gnu::noinline]] void plain_hertz_geometry(const PairBlock& b, std::size_t n, PairGeometry& g, double& worst) {
  double wb = worst;
#pragma omp simd reduction(max : wb)
  for (std::size_t p = 0; p < n; ++p) {
    const double dx = b.dx[p], dy = b.dy[p], dz = b.dz[p];
    const double dist2 = dx * dx + dy * dy + dz * dz;
    const double ri = b.ri[p], rj = b.rj[p], sum = ri + rj;
    const double dist = std::sqrt(dist2);
    const bool on = sum - dist > 0.0;  // one comparison: a && of two would put the loop's loads under a branch
    const double overlap = on ? sum - dist : 0.0;
    // Divisions and square roots are a vector loop's slowest operations, so one reciprocal
    // 1/(d·(ri+rj)·(1/mi+1/mj)·min(ri,rj)) gives 1/d for the normal, R* = ri·rj/(ri+rj),
    // m* = 1/(1/mi + 1/mj) (0 if neither body moves, as effective_mass_from_inverse) and the
    // overlap ratio δ/min(ri,rj), each to a few ulp.
    const double ims = b.inv_mass_sum[p];
    const double ims1 = ims > 0.0 ? ims : 1.0;
    const double d1 = on ? dist : 1.0, rmin = std::min(ri, rj);
    const double sm = sum * ims1;
    const double recip = 1.0 / (d1 * sm * rmin);
    const double inv_dist = recip * sm * rmin;
    const double q = recip * d1 * rmin;  // 1/((ri+rj)·(1/mi+1/mj))
    wb = std::max(wb, overlap * (recip * d1 * sm));
    const double nx = dx * inv_dist, ny = dy * inv_dist, nz = dz * inv_dist;
    const double lever_i = ri - 0.5 * overlap, lever_j = rj - 0.5 * overlap;
    // u = v_i − v_j − (l_i ω_i + l_j ω_j) × n
    const double lx = lever_i * b.wix[p] + lever_j * b.wjx[p];
    const double ly = lever_i * b.wiy[p] + lever_j * b.wjy[p];
    const double lz = lever_i * b.wiz[p] + lever_j * b.wjz[p];
    g.nx[p] = nx, g.ny[p] = ny, g.nz[p] = nz;
    g.ux[p] = b.dvx[p] - (ly * nz - lz * ny);
    g.uy[p] = b.dvy[p] - (lz * nx - lx * nz);
    g.uz[p] = b.dvz[p] - (lx * ny - ly * nx);
    g.overlap[p] = overlap;
    g.r_eff[p] = ri * rj * ims1 * q;
    g.m_eff[p] = ims > 0.0 ? sum * q : 0.0;
  }
  worst = wb;
}
// A block's PlainSpring per pair, field by field (the law's two stages are two loops).
struct PairSprings {
  alignas(64) double f_el[PairBlock::capacity], eta_n[PairBlock::capacity], s_t[PairBlock::capacity];
  alignas(64) double vn[PairBlock::capacity], tx[PairBlock::capacity], ty[PairBlock::capacity];
  alignas(64) double tz[PairBlock::capacity], sx[PairBlock::capacity], sy[PairBlock::capacity];
  alignas(64) double sz[PairBlock::capacity];
};
template <bool one_material>
[[gnu::noinline]] void plain_hertz_block(const PlainPairInputs& in, const PairGeometry& g, PairSprings& k,
                                         std::size_t p0, std::size_t n, std::size_t& count) {
  std::size_t cb = 0;
  // Local copies, so that the loop's stores cannot alias the struct's pointers (GCC then keeps them in registers).
  const std::uint32_t* __restrict pi = in.pairs.pi + p0;
  const std::uint32_t* __restrict pj = in.pairs.pj + p0;
  const std::uint32_t* __restrict material = in.material;
  const PairConstants* __restrict table = in.table;
  const std::size_t n_materials = in.n_materials;
  const double dt = in.dt;
  double* __restrict out = in.out + 8 * p0;
  const double* __restrict sp_in = in.spring_in + 3 * p0;
  double* __restrict sp = in.spring_out + 3 * p0;
  auto constants = [&](std::size_t p) -> const PairConstants& {
    return table[one_material ? 0 : material[pi[p]] * n_materials + material[pj[p]]];
  };
#pragma omp simd
  for (std::size_t p = 0; p < n; ++p) {
    const PlainSpring c = plain_hertz_spring(constants(p), g.overlap[p], g.r_eff[p], g.m_eff[p], g.nx[p], g.ny[p],
                                             g.nz[p], g.ux[p], g.uy[p], g.uz[p], sp_in[3 * p], sp_in[3 * p + 1],
                                             sp_in[3 * p + 2], dt);
    k.f_el[p] = c.f_el, k.eta_n[p] = c.eta_n, k.s_t[p] = c.s_t, k.vn[p] = c.vn;
    k.tx[p] = c.tx, k.ty[p] = c.ty, k.tz[p] = c.tz, k.sx[p] = c.sx, k.sy[p] = c.sy, k.sz[p] = c.sz;
  }
#pragma omp simd reduction(+ : cb)
  for (std::size_t p = 0; p < n; ++p) {
    const double overlap = g.overlap[p];
    const bool on = overlap > 0.0;
    const PlainSpring spring{k.f_el[p], k.eta_n[p], k.s_t[p], k.vn[p], k.tx[p],
                             k.ty[p],   k.tz[p],    k.sx[p],  k.sy[p], k.sz[p]};
    const PlainContact c = plain_hertz_forces(constants(p), on, spring, g.nx[p], g.ny[p], g.nz[p]);
    sp[3 * p] = c.sx;
    sp[3 * p + 1] = c.sy;
    sp[3 * p + 2] = c.sz;
    // All 8 doubles of the line, so GCC stores them as whole vectors (a gap would make it scatter).
    out[8 * p] = c.fx;
    out[8 * p + 1] = c.fy;
    out[8 * p + 2] = c.fz;
    out[8 * p + 3] = overlap;
    out[8 * p + 4] = c.mx;
    out[8 * p + 5] = c.my;
    out[8 * p + 6] = c.mz;
    out[8 * p + 7] = 0.0;
    cb += on;
  }
  count += cb;
}
// Pairs [p0, p1) a block at a time.
template <bool one_material>
void plain_hertz_pairs(const PlainPairInputs& in, std::size_t p0, std::size_t p1, double& worst,
                       std::size_t& count) {
  // 17 KB on the thread's stack, not initialised: each stage writes what the next reads.
  static_assert(sizeof(PairBlock) + sizeof(PairGeometry) + sizeof(PairSprings) <= l1_data_cache_bytes / 2,
                "the kernel's three blocks are meant to stay in half of the L1 (see PairBlock::capacity)");
  PairBlock block;
  PairGeometry geometry;
  PairSprings springs;
  for (std::size_t b0 = p0; b0 < p1; b0 += PairBlock::capacity) {
    const std::size_t n = std::min(PairBlock::capacity, p1 - b0);
    fill_pair_block(in.pairs, b0, n, block);
    plain_hertz_geometry(block, n, geometry, worst);
    plain_hertz_block<one_material>(in, geometry, springs, b0, n, count);
  }
}
}

FlatKickArrays System::flat_kick_arrays() {
  return FlatKickArrays{flat(x_), flat(v_), flat(w_), flat(f_), flat(t_), flat(x_build_),
                        inv_mass_.data(), inv_inertia_.data(), 0.5 * dt_, options_.gravity};
}

System::System(InteractionTable table, SystemOptions options)
    : table_(std::move(table)), options_(options) {
  core::require_in_range("options.skin_fraction", options_.skin_fraction, 0.0, 10.0);
  core::require_in_range("options.max_overlap_fraction", options_.max_overlap_fraction, 1e-6, 1.0);
  core::require_in_range("options.max_time_step_fraction", options_.max_time_step_fraction, 1e-6, 10.0);
  if (options_.air.enabled) validate(options_.air, "options.air");
  for (std::size_t i = 0; i < table_.size(); ++i)
    for (std::size_t j = 0; j < table_.size(); ++j)
      if (!table_.is_set(i, j))
        throw InputError(fmt::format("interactions[{},{}]", i, j),
                         "every material pair needs interaction parameters");
  for (std::size_t a = 0; a < table_.size(); ++a)
    for (std::size_t b = 0; b < table_.size(); ++b) {
      const PairParams& q = table_.pair(a, b).params;
      if ((q.normal == NormalModel::jkr && q.surface_energy > 0.0) || q.restitution_velocity_exponent > 0.0 ||
          q.rolling != RollingModel::none)
        plain_pairs_ = false;
    }
}

std::size_t System::add_sphere(const SphereSpec& s) {
  const std::string field = fmt::format("particles[{}]", x_.size());
  if (!std::isfinite(s.radius) || s.radius <= 0.0)
    throw InputError(field + ".radius", fmt::format("value {} must be finite and > 0", s.radius));
  if (s.material >= table_.size())
    throw InputError(field + ".material",
                     fmt::format("index {} must be < {} (number of materials)", s.material, table_.size()));
  if (!s.position.allFinite() || !s.velocity.allFinite() || !s.angular_velocity.allFinite())
    throw InputError(field, "position and velocities must be finite");
  const double m = table_.material(s.material).density * 4.0 / 3.0 * std::numbers::pi *
                   s.radius * s.radius * s.radius;
  slot_of_.push_back(static_cast<std::uint32_t>(x_.size()));  // appended: slot and index agree
  id_of_.push_back(static_cast<std::uint32_t>(x_.size()));
  x_.push_back(s.position);
  v_.push_back(s.velocity);
  w_.push_back(s.angular_velocity);
  f_.push_back(Vec3::Zero());
  t_.push_back(Vec3::Zero());
  external_f_.push_back(Vec3::Zero());
  group_ref_.push_back(Vec3::Zero());
  x_build_.push_back(s.position);
  radius_.push_back(s.radius);
  mass_.push_back(m);
  inv_mass_.push_back(s.fixed ? 0.0 : 1.0 / m);
  inv_inertia_.push_back(s.rotation_locked || s.fixed ? 0.0 : 1.0 / (0.4 * m * s.radius * s.radius));
  material_.push_back(static_cast<std::uint32_t>(s.material));
  fixed_.push_back(s.fixed ? 1 : 0);
  group_of_.push_back(-1);
  body_of_.push_back(-1);
  body_offset_.push_back(Vec3::Zero());
  mesh_hist_.emplace_back();
  mesh_slot_.resize(x_.size() * meshes_.size(), Vec3::Zero());
  if (s.radius > mesh_reach_) mesh_reach_ = -1.0;  // the mesh search grids must cover the new radius
  wall_hist_.resize(x_.size() * walls_.size());
  wall_slot_.resize(x_.size() * walls_.size(), Vec3::Zero());
  wall_active_.resize(x_.size() * walls_.size(), 0);
  list_valid_ = false;
  forces_valid_ = false;
  return x_.size() - 1;
}

std::size_t System::add_clump(const ClumpTemplate& clump, const ClumpSpec& spec) {
  const std::string field = fmt::format("clumps[{}]", bodies_.size());
  if (clump.spheres.empty() || !(clump.density > 0.0) || !(clump.properties.mass > 0.0))
    throw InputError(field, "the clump template has no spheres or no mass");
  if (spec.material >= table_.size())
    throw InputError(field + ".material",
                     fmt::format("index {} must be < {} (number of materials)", spec.material, table_.size()));
  if (!spec.position.allFinite() || !spec.velocity.allFinite() || !spec.angular_velocity.allFinite() ||
      !spec.orientation.coeffs().allFinite() || spec.orientation.norm() < 1e-12)
    throw InputError(field, "position, orientation and velocities must be finite (orientation non-zero)");
  const double density_ratio = table_.material(spec.material).density / clump.density;
  Body b;
  b.x = spec.position;
  b.v = spec.velocity;
  b.q = spec.orientation.normalized();
  b.mass = clump.properties.mass * density_ratio;
  b.inertia = clump.properties.principal_moments * density_ratio;
  b.rotation_locked = spec.rotation_locked;
  b.drag_diameter = std::cbrt(6.0 * clump.properties.volume / std::numbers::pi);
  const Eigen::Matrix3d rot = b.q.toRotationMatrix();
  b.L = spec.rotation_locked ? Vec3::Zero() : Vec3(rot * b.inertia.cwiseProduct(rot.transpose() * spec.angular_velocity));
  b.first = b.first_id = static_cast<std::uint32_t>(x_.size());
  b.count = static_cast<std::uint32_t>(clump.spheres.size());
  const long id = static_cast<long>(bodies_.size());
  const Vec3 omega = spec.rotation_locked ? Vec3::Zero() : spec.angular_velocity;
  for (const ClumpSphere& cs : clump.spheres) {
    SphereSpec sp;
    sp.radius = cs.radius;
    sp.material = spec.material;
    const Vec3 r = rot * cs.center;
    sp.position = b.x + r;
    sp.velocity = b.v + omega.cross(r);
    sp.angular_velocity = omega;
    const std::size_t i = slot_of_[add_sphere(sp)];
    body_of_[i] = id;
    body_offset_[i] = cs.center;
    // The contact law sees the body's mass (damping uses m*) and a representative inverse inertia
    // (the type A cap and type C rolling inertia); forces are applied to the body, not the member.
    inv_mass_[i] = 1.0 / b.mass;
    inv_inertia_[i] = spec.rotation_locked ? 0.0 : 3.0 / b.inertia.sum();
  }
  bodies_.push_back(b);
  return bodies_.size() - 1;
}

Vec3 System::body_omega(const Body& b, const Eigen::Quaterniond& q) const {
  if (b.rotation_locked) return Vec3::Zero();
  const Eigen::Matrix3d rot = q.toRotationMatrix();
  return rot * (rot.transpose() * b.L).cwiseQuotient(b.inertia);
}

Vec3 System::body_angular_velocity(std::size_t b) const { return body_omega(bodies_[b], bodies_[b].q); }

Vec3 System::body_torque(const Body& b) const {
  Vec3 t = Vec3::Zero();
  for (std::uint32_t k = b.first; k < b.first + b.count; ++k) t += t_[k] + (x_[k] - b.x).cross(f_[k]);
  return t;
}

Vec3 System::body_force(std::size_t b) const {
  Vec3 f = Vec3::Zero();
  for (std::uint32_t k = bodies_[b].first; k < bodies_[b].first + bodies_[b].count; ++k) f += f_[k];
  return f;
}

void System::place_members(const Body& b, const Vec3& omega) {
  const Eigen::Matrix3d rot = b.q.toRotationMatrix();
  for (std::uint32_t k = b.first; k < b.first + b.count; ++k) {
    const Vec3 r = rot * body_offset_[k];
    x_[k] = b.x + r;
    v_[k] = b.v + omega.cross(r);
    w_[k] = omega;
  }
}

void System::kick_bodies(double half) {
  for (Body& b : bodies_) {
    Vec3 f = body_force(static_cast<std::size_t>(&b - bodies_.data()));
    if (options_.air.enabled) f += options_.air.force(b.v, b.drag_diameter);
    f += b.external_force;
    b.v += half * (f / b.mass + options_.gravity);
    if (!b.rotation_locked) b.L += half * body_torque(b);
  }
}

Vec3 System::sphere_drag(std::size_t i) const {
  return options_.air.enabled ? options_.air.force(v_[i], 2.0 * radius_[i]) : Vec3::Zero();
}

// Inline (both kicks of step() call it per particle) and without the drag call when air is off.
[[gnu::always_inline]] inline void System::half_kick(std::size_t i, double half, const Vec3& g) {
  Vec3 f = f_[i];
  if (inv_mass_[i] > 0.0) {
    if (options_.air.enabled) f += options_.air.force(v_[i], 2.0 * radius_[i]);
    if (any_external_force_) f += external_f_[i];
  }
  flat_half_kick(v_[i].data(), w_[i].data(), f.data(), t_[i].data(), inv_mass_[i], inv_inertia_[i], half, g);
}

void System::set_external_force(std::size_t i, const Vec3& f) {
  if (i >= x_.size()) throw InputError("external_force", fmt::format("particle {} must be < {}", i, x_.size()));
  const std::uint32_t k = slot_of_[i];
  if (body_of_[k] >= 0)
    throw InputError("external_force", fmt::format("particle {} is a member of clump {}: set the body's force", i, body_of_[k]));
  if (!f.allFinite()) throw InputError("external_force", fmt::format("force on particle {} must be finite", i));
  external_f_[k] = f;
  any_external_force_ = true;
}

void System::set_body_external_force(std::size_t b, const Vec3& f) {
  if (b >= bodies_.size()) throw InputError("external_force", fmt::format("clump {} must be < {}", b, bodies_.size()));
  if (!f.allFinite()) throw InputError("external_force", fmt::format("force on clump {} must be finite", b));
  bodies_[b].external_force = f;
}

void System::clear_external_forces() {
  std::fill(external_f_.begin(), external_f_.end(), Vec3::Zero());
  any_external_force_ = false;
  for (Body& b : bodies_) b.external_force = Vec3::Zero();
}

void System::set_body_velocity(std::size_t b, const Vec3& v, const Vec3& angular_velocity) {
  Body& body = bodies_.at(b);
  if (!v.allFinite() || !angular_velocity.allFinite())
    throw InputError(fmt::format("clumps[{}]", b), "velocities must be finite");
  body.v = v;
  const Eigen::Matrix3d rot = body.q.toRotationMatrix();
  body.L = body.rotation_locked ? Vec3::Zero()
                                : Vec3(rot * body.inertia.cwiseProduct(rot.transpose() * angular_velocity));
  place_members(body, body_omega(body, body.q));
  forces_valid_ = false;
}

// Inline: the force loop asks it for every particle and wall each step.
[[gnu::always_inline]] inline double System::wall_overlap(std::size_t i, const PlaneWall& w) const {
  const Vec3 d = x_[i] - w.point;
  const double h = d.dot(w.normal);
  if (w.radius > 0.0 && (d - h * w.normal).squaredNorm() > w.radius * w.radius)
    return -std::numeric_limits<double>::infinity();
  return radius_[i] - h;
}

// Plane walls and meshes move the same way: translation plus rotation about an axis through a pivot.
template <class Wall>
void System::set_motion(Wall& w, const std::string& field, const Vec3& velocity, const Vec3& angular_velocity,
                        const Vec3& pivot) {
  if (!velocity.allFinite() || !angular_velocity.allFinite() || !pivot.allFinite())
    throw InputError(field, "velocity, angular velocity and pivot must be finite");
  w.velocity = velocity;
  w.angular_velocity = angular_velocity;
  w.pivot = pivot;
  forces_valid_ = false;
}

void System::set_wall_motion(std::size_t k, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot) {
  if (k >= walls_.size()) throw InputError("walls", fmt::format("index {} must be < {}", k, walls_.size()));
  set_motion(walls_[k], fmt::format("walls[{}]", k), velocity, angular_velocity, pivot);
}

std::size_t System::add_kinematic_group(const std::vector<std::size_t>& fixed_spheres) {
  const std::string field = fmt::format("kinematic_groups[{}]", groups_.size());
  KinematicGroup g;
  for (std::size_t id : fixed_spheres) {
    if (id >= x_.size()) throw InputError(field, fmt::format("particle {} must be < {}", id, x_.size()));
    const std::uint32_t i = slot_of_[id];
    if (!fixed_[i]) throw InputError(field, fmt::format("particle {} must be a fixed sphere", id));
    if (group_of_[i] >= 0) throw InputError(field, fmt::format("particle {} is already in group {}", id, group_of_[i]));
    group_of_[i] = static_cast<std::int32_t>(groups_.size());
    g.members.push_back(i);
  }
  sync_groups();
  Vec3 centroid = Vec3::Zero();
  for (std::uint32_t i : g.members) centroid += x_[i];
  if (!g.members.empty()) centroid /= static_cast<double>(g.members.size());
  g.origin = g.origin_built = centroid;
  for (std::uint32_t i : g.members) {
    group_ref_[i] = x_[i] - centroid;
    g.extent = std::max(g.extent, group_ref_[i].norm());
  }
  groups_.push_back(std::move(g));
  list_valid_ = false;
  return groups_.size() - 1;
}

void System::set_group_motion(std::size_t k, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot) {
  if (k >= groups_.size()) throw InputError("kinematic_groups", fmt::format("index {} must be < {}", k, groups_.size()));
  sync_groups();
  KinematicGroup& g = groups_[k];
  set_motion(g, fmt::format("kinematic_groups[{}]", k), velocity, angular_velocity, pivot);
  for (std::uint32_t i : g.members) {
    v_[i] = rigid_velocity(g, x_[i]);
    w_[i] = g.angular_velocity;
  }
}

void System::place_group_member(const KinematicGroup& g, std::uint32_t i) const {
  x_[i] = g.origin + g.turned * group_ref_[i];
  v_[i] = rigid_velocity(g, x_[i]);
}

void System::sync_groups() const {
  for (KinematicGroup& g : groups_) {
    if (!g.stale) continue;
    for (std::uint32_t i : g.members) place_group_member(g, i);
    g.stale = false;
  }
  groups_stale_ = false;
}

double System::move_groups(double dt) {
  double max_disp2 = 0.0;
  for (KinematicGroup& g : groups_) {
    const double wn = g.angular_velocity.norm();
    if (wn == 0.0 && g.velocity.squaredNorm() == 0.0) continue;
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(wn * dt, wn > 0.0 ? Vec3(g.angular_velocity / wn) : Vec3::UnitZ())
                                     .toRotationMatrix();
    const Vec3 pivot = g.pivot + dt * g.velocity;
    g.origin = pivot + turn * (g.origin - g.pivot);
    g.turned = turn * g.turned;
    g.pivot = pivot;
    for (std::uint32_t i : g.near) place_group_member(g, i);
    if (g.near.size() < g.members.size()) g.stale = groups_stale_ = true;
    const double bound = (g.origin - g.origin_built).norm() + (g.turned - g.turned_built).norm() * g.extent;
    max_disp2 = std::max(max_disp2, bound * bound);
  }
  return max_disp2;
}

std::size_t System::add_mesh(MeshWall m) {
  const std::string field = fmt::format("meshes[{}]", meshes_.size());
  if (m.material >= table_.size())
    throw InputError(field + ".material", fmt::format("index {} must be < {}", m.material, table_.size()));
  if (m.mesh.triangle_count() == 0) throw InputError(field, "the mesh has no triangles");
  if (!m.velocity.allFinite() || !m.angular_velocity.allFinite() || !m.pivot.allFinite())
    throw InputError(field, "velocity, angular velocity and pivot must be finite");
  meshes_.push_back(std::move(m));
  mesh_box_.emplace_back();
  // Re-lay the per-(particle, mesh) force slots for the new mesh count.
  mesh_slot_.assign(x_.size() * meshes_.size(), Vec3::Zero());
  mesh_reach_ = -1.0;
  forces_valid_ = false;
  return meshes_.size() - 1;
}

void System::set_mesh_motion(std::size_t k, const Vec3& velocity, const Vec3& angular_velocity, const Vec3& pivot) {
  if (k >= meshes_.size()) throw InputError("meshes", fmt::format("index {} must be < {}", k, meshes_.size()));
  set_motion(meshes_[k], fmt::format("meshes[{}]", k), velocity, angular_velocity, pivot);
}

void System::prepare_meshes() {
  double rmax = 0.0;
  for (double r : radius_) rmax = std::max(rmax, r);
  const double reach = rmax + table_.max_jkr_gap_coefficient() * std::cbrt(std::max(rmax, 0.0)) + 1e-12;
  mesh_reach_ = reach;
  for (std::size_t k = 0; k < meshes_.size(); ++k) {
    meshes_[k].mesh.prepare(reach);
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const Vec3& v : meshes_[k].mesh.vertices()) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    mesh_box_[k] = {lo - Vec3::Constant(reach), hi + Vec3::Constant(reach)};
  }
}

Vec3 System::mesh_force(std::size_t k) const {
  Vec3 s = Vec3::Zero();
  for (std::size_t i = 0; i < x_.size(); ++i) s -= mesh_slot_[i * meshes_.size() + k];
  return s;
}

std::size_t System::add_wall(const PlaneWall& w) {
  const std::string field = fmt::format("walls[{}]", walls_.size());
  if (w.material >= table_.size())
    throw InputError(field + ".material", fmt::format("index {} must be < {}", w.material, table_.size()));
  const double nn = w.normal.norm();
  if (!std::isfinite(nn) || nn < 1e-12) throw InputError(field + ".normal", "must be a non-zero vector");
  if (!w.point.allFinite() || !w.velocity.allFinite() || !w.angular_velocity.allFinite() || !w.pivot.allFinite())
    throw InputError(field, "point, velocity, angular velocity and pivot must be finite");
  if (!std::isfinite(w.radius) || w.radius < 0.0)
    throw InputError(field + ".radius", fmt::format("value {} must be >= 0 (0 = unbounded plane)", w.radius));
  PlaneWall c = w;
  c.normal /= nn;
  const std::size_t nw_old = walls_.size(), nw = nw_old + 1;
  std::vector<ContactHistory> hist(x_.size() * nw);
  std::vector<Vec3> slot(x_.size() * nw, Vec3::Zero());
  std::vector<char> act(x_.size() * nw, 0);
  for (std::size_t i = 0; i < x_.size(); ++i)
    for (std::size_t k = 0; k < nw_old; ++k) {
      hist[i * nw + k] = wall_hist_[i * nw_old + k];
      act[i * nw + k] = wall_active_[i * nw_old + k];
    }
  wall_hist_ = std::move(hist);
  wall_slot_ = std::move(slot);
  wall_active_ = std::move(act);
  walls_.push_back(c);
  forces_valid_ = false;
  return nw_old;
}

void System::set_periodic(int axis, double lo, double hi) {
  core::require_in_range("periodic.axis", static_cast<long long>(axis), 0LL, 2LL);
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi <= lo)
    throw InputError("periodic", fmt::format("axis {}: need finite lo < hi, got [{}, {})", axis, lo, hi));
  periodic_[axis] = true;
  box_lo_[axis] = lo;
  box_hi_[axis] = hi;
  list_valid_ = false;
  forces_valid_ = false;
}

void System::set_scaling(const ParticleScaling& s) {
  validate(s, "scaling");
  scaling_ = s;
}

double System::rayleigh_time() const {
  double t = std::numeric_limits<double>::infinity(), t_all = t;
  for (std::size_t i = 0; i < x_.size(); ++i) {
    const double ti = dem::rayleigh_time(radius_[i], table_.material(material_[i]));
    t_all = std::min(t_all, ti);
    if (group_of_[i] < 0) t = std::min(t, ti);
  }
  return std::isfinite(t) ? t : t_all;
}

void System::set_time_step(double dt) {
  if (!std::isfinite(dt) || dt <= 0.0)
    throw InputError("time_step", fmt::format("value {} must be finite and > 0", dt));
  dt_ = dt;
  validate_time_step();
  forces_valid_ = false;  // velocity-dependent kernels use Δt
}

void System::validate_time_step() const {
  if (x_.empty()) return;
  const double bound = options_.max_time_step_fraction * rayleigh_time();
  if (dt_ > bound)
    throw InputError("time_step",
                     fmt::format("value {} s exceeds the stability bound {} s ({} x the Rayleigh time {} s)",
                                 dt_, bound, options_.max_time_step_fraction, rayleigh_time()));
}

Vec3 System::image_shift(std::uint8_t code) const {
  const int s[3] = {code % 3 - 1, (code / 3) % 3 - 1, code / 9 - 1};
  Vec3 r;
  for (int a = 0; a < 3; ++a) r[a] = s[a] * (box_hi_[a] - box_lo_[a]);
  return r;
}

Vec3 System::pair_vector(std::size_t p) const {
  Vec3 d = x_[pair_i_[p]] - x_[pair_j_[p]];
  if (pair_shift_[p] != no_shift) d -= image_shift(pair_shift_[p]);
  return d;
}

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
  permute(x_, 1), permute(v_, 1), permute(w_, 1), permute(f_, 1), permute(t_, 1), permute(x_build_, 1);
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

[[gnu::always_inline]] inline bool System::near_a_plane_wall(std::size_t i) const {
  const std::size_t nw = walls_.size();
  for (std::size_t k = 0; k < nw; ++k) {
    const std::size_t s = i * nw + k;
    if (wall_active_[s] || wall_overlap(i, walls_[k]) > jkr::scaled_gap_min * wall_jkr_len_[s]) return true;
  }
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

void System::add_plane_walls(std::size_t i, Vec3& f, Vec3& t, double& worst, std::size_t& count) {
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
      wall_slot_[s] = out.force;
      ++count;
    } else {
      wall_slot_[s].setZero();
    }
  }
}

void System::add_mesh_contacts(std::size_t i, Vec3& f, Vec3& t, double& worst, std::size_t& count) {
  const std::size_t nm = meshes_.size();
  const double ri = radius_[i];
  for (std::size_t k = 0; k < nm; ++k) {
    Vec3& slot = mesh_slot_[i * nm + k];
    slot.setZero();
    const auto& box = mesh_box_[k];
    const bool near = (x_[i].array() >= box.first.array()).all() && (x_[i].array() <= box.second.array()).all();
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
    std::vector<MeshContactState> kept;
    for (const MeshContact& mc : mw.mesh.sphere_contacts(x_[i], ri, range)) {
      const double overlap = ri - mc.distance;
      if (!(overlap > jkr::scaled_gap_min * len)) continue;
      MeshContactState state{static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(mc.triangle), ContactHistory{}};
      for (const auto& h : hist)
        if (h.mesh == state.mesh && h.triangle == state.triangle) state.history = h.history;
      worst = std::max(worst, overlap / ri);
      const ContactInput in = wall_contact_input(i, mc.normal, overlap, rigid_velocity(mw, mc.point), len);
      ContactOutput out;
      if (!evaluate_contact(pc, in, state.history, out)) continue;
      f += out.force;
      t += out.roll_torque_i - in.lever_i * in.n.cross(out.force);
      slot += out.force;
      ++count;
      kept.push_back(state);
    }
    std::erase_if(hist, [&](const MeshContactState& c) { return c.mesh == k; });
    hist.insert(hist.end(), kept.begin(), kept.end());
  }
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

void System::rebuild_neighbours() {
  const std::size_t n = x_.size();
  ++rebuilds_;
  sync_groups();
  // Into the periodic box: a free sphere by its centre, a clump by its centre of mass with all its
  // members, a kinematic group by its pose's origin with all its members (they then may lie outside
  // the box by up to the clump's or group's size). They are binned by
  // their wrapped image, member_wrap periods away, and their pairs' image shifts count it.
  std::vector<std::array<std::int8_t, 3>> member_wrap;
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
  // The position particle i is binned by (its image in the box).
  auto binned = [&](std::size_t i) {
    Vec3 p = x_[i];
    if (!member_wrap.empty())
      for (int a = 0; a < 3; ++a) p[a] -= member_wrap[i][a] * (box_hi_[a] - box_lo_[a]);
    return p;
  };
  double rmax = 0.0;
  for (double r : radius_) rmax = std::max(rmax, r);
  skin_ = options_.skin_fraction * rmax;
  const double gap_max = table_.max_jkr_gap_coefficient() * std::cbrt(rmax);
  const double cutoff = 2.0 * rmax + gap_max + skin_;

  Vec3 lo, hi;
  std::array<int, 3> nc{1, 1, 1};
  Vec3 cell;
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
  auto cell_coord = [&](const Vec3& p, int a) {
    return std::clamp(static_cast<int>((p[a] - lo[a]) / cell[a]), 0, nc[a] - 1);
  };
  const std::size_t ncell = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
  // Cell index order: axis ax[0] fastest, ax[2] slowest. In cell order the threads' shares are
  // slabs across the slowest axis, so that axis is the one whose cross-section (twice it if
  // periodic: a slab then has two faces with the other share) holds the fewest cells: fewer pairs
  // span two threads' particles. A 25 × 25 × 8-cell bed periodic in x and y is cut along y (x ties;
  // 2 × 200 cells) rather than z (625); a heap on a floor, taller than wide, is still cut along z.
  std::array<int, 3> ax{0, 1, 2};
  {
    auto faces = [&](int a) {
      return static_cast<double>(ncell) / nc[a] * (periodic_[a] ? 2.0 : 1.0);
    };
    int slow = 2;
    for (int a : {1, 0})
      if (faces(a) < faces(slow)) slow = a;
    const int o1 = (slow + 1) % 3, o2 = (slow + 2) % 3;
    // The smaller of the other two fastest: a cell's neighbours then sit fewer cells away.
    ax = nc[o1] <= nc[o2] ? std::array<int, 3>{o1, o2, slow} : std::array<int, 3>{o2, o1, slow};
  }
  const std::size_t stride1 = static_cast<std::size_t>(nc[ax[0]]), stride2 = stride1 * nc[ax[1]];
  auto cell_index = [&](const int* c) {
    return static_cast<std::size_t>(c[ax[0]]) + stride1 * c[ax[1]] + stride2 * c[ax[2]];
  };
  // visit(cell index, s) for each of the 27 cells around cell c0 (fewer at a non-periodic edge),
  // s the periodic shift of that cell's image per axis.
  auto for_each_neighbour_cell = [&](std::uint32_t c0, auto&& visit) {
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
            if (!periodic_[a]) skip = true;
            s[a] = c[a] < 0 ? -1 : 1;
            c[a] -= s[a] * nc[a];
          }
          if (!skip) visit(cell_index(c), s);
        }
  };
  std::vector<std::uint32_t> cell_of(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p = binned(i);
    const int c[3] = {cell_coord(p, 0), cell_coord(p, 1), cell_coord(p, 2)};
    cell_of[i] = static_cast<std::uint32_t>(cell_index(c));
  }
  // Two cell lists: every particle, and those in no kinematic group. A group member's row needs only
  // partners outside groups, so a glued bed's rows scan the few moving bodies, not the bed. The
  // arrays are kept between rebuilds: an apparatus-sized grid has 10⁵–10⁶ cells, and allocating
  // them anew at every rebuild (every ~15 steps of a pour) cost most of the step in page faults.
  auto bin = [&](CellList& c, bool free_only) {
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
  };
  if (options_.reorder_interval > 0 && n >= options_.reorder_min_particles && rebuilds_ >= next_reorder_rebuild_) {
    next_reorder_rebuild_ = rebuilds_ + static_cast<std::size_t>(options_.reorder_interval);
    // Cell order (ax[0] fastest), a clump at the cell of the first of its members met in that order.
    bin(all_cells_, false);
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
    if (!identity) {
      renumber_slots(order);
      if (!member_wrap.empty()) {
        std::vector<std::array<std::int8_t, 3>> moved(n);
        for (std::size_t k = 0; k < n; ++k) moved[k] = member_wrap[order[k]];
        member_wrap.swap(moved);
      }
      for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t c = cell_of[order[k]];
        order[k] = c;  // reuse: the cells in the new slot order
      }
      cell_of.swap(order);
    }
  }
  bin(all_cells_, false);
  if (!groups_.empty()) bin(free_cells_, true);
  const CellList& all_cells = all_cells_;
  const CellList& free_cells = groups_.empty() ? all_cells_ : free_cells_;
  // Cells with a particle outside every group in or next to them: a group member anywhere else has
  // no partner, and its row is not scanned (a glued bed of 10⁵–10⁶ spheres under one seed would
  // otherwise scan 27 cells per sphere at every build).
  if (!groups_.empty()) {
    near_free_.assign(ncell, 0);
    for (std::size_t i = 0; i < n; ++i)
      if (group_of_[i] < 0) for_each_neighbour_cell(cell_of[i], [&](std::size_t cc, const int*) { near_free_[cc] = 1; });
  }

  // New list; history carried over by merging sorted rows of the old list. Row i's pairs depend
  // only on the positions and the old list, so the threads search contiguous shares of rows into
  // buffers of their own, joined in row order: the same list for any thread count. (Serial, the
  // search was a fifth of a cohesive pour's time on the first thread, with the second waiting.)
  struct ShareBuffers {
    std::vector<std::uint32_t> pj, ps;
    std::vector<double> pc, pl;
    std::vector<ContactHistory> ph;
    std::vector<Vec3> psp;
    std::vector<char> pa;
    std::exception_ptr failure;
  };
  const bool plain = plain_pairs_;
  const int nt = thread_count(options_);
  const bool parallel = n >= parallel_threshold && nt > 1;
  const std::size_t n_shares = parallel ? static_cast<std::size_t>(nt) : 1;
  std::vector<ShareBuffers> shares(n_shares);
  std::vector<std::uint32_t> row_start(n + 1, 0);  // row lengths first, offsets after the join
  const std::size_t n_old = row_start_.empty() ? 0 : row_start_.size() - 1;
  auto search_share = [&](std::size_t share) {
    ShareBuffers& b = shares[share];
    try {
      const std::size_t i0 = share * n / n_shares, i1 = (share + 1) * n / n_shares;
      b.pj.reserve(pair_j_.size() / n_shares + (i1 - i0));
      std::vector<std::pair<std::uint32_t, std::uint8_t>> row;
      for (std::size_t i = i0; i < i1; ++i) {
        if (group_of_[i] >= 0 && !near_free_[cell_of[i]]) continue;
        row.clear();
        const CellList& cells = group_of_[i] >= 0 ? free_cells : all_cells;
        for_each_neighbour_cell(cell_of[i], [&](std::size_t cc, const int* s) {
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
        std::sort(row.begin(), row.end());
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
        row_start[i + 1] = static_cast<std::uint32_t>(row.size());
      }
    } catch (...) {  // an exception must not leave an OpenMP region; rethrown after it
      b.failure = std::current_exception();
    }
  };
  if (parallel) {
#pragma omp parallel for num_threads(nt) schedule(static, 1)
    for (std::size_t share = 0; share < n_shares; ++share) search_share(share);
  } else {
    search_share(0);
  }
  for (const ShareBuffers& b : shares)
    if (b.failure) std::rethrow_exception(b.failure);
  std::partial_sum(row_start.begin(), row_start.end(), row_start.begin());
  const std::size_t n_pairs = row_start[n];
  std::vector<std::uint32_t> pi(n_pairs), pj(n_pairs), ps(n_pairs);
  std::vector<double> pc(plain ? 0 : n_pairs), pl(plain ? 0 : n_pairs);
  std::vector<ContactHistory> ph(plain ? 0 : n_pairs);
  std::vector<Vec3> psp(plain ? n_pairs : 0);
  std::vector<char> pa(plain ? 0 : n_pairs);
  auto join_share = [&](std::size_t share) {
    const ShareBuffers& b = shares[share];
    const std::size_t i0 = share * n / n_shares, i1 = (share + 1) * n / n_shares, at = row_start[i0];
    for (std::size_t i = i0; i < i1; ++i)
      std::fill(pi.begin() + row_start[i], pi.begin() + row_start[i + 1], static_cast<std::uint32_t>(i));
    std::copy(b.pj.begin(), b.pj.end(), pj.begin() + at);
    std::copy(b.ps.begin(), b.ps.end(), ps.begin() + at);
    std::copy(b.psp.begin(), b.psp.end(), psp.begin() + at);
    std::copy(b.pa.begin(), b.pa.end(), pa.begin() + at);
    std::copy(b.pc.begin(), b.pc.end(), pc.begin() + at);
    std::copy(b.pl.begin(), b.pl.end(), pl.begin() + at);
    std::copy(b.ph.begin(), b.ph.end(), ph.begin() + at);
  };
  if (parallel) {
#pragma omp parallel for num_threads(nt) schedule(static, 1)
    for (std::size_t share = 0; share < n_shares; ++share) join_share(share);
  } else {
    join_share(0);
  }
  row_start_ = std::move(row_start);
  pair_i_ = std::move(pi);
  pair_j_ = std::move(pj);
  pair_shift_ = std::move(ps);
  pair_cut2_ = std::move(pc);
  pair_jkr_len_ = std::move(pl);
  pair_hist_ = std::move(ph);
  pair_spring_ = std::move(psp);
  pair_active_ = std::move(pa);
  // The general law's j sides and activity; the plain kernel writes every pair's result anew instead.
  pair_slot_.assign(plain ? 0 : pair_i_.size(), PairSlot{Vec3::Zero(), Vec3::Zero()});

  tr_start_.assign(n + 1, 0);
  for (std::uint32_t j : pair_j_) ++tr_start_[j + 1];
  std::partial_sum(tr_start_.begin(), tr_start_.end(), tr_start_.begin());
  tr_pair_.resize(pair_j_.size());
  {
    std::vector<std::uint32_t> fill(tr_start_.begin(), tr_start_.end() - 1);
    for (std::size_t p = 0; p < pair_j_.size(); ++p) tr_pair_[fill[pair_j_[p]]++] = static_cast<std::uint32_t>(p);
  }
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
  // The plain kernel's (R, 1/m) per particle, in the order just built (every change of a radius or
  // a mass comes with a rebuild: add_sphere and add_clump invalidate the list).
  if (plain_pairs_) {
    radius_inv_mass_.resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) radius_inv_mass_[2 * i] = radius_[i], radius_inv_mass_[2 * i + 1] = inv_mass_[i];
  }
  x_build_ = x_;
  list_valid_ = true;
}

bool System::compute_forces(bool closing_kick, bool opening_kick) {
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
  std::array<Vec3, 27> shifts;
  for (int c = 0; c < 27; ++c) shifts[c] = image_shift(static_cast<std::uint8_t>(c));
  const double dt = dt_;
  const int nt = thread_count(options_);
  // Plain Hertz–Mindlin between particles (no JKR, e(v) or rolling in any pair, plain_pairs_): a
  // first pass evaluates every pair on its own, vectorised across pairs (plain_hertz_pairs), and the
  // row passes below only sum its results. Walls and meshes keep the general law (a few % of the
  // contacts).
  const bool plain = plain_pairs_;
  // Pass 1, by rows: particle i owns its row, so its side of every pair (and its walls) is
  // summed without races; the general law puts the j side in the pair's slot, and pass 2 adds the
  // j sides through the transpose list (the plain kernel's are all known before pass 1, which
  // adds them itself). The order of every sum is fixed, and no pair's result
  // depends on another's, so any thread count gives the same bits.
  // The passes are orphaned work-sharing loops: a small system calls them outside any parallel
  // region, because a one-thread OpenMP team still pays futex calls at every barrier (five per
  // step, 20 µs: 50× the force work of a single falling seed).
  const std::size_t n_rows = force_rows_.size();
  const std::size_t n_pairs = pair_j_.size();
  // Every parallel loop over particles gives each thread one contiguous share (the same in every
  // loop: the force passes' shares force_share_, which the flat kicks use too), and the plain
  // kernel runs over the pairs of the same shares of rows, so that a thread reads the positions,
  // velocities, forces and pair results it wrote itself. (Chunks of 64 dealt in turn, tried to
  // spread a bed's floor contacts, made two threads slower than one in some runs: half of every
  // particle's neighbours then sat in lines the other core had just written.)
  // The shares are of equal work, not of equal rows: rows in cell order put a heap's dense bottom
  // on the first thread and its sparse top on the last (a funnel pour's second thread waited a
  // quarter of its time). A row weighs 2 + 4·(its pairs) + (its j sides), since a pair of its own
  // costs its force (the plain kernel's, 45 % of a plain bed's step against 34 % for all the row
  // sums in perf, or the general law's) and a j side only a sum. Each loop then runs its shares
  // with work stealing (core::StealingShares), which evens out what the weights miss and a vCPU
  // that is slower for a while: with fixed equal shares of pairs one thread's kernel took 65 %
  // longer than the other's (perf).
  const bool parallel = n_rows >= parallel_threshold && nt > 1;
  const std::size_t n_shares = parallel ? static_cast<std::size_t>(nt) : 1;
  if (force_share_.size() != n_shares + 1) {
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
    if (plain) place_cross_lines(n_shares);
  }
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
  // The plain kernel goes in chunks of 512 pairs (those of the row shares), rows in chunks of 128;
  // serial, each loop is one call over everything. Nothing is allocated here: a falling seed's step
  // costs a few µs, and shares built anew at every step made the rebound test 35–50 % slower.
  auto row_share = [&](std::size_t c) { return force_share_[c]; };
  row_chunks_.reset(n_shares, 128, row_share);
  if (plain) {
    kernel_chunks_.reset(n_shares, 512, [&](std::size_t c) {
      return force_share_[c] < n_rows ? std::size_t{row_start_[force_rows_[force_share_[c]]]} : n_pairs;
    });
  } else {
    j_side_chunks_.reset(n_shares, 128, row_share);
  }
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
  // The opening kick goes over the same shares as the passes (rows are particles here), a share per
  // thread without stealing: a chunk taken by the other thread would have its lines read back by
  // its owner in the kernel straight after (two threads, 5,000 spheres: stealing made the step 3 %
  // slower over 6 alternated runs). Each share's largest drift goes to its slot, and every thread
  // decides from all slots, after the barrier, whether the list still holds.
  drift_slots_.resize(n_shares);
  auto list_holds = [&] {
    double max_disp2 = 0.0;
    for (std::size_t s = 0; s < n_shares; ++s) max_disp2 = std::max(max_disp2, drift_slots_[s].max_disp2);
    return list_holds_after(max_disp2);
  };
  auto passes = [&](double& worst, std::size_t& count, double& probe) {
    const std::size_t me = parallel ? static_cast<std::size_t>(omp_get_thread_num()) : 0;
    const auto team = static_cast<std::uint32_t>(parallel ? omp_get_num_threads() : 1);
    if (opening_kick) {
      for (std::size_t s = me; s < n_shares; s += team)
        drift_slots_[s].max_disp2 = flat_half_kicks<true>(kick, force_share_[s], force_share_[s + 1], dt);
      pass_barrier_.arrive_and_wait(team);
      if (!list_holds()) return;
    }
    if (plain) {
      kernel_chunks_.run(me, [&](std::size_t p0, std::size_t p1) {
        // One material: the pair constants are the same in every lane (no gathers for them).
        if (table_.size() == 1) plain_hertz_pairs<true>(plain_in, p0, p1, worst, count);
        else plain_hertz_pairs<false>(plain_in, p0, p1, worst, count);
        // This chunk's cross lines, copied while this core still holds them in its cache.
        auto c = std::lower_bound(cross_lines_.begin(), cross_lines_.end(), p0,
                                  [](const CrossLine& a, std::size_t p) { return a.pair < p; });
        for (; c != cross_lines_.end() && c->pair < p1; ++c)
          std::memcpy(&pair_out_[c->copy], &pair_out_[c->pair], sizeof(PlainPairResult));
      });
      pass_barrier_.arrive_and_wait(team);
      // The plain kernel's rows: a row sums its own pairs' lines, its walls and meshes, then its
      // j sides (the order the general law's two passes add them in). The general law's body is
      // not in this loop: inlined, it left the loop short of registers (its sums went through the
      // stack).
      row_chunks_.run(me, [&](std::size_t r0, std::size_t r1) {
        for (std::size_t r = r0; r < r1; ++r) {
          const std::size_t i = force_rows_[r];
          // The wall histories (72 B a particle and wall) of a bed's floor layer are every ~8th
          // particle's, read once a step: at 20,000 spheres they had left the cache, and the wait
          // for them was 10 % of a plain bed's step in perf (at 5,000 spheres 2 %); fetched 16 rows
          // ahead, 1 %. The first wall's entry: its spring (first bytes) and its last fields. Only
          // for the plain kernel's beds, where it was measured: on the JKR bed two side-by-side
          // rounds gave 0.96 and 0.97×, within the noise but below 1.
          if (nw > 0 && r + wall_prefetch_rows < n_rows) {
            const auto* ahead = reinterpret_cast<const char*>(&wall_hist_[force_rows_[r + wall_prefetch_rows] * nw]);
            __builtin_prefetch(ahead);
            __builtin_prefetch(ahead + sizeof(ContactHistory) - 1);
          }
          const double ri = radius_[i];
          Quad fq{}, tq{};
          for (std::uint32_t p = row_start_[i]; p < row_start_[i + 1]; ++p)
            add_pair_result<false>(pair_lines + 8 * std::size_t{p}, ri, fq, tq);
          if (group_of_[i] < 0) {  // a glued bed does not touch the walls it is glued to
            const bool walls = nw > 0 && near_a_plane_wall(i);
            if (walls || nm > 0) {
              Vec3 f = vec3(fq), t = vec3(tq);
              if (walls) add_plane_walls(i, f, t, worst, count);
              if (nm > 0) add_mesh_contacts(i, f, t, worst, count);
              fq = quad(f), tq = quad(t);
            }
          }
          for (std::uint32_t q = tr_start_[i]; q < tr_start_[i + 1]; ++q)
            add_pair_result<true>(pair_lines + 8 * std::size_t{tr_line_[q]}, ri, fq, tq);
          f_[i] = vec3(fq);
          t_[i] = vec3(tq);
        }
        if (closing_kick) probe = std::max(probe, flat_half_kicks<false>(kick, r0, r1, 0.0));
      });
      return;
    }
    row_chunks_.run(me, [&](std::size_t r0, std::size_t r1) {
      for (std::size_t r = r0; r < r1; ++r) {
        const std::size_t i = force_rows_[r];
        Vec3 f = Vec3::Zero(), t = Vec3::Zero();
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
            pair_slot_[p] = PairSlot{-out.force, out.roll_torque_j - in.lever_j * nxf};
            ++count;
          }
        }
        if (group_of_[i] < 0) {  // a glued bed does not touch the walls it is glued to
          if (nw > 0) add_plane_walls(i, f, t, worst, count);
          if (nm > 0) add_mesh_contacts(i, f, t, worst, count);
        }
        f_[i] = f;
        t_[i] = t;
      }
    });
    // Pass 2: the j sides, once every pair's slot is written.
    pass_barrier_.arrive_and_wait(team);
    j_side_chunks_.run(me, [&](std::size_t r0, std::size_t r1) {
      for (std::size_t r = r0; r < r1; ++r) {
        const std::size_t i = force_rows_[r];
        Vec3 f = f_[i], t = t_[i];
        for (std::uint32_t q = tr_start_[i]; q < tr_start_[i + 1]; ++q) {
          const std::uint32_t p = tr_pair_[q];
          if (pair_active_[p]) {
            f += pair_slot_[p].force_j;
            t += pair_slot_[p].torque_j;
          }
        }
        f_[i] = f;
        t_[i] = t;
      }
      if (closing_kick) probe = std::max(probe, flat_half_kicks<false>(kick, r0, r1, 0.0));
    });
  };
  double worst = 0.0, probe = 0.0;
  std::size_t count = 0;
  if (parallel) {
#pragma omp parallel num_threads(nt) reduction(max : worst, probe) reduction(+ : count)
    passes(worst, count, probe);
  } else {
    passes(worst, count, probe);
  }
  if (opening_kick && !list_holds()) return false;
  if (plain) std::swap(pair_spring_, pair_spring_next_);
  worst_overlap_ratio_ = worst;
  contact_count_ = count;
  if (closing_kick) non_finite_ = !(probe == 0.0);
  return true;
}

void System::step() {
  if (!(dt_ > 0.0)) throw InputError("time_step", "must be set (set_time_step) before stepping");
  if (!list_valid_) {
    validate_time_step();
    rebuild_neighbours();
  }
  if (!forces_valid_) {
    compute_forces();
    forces_valid_ = true;
  }
  const double dt = dt_, half = 0.5 * dt_;
  const Vec3 g = options_.gravity;
  double max_disp2 = 0.0;
  const int nt = thread_count(options_);
  kick_bodies(half);
  for (Body& b : bodies_) {
    if (!b.rotation_locked) {
      auto turn = [&](const Eigen::Quaterniond& q0, const Vec3& omega, double h) {
        const double angle = omega.norm() * h;
        return angle > 0.0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, omega.normalized())) * q0 : q0;
      };
      const Eigen::Quaterniond q_mid = turn(b.q, body_omega(b, b.q), half);
      b.q = turn(b.q, body_omega(b, q_mid), dt).normalized();
    }
    b.x += dt * b.v;
    place_members(b, body_omega(b, b.q));
  }
  // As in compute_forces: no OpenMP region at all for small systems (a one-thread team costs futex calls).
  const std::size_t n_moving = moving_.size();
  const bool parallel = n_moving >= parallel_threshold && nt > 1;
  // Every particle moves as a free sphere with F/m + g alone (no clumps, air or external forces):
  // the kicks run over flat arrays, vectorised, instead of per particle through half_kick (the same
  // arithmetic; the two kicks were a sixth of a plain bed's step).
  const bool flat_kicks = bodies_.empty() && n_moving == x_.size() && !options_.air.enabled && !any_external_force_;
  // The walls move first: the kicks do not read them, and the flat kicks' step kicks inside the
  // force region (compute_forces with both kicks), after which the walls must be in place.
  move_walls(dt);
  time_ += dt;
  if (flat_kicks) {
    // One parallel region for the whole step (the opening kick, the forces, the closing kick),
    // not one for the kicks and one for the forces: each region costs its fork and join, ~5 µs on
    // two threads (a 5,000-sphere bed's step is ~200 µs). A step that needs a new list leaves it
    // after the kick, and the forces follow the rebuild.
    if (!compute_forces(true, true)) {
      rebuild_neighbours();
      compute_forces(true);
    }
    if (non_finite_ || !(worst_overlap_ratio_ <= options_.max_overlap_fraction)) report_instability();
    return;
  }
  auto kick_drift = [&](double& max_disp2) {
#pragma omp for schedule(static) nowait
    for (std::size_t q = 0; q < n_moving; ++q) {
      const std::size_t i = moving_[q];
      if (body_of_[i] < 0) {
        half_kick(i, half, g);
        x_[i] += dt * v_[i];
      }
      max_disp2 = std::max(max_disp2, (x_[i] - x_build_[i]).squaredNorm());
    }
  };
  if (parallel) {
#pragma omp parallel num_threads(nt) reduction(max : max_disp2)
    kick_drift(max_disp2);
  } else {
    kick_drift(max_disp2);
  }
  max_disp2 = std::max(max_disp2, move_groups(dt));
  if (!list_holds_after(max_disp2)) rebuild_neighbours();
  compute_forces();
  kick_bodies(half);
  for (const Body& b : bodies_) place_members(b, body_omega(b, b.q));
  bool bad = false;
  auto kick = [&](bool& bad) {
    // u − u is 0 for a finite u and NaN for ±inf or NaN, so one sum per particle replaces nine
    // tests and branches; the sum never overflows (it only ever adds zeros) and stays NaN once NaN.
    double probe = 0.0;
#pragma omp for schedule(static) nowait
    for (std::size_t q = 0; q < n_moving; ++q) {
      const std::size_t i = moving_[q];
      if (body_of_[i] < 0) half_kick(i, half, g);
      probe += ((x_[i] - x_[i]) + (v_[i] - v_[i]) + (w_[i] - w_[i])).sum();
    }
    bad = bad || !(probe == 0.0);
  };
  if (parallel) {
#pragma omp parallel num_threads(nt) reduction(|| : bad)
    kick(bad);
  } else {
    kick(bad);
  }
  non_finite_ = bad;
  if (bad || !(worst_overlap_ratio_ <= options_.max_overlap_fraction)) report_instability();
}

void System::move_walls(double dt) {
  for (PlaneWall& w : walls_) {
    const double wn = w.angular_velocity.norm();
    if (wn > 0.0) {
      const Eigen::AngleAxisd turn(wn * dt, w.angular_velocity / wn);
      w.point = w.pivot + turn * (w.point - w.pivot);
      w.normal = (turn * w.normal).normalized();
    }
    w.point += dt * w.velocity;
    w.pivot += dt * w.velocity;
  }
  for (MeshWall& m : meshes_) {
    const double wn = m.angular_velocity.norm();
    const bool moves = wn > 0.0 || m.velocity.squaredNorm() > 0.0;
    if (!moves) continue;  // a translation, even by zero, invalidates the mesh's search grid
    if (wn > 0.0) m.mesh.rotate(m.pivot, m.angular_velocity / wn, wn * dt);
    m.mesh.translate(dt * m.velocity);
    m.pivot += dt * m.velocity;
    mesh_reach_ = -1.0;  // grids and boxes follow the mesh
  }
}

void System::report_instability() const {
  sync_if_stale();
  const std::string when = fmt::format("at t = {:.6g} s (time step {:.3g} s, Rayleigh time {:.3g} s)",
                                       time_, dt_, rayleigh_time());
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (!x_[i].allFinite() || !v_[i].allFinite() || !w_[i].allFinite() || !f_[i].allFinite())
      throw InstabilityError(fmt::format(
          "instability: particle {} has a non-finite position, velocity or force {} (position ({:.6g}, {:.6g}, {:.6g}))",
          id_of_[i], when, x_build_[i][0], x_build_[i][1], x_build_[i][2]));
  const double lim = options_.max_overlap_fraction;
  for (std::size_t p = 0; p < pair_i_.size(); ++p) {
    const std::uint32_t i = pair_i_[p], j = pair_j_[p];
    const double overlap = radius_[i] + radius_[j] - pair_vector(p).norm();
    const double ratio = overlap / std::min(radius_[i], radius_[j]);
    if (ratio > lim)
      throw InstabilityError(fmt::format(
          "instability: particles {} and {} overlap by {:.3g} m = {:.3g} of the smaller radius "
          "(limit {}) near ({:.6g}, {:.6g}, {:.6g}) {}; reduce the time step or the impact speed, or "
          "raise max_overlap_fraction",
          id_of_[i], id_of_[j], overlap, ratio, lim, x_[i][0], x_[i][1], x_[i][2], when));
  }
  for (std::size_t i = 0; i < x_.size(); ++i)
    for (std::size_t k = 0; k < walls_.size(); ++k) {
      const double overlap = wall_overlap(i, walls_[k]);
      if (overlap / radius_[i] > lim)
        throw InstabilityError(fmt::format(
            "instability: particle {} overlaps wall {} by {:.3g} m = {:.3g} of its radius (limit {}) at "
            "({:.6g}, {:.6g}, {:.6g}) {}; reduce the time step or the impact speed",
            id_of_[i], k, overlap, overlap / radius_[i], lim, x_[i][0], x_[i][1], x_[i][2], when));
    }
  for (std::size_t i = 0; i < x_.size(); ++i)
    for (std::size_t k = 0; k < meshes_.size(); ++k)
      for (const MeshContact& mc : meshes_[k].mesh.sphere_contacts(x_[i], radius_[i]))
        if ((radius_[i] - mc.distance) / radius_[i] > lim)
          throw InstabilityError(fmt::format(
              "instability: particle {} overlaps mesh {} (triangle {}) by {:.3g} of its radius (limit {}) at "
              "({:.6g}, {:.6g}, {:.6g}) {}; reduce the time step or the impact speed",
              id_of_[i], k, mc.triangle, (radius_[i] - mc.distance) / radius_[i], lim, x_[i][0], x_[i][1], x_[i][2], when));
  throw InstabilityError("instability detected " + when);
}

void System::check_no_overlaps() const {
  sync_if_stale();
  const std::size_t n = x_.size();
  auto min_image = [&](Vec3 d) {
    for (int a = 0; a < 3; ++a)
      if (periodic_[a]) {
        const double len = box_hi_[a] - box_lo_[a];
        d[a] -= len * std::nearbyint(d[a] / len);
      }
    return d;
  };
  // Sweep along the non-periodic axis of largest extent (a flat bed swept along its thin axis would
  // compare every pair); all-periodic falls back to all pairs.
  int axis = -1;
  double extent = -1.0;
  for (int a : {2, 1, 0}) {
    if (periodic_[a] || n == 0) continue;
    const auto [lo, hi] = std::minmax_element(x_.begin(), x_.end(), [&](const Vec3& p, const Vec3& q) { return p[a] < q[a]; });
    if ((*hi)[a] - (*lo)[a] > extent) {
      extent = (*hi)[a] - (*lo)[a];
      axis = a;
    }
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  double rmax = 0.0;
  for (double r : radius_) rmax = std::max(rmax, r);
  if (axis >= 0) std::sort(order.begin(), order.end(), [&](auto a, auto b) { return x_[a][axis] < x_[b][axis]; });
  for (std::size_t qa = 0; qa < n; ++qa) {
    const std::size_t i = order[qa];
    for (std::size_t qb = qa + 1; qb < n; ++qb) {
      const std::size_t j = order[qb];
      if (axis >= 0 && x_[j][axis] - x_[i][axis] > 2.0 * rmax) break;
      if (body_of_[i] >= 0 && body_of_[i] == body_of_[j]) continue;
      const double d = min_image(x_[i] - x_[j]).norm();
      if (d < radius_[i] + radius_[j])
        throw InputError(fmt::format("particles[{}]", std::max(id_of_[i], id_of_[j])),
                         fmt::format("overlaps particle {} by {:.3g} m in the initial state", std::min(id_of_[i], id_of_[j]),
                                     radius_[i] + radius_[j] - d));
    }
    for (std::size_t k = 0; k < meshes_.size(); ++k)
      for (const MeshContact& mc : meshes_[k].mesh.sphere_contacts(x_[i], radius_[i]))
        throw InputError(fmt::format("particles[{}]", id_of_[i]),
                         fmt::format("overlaps mesh {} (triangle {}) by {:.3g} m in the initial state", k, mc.triangle,
                                     radius_[i] - mc.distance));
    for (std::size_t k = 0; k < walls_.size(); ++k) {
      const double overlap = wall_overlap(i, walls_[k]);
      if (overlap > 0.0)
        throw InputError(fmt::format("particles[{}]", id_of_[i]),
                         fmt::format("overlaps wall {} by {:.3g} m in the initial state", k, overlap));
    }
  }
}

Vec3 System::wall_force(std::size_t k) const {
  Vec3 s = Vec3::Zero();
  for (std::size_t i = 0; i < x_.size(); ++i) s -= wall_slot_[i * walls_.size() + k];
  return s;
}

double System::kinetic_energy() const {
  sync_if_stale();
  double e = 0.0;
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (body_of_[i] < 0) e += 0.5 * mass_[i] * v_[i].squaredNorm();
  for (const Body& b : bodies_) e += 0.5 * b.mass * b.v.squaredNorm();
  return e;
}

double System::rotational_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (body_of_[i] < 0 && inv_inertia_[i] > 0.0) e += 0.5 / inv_inertia_[i] * w_[i].squaredNorm();
  for (const Body& b : bodies_) e += 0.5 * body_omega(b, b.q).dot(b.L);
  return e;
}

double System::gravitational_energy() const {
  sync_if_stale();
  double e = 0.0;
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (body_of_[i] < 0) e -= mass_[i] * options_.gravity.dot(x_[i]);
  for (const Body& b : bodies_) e -= b.mass * options_.gravity.dot(b.x);
  return e;
}

double System::elastic_energy() const {
  sync_if_stale();
  auto hertz = [](const PairConstants& k, double r_eff, double overlap) {
    return overlap > 0.0 && k.params.normal == NormalModel::hertz
               ? 8.0 / 15.0 * k.e_star * std::sqrt(r_eff) * std::pow(overlap, 2.5)
               : 0.0;
  };
  double e = 0.0;
  for (std::size_t p = 0; p < pair_i_.size(); ++p) {
    const std::uint32_t i = pair_i_[p], j = pair_j_[p];
    e += hertz(table_.pair(material_[i], material_[j]), effective_radius(radius_[i], radius_[j]),
               radius_[i] + radius_[j] - pair_vector(p).norm());
  }
  for (std::size_t i = 0; i < x_.size(); ++i)
    for (const PlaneWall& w : walls_)
      e += hertz(table_.pair(material_[i], w.material), radius_[i], wall_overlap(i, w));
  return e;
}

Vec3 System::momentum() const {
  sync_if_stale();
  Vec3 p = Vec3::Zero();
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (body_of_[i] < 0) p += mass_[i] * v_[i];
  for (const Body& b : bodies_) p += b.mass * b.v;
  return p;
}

Vec3 System::angular_momentum() const {
  sync_if_stale();
  Vec3 l = Vec3::Zero();
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (body_of_[i] >= 0) continue;
    l += mass_[i] * x_[i].cross(v_[i]);
    if (inv_inertia_[i] > 0.0) l += w_[i] / inv_inertia_[i];
  }
  for (const Body& b : bodies_) l += b.mass * b.x.cross(b.v) + b.L;
  return l;
}

}  // namespace demcal::dem
