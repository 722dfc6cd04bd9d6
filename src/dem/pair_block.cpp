#include "demcal/dem/pair_block.hpp"

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#define DEMCAL_PAIR_BLOCK_AVX512 1
#endif

namespace demcal::dem {
namespace {
// One pair into entry k; the subtractions in the order the vector path does them (x_i − x_j, then
// − s), so both give the same bits.
inline void fill_one(const PairBlockSource& src, std::size_t p, std::size_t k, PairBlock& b) {
  const std::size_t i = src.pi[p], j = src.pj[p], s = src.shift_code[p];
  const double* xi = src.x + 3 * i;
  const double* xj = src.x + 3 * j;
  const double* sh = src.shifts + 4 * s;
  b.dx[k] = (xi[0] - xj[0]) - sh[0];
  b.dy[k] = (xi[1] - xj[1]) - sh[1];
  b.dz[k] = (xi[2] - xj[2]) - sh[2];
  const double* vi = src.v + 3 * i;
  const double* vj = src.v + 3 * j;
  b.dvx[k] = vi[0] - vj[0];
  b.dvy[k] = vi[1] - vj[1];
  b.dvz[k] = vi[2] - vj[2];
  const double* wi = src.w + 3 * i;
  const double* wj = src.w + 3 * j;
  b.wix[k] = wi[0], b.wiy[k] = wi[1], b.wiz[k] = wi[2];
  b.wjx[k] = wj[0], b.wjy[k] = wj[1], b.wjz[k] = wj[2];
  b.ri[k] = src.radius_inv_mass[2 * i];
  b.rj[k] = src.radius_inv_mass[2 * j];
  b.inv_mass_sum[k] = src.radius_inv_mass[2 * i + 1] + src.radius_inv_mass[2 * j + 1];
}

#ifdef DEMCAL_PAIR_BLOCK_AVX512
// A particle's 3 components as (a, b, c, 0): the masked lane is not read, so the last particle's
// load does not run past its array.
inline __m256d load3(const double* p) { return _mm256_maskz_loadu_pd(0x7, p); }

// The masked forms with an explicit source: GCC 12's unmasked ones (and its casts and zero
// extensions, built on them) pass an undefined vector through, which -Wall reports as uninitialised.
inline __m512d join(__m256d lo, __m256d hi) {
  const __m512d zero = _mm512_setzero_pd();
  const __m512d l = _mm512_mask_insertf64x4(zero, 0xFF, zero, lo, 0);
  return _mm512_mask_insertf64x4(l, 0xFF, l, hi, 1);
}
inline __m256d join(__m128d lo, __m128d hi) { return _mm256_insertf128_pd(_mm256_zextpd128_pd256(lo), hi, 1); }
template <int lanes>
inline __m512d shuffle_lanes(__m512d a, __m512d b) { return _mm512_mask_shuffle_f64x2(a, 0xFF, a, b, lanes); }

// Eight quads (a, b, c, d), one per pair, into four 8-lane rows: rows[0] = (a0 … a7), and so on.
inline void transpose(const __m256d q[8], __m512d rows[4]) {
  const __m512d q01 = join(q[0], q[1]), q23 = join(q[2], q[3]), q45 = join(q[4], q[5]), q67 = join(q[6], q[7]);
  // (a0 a1 a2 a3 b0 b1 b2 b3) from q01 (elements 0–7) and q23 (8–15), and (c0 c1 c2 c3 d0 d1 d2 d3).
  const __m512i ab = _mm512_set_epi64(13, 9, 5, 1, 12, 8, 4, 0);
  const __m512i cd = _mm512_set_epi64(15, 11, 7, 3, 14, 10, 6, 2);
  const __m512d ab03 = _mm512_permutex2var_pd(q01, ab, q23), ab47 = _mm512_permutex2var_pd(q45, ab, q67);
  const __m512d cd03 = _mm512_permutex2var_pd(q01, cd, q23), cd47 = _mm512_permutex2var_pd(q45, cd, q67);
  // Lanes 0–1 of the first and 0–1 of the second (0x44), or lanes 2–3 of each (0xEE).
  rows[0] = shuffle_lanes<0x44>(ab03, ab47);
  rows[1] = shuffle_lanes<0xEE>(ab03, ab47);
  rows[2] = shuffle_lanes<0x44>(cd03, cd47);
  rows[3] = shuffle_lanes<0xEE>(cd03, cd47);
}
inline void transpose_store(const __m256d q[8], double* a, double* b, double* c) {
  __m512d rows[4];
  transpose(q, rows);
  _mm512_store_pd(a, rows[0]);
  _mm512_store_pd(b, rows[1]);
  _mm512_store_pd(c, rows[2]);
}

// Pairs [p, p + 8) into entries [k, k + 8), k a multiple of 8 (the rows' stores are aligned). One
// quantity at a time, so that its 8 quads stay in registers (all four at once spill to the stack).
inline void fill_eight(const PairBlockSource& src, std::size_t p, std::size_t k, PairBlock& b) {
  std::size_t i[8], j[8];
  for (int l = 0; l < 8; ++l) i[l] = src.pi[p + l], j[l] = src.pj[p + l];
  __m256d q[8];
  for (int l = 0; l < 8; ++l)
    q[l] = _mm256_sub_pd(_mm256_sub_pd(load3(src.x + 3 * i[l]), load3(src.x + 3 * j[l])),
                         _mm256_loadu_pd(src.shifts + 4 * std::size_t{src.shift_code[p + l]}));
  transpose_store(q, b.dx + k, b.dy + k, b.dz + k);
  for (int l = 0; l < 8; ++l) q[l] = _mm256_sub_pd(load3(src.v + 3 * i[l]), load3(src.v + 3 * j[l]));
  transpose_store(q, b.dvx + k, b.dvy + k, b.dvz + k);
  for (int l = 0; l < 8; ++l) q[l] = load3(src.w + 3 * i[l]);
  transpose_store(q, b.wix + k, b.wiy + k, b.wiz + k);
  for (int l = 0; l < 8; ++l) q[l] = load3(src.w + 3 * j[l]);
  transpose_store(q, b.wjx + k, b.wjy + k, b.wjz + k);
  // (R_i, 1/m_i, R_j, 1/m_j) per pair: two 2-lane loads instead of four gathers (each as slow as
  // its 8 loads and more).
  for (int l = 0; l < 8; ++l)
    q[l] = join(_mm_loadu_pd(src.radius_inv_mass + 2 * i[l]), _mm_loadu_pd(src.radius_inv_mass + 2 * j[l]));
  __m512d rows[4];
  transpose(q, rows);
  _mm512_store_pd(b.ri + k, rows[0]);
  _mm512_store_pd(b.rj + k, rows[2]);
  _mm512_store_pd(b.inv_mass_sum + k, _mm512_add_pd(rows[1], rows[3]));
}
#endif
}  // namespace

void fill_pair_block_scalar(const PairBlockSource& src, std::size_t p0, std::size_t n, PairBlock& block) {
  for (std::size_t k = 0; k < n; ++k) fill_one(src, p0 + k, k, block);
}

void fill_pair_block(const PairBlockSource& src, std::size_t p0, std::size_t n, PairBlock& block) {
  std::size_t k = 0;
#ifdef DEMCAL_PAIR_BLOCK_AVX512
  for (; k + 8 <= n; k += 8) fill_eight(src, p0 + k, k, block);
#endif
  for (; k < n; ++k) fill_one(src, p0 + k, k, block);
}

bool pair_block_vectorised() {
#ifdef DEMCAL_PAIR_BLOCK_AVX512
  return true;
#else
  return false;
#endif
}

}  // namespace demcal::dem
