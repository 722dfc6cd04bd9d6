// Pair blocks: the plain pair kernel's inputs for a run of listed pairs, copied into one unit-stride
// array per quantity: d = x_i − x_j − s (s the pair's periodic image shift) [m], Δv = v_i − v_j
// [m/s], ω_i and ω_j [rad/s], R_i and R_j [m], 1/m_i + 1/m_j [1/kg].
//
// Why: a loop over pairs that reads its particles through the pair list has to gather every one
// of these ~25 doubles per pair, and GCC 12 builds each 8-lane gather from scalar loads and
// inserts (about 1,100 of the vectorised kernel's 1,900 instructions per 8 pairs). Copying a
// particle's position, velocity and spin as whole 4-lane vectors and transposing 8 pairs at a
// time into the block makes the kernel's own reads contiguous.
#pragma once
#include <cstddef>
#include <cstdint>

namespace demcal::dem {

// The L1 data cache of this machine kind's core (Zen 5: getconf LEVEL1_DCACHE_SIZE) [bytes].
constexpr std::size_t l1_data_cache_bytes = 48 * 1024;

struct PairBlock {
  // 64 pairs: this block (15 arrays of 512 B) and the kernel's two staging blocks after it (19 more
  // arrays) are 17 KB, inside l1_data_cache_bytes. At 256 pairs they were 68 KB, and the stages read
  // each other's output back from L2; 64 was 1.05-1.07x faster than 256 at 5,000 spheres and
  // 1.04-1.09x at 20,000; 32 was 1.03x faster than 256 and not clearly different from 64 (side by side).
  static constexpr std::size_t capacity = 64;
  alignas(64) double dx[capacity], dy[capacity], dz[capacity];
  alignas(64) double dvx[capacity], dvy[capacity], dvz[capacity];
  alignas(64) double wix[capacity], wiy[capacity], wiz[capacity];
  alignas(64) double wjx[capacity], wjy[capacity], wjz[capacity];
  alignas(64) double ri[capacity], rj[capacity], inv_mass_sum[capacity];
};

// Where a block's inputs come from: the pair list and the particle arrays (x, v, w: 3 doubles per
// particle; shifts: 27 image shifts of 4 doubles each, the 4th unused).
struct PairBlockSource {
  const std::uint32_t* pi;
  const std::uint32_t* pj;
  const std::uint32_t* shift_code;
  const double* shifts;
  const double* x;
  const double* v;
  const double* w;
  const double* radius_inv_mass;  // (R, 1/m) per particle [m, 1/kg]
};

// Fills entries [0, n) of the block from pairs [p0, p0 + n), n ≤ PairBlock::capacity. Built with
// AVX-512 it copies 8 pairs at a time as vectors; the entries are the same bits either way.
void fill_pair_block(const PairBlockSource& src, std::size_t p0, std::size_t n, PairBlock& block);
// The same, one pair at a time: the path without AVX-512, and the reference the tests compare with.
void fill_pair_block_scalar(const PairBlockSource& src, std::size_t p0, std::size_t n, PairBlock& block);
// Whether fill_pair_block uses AVX-512 in this build.
bool pair_block_vectorised();

}  // namespace demcal::dem
