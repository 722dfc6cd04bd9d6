// The plain kernel's pair blocks: the vectorised fill (8 pairs at a time, transposed) against the
// one-pair-at-a-time fill and against the quantities written out by hand, on random pairs with
// random image shifts, block lengths that are not multiples of 8, and the last particle in a pair
// (whose 4-lane load must stop at its array's end).
#include <doctest/doctest.h>

#include <cstring>
#include <fmt/format.h>
#include <memory>
#include <random>
#include <vector>

#include "demcal/dem/pair_block.hpp"

using namespace demcal::dem;

namespace {
// Byte equality, so that the vectorised path must give the scalar path's bits, not values near them.
bool same_bits(const double* a, const double* b, std::size_t n) { return std::memcmp(a, b, n * sizeof(double)) == 0; }
}  // namespace

TEST_CASE("a pair block holds x_i - x_j - s, v_i - v_j, the spins, the radii and 1/m_i + 1/m_j of each pair") {
  MESSAGE(fmt::format("fill_pair_block is {}vectorised in this build", pair_block_vectorised() ? "" : "not "));
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.1, 2.0);
  const std::size_t n_particles = 97, n_pairs = 300;
  std::vector<double> x(3 * n_particles), v(3 * n_particles), w(3 * n_particles), rim(2 * n_particles);
  for (auto* a : {&x, &v, &w})
    for (double& e : *a) e = u(rng);
  for (double& e : rim) e = pos(rng);
  std::vector<double> shifts(4 * 27);
  for (std::size_t c = 0; c < 27; ++c)
    for (int a = 0; a < 3; ++a) shifts[4 * c + a] = 3.0 * u(rng);
  std::vector<std::uint32_t> pi(n_pairs), pj(n_pairs), code(n_pairs);
  std::uniform_int_distribution<std::uint32_t> particle(0, n_particles - 1), image(0, 26);
  for (std::size_t p = 0; p < n_pairs; ++p) pi[p] = particle(rng), pj[p] = particle(rng), code[p] = image(rng);
  pj[5] = n_particles - 1;  // the last particle on either side, in the vectorised part of a block
  pi[13] = n_particles - 1;
  const PairBlockSource src{pi.data(), pj.data(), code.data(), shifts.data(), x.data(), v.data(), w.data(), rim.data()};

  auto vec = std::make_unique<PairBlock>(), ref = std::make_unique<PairBlock>();
  for (const std::size_t p0 : {std::size_t{0}, std::size_t{3}, std::size_t{41}})
    for (const std::size_t n : {std::size_t{8}, std::size_t{13}, std::size_t{1}, PairBlock::capacity}) {
      CAPTURE(p0);
      CAPTURE(n);
      if (p0 + n > n_pairs) continue;
      fill_pair_block(src, p0, n, *vec);
      fill_pair_block_scalar(src, p0, n, *ref);
      const PairBlock& b = *vec;
      for (const auto field : {&PairBlock::dx, &PairBlock::dy, &PairBlock::dz, &PairBlock::dvx, &PairBlock::dvy,
                               &PairBlock::dvz, &PairBlock::wix, &PairBlock::wiy, &PairBlock::wiz, &PairBlock::wjx,
                               &PairBlock::wjy, &PairBlock::wjz, &PairBlock::ri, &PairBlock::rj,
                               &PairBlock::inv_mass_sum})
        CHECK(same_bits(b.*field, (*ref).*field, n));
      for (std::size_t k = 0; k < n; ++k) {
        const std::size_t p = p0 + k, i = pi[p], j = pj[p], s = code[p];
        CHECK(b.dx[k] == x[3 * i] - x[3 * j] - shifts[4 * s]);
        CHECK(b.dz[k] == x[3 * i + 2] - x[3 * j + 2] - shifts[4 * s + 2]);
        CHECK(b.dvy[k] == v[3 * i + 1] - v[3 * j + 1]);
        CHECK(b.wix[k] == w[3 * i]);
        CHECK(b.wjz[k] == w[3 * j + 2]);
        CHECK(b.ri[k] == rim[2 * i]);
        CHECK(b.rj[k] == rim[2 * j]);
        CHECK(b.inv_mass_sum[k] == rim[2 * i + 1] + rim[2 * j + 1]);
      }
    }
}
