// The plain Hertz–Mindlin pair kernel (system_plain_kernel.hpp): geometry, then the law in two stages.
#include "system_plain_kernel.hpp"

#include <algorithm>
#include <cmath>

namespace demcal::dem::detail {

namespace {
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
}  // namespace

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
template void plain_hertz_pairs<true>(const PlainPairInputs&, std::size_t, std::size_t, double&, std::size_t&);
template void plain_hertz_pairs<false>(const PlainPairInputs&, std::size_t, std::size_t, double&, std::size_t&);

}  // namespace demcal::dem::detail
