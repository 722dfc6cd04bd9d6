// The plain Hertz–Mindlin pair kernel: every listed pair's contact, vectorised across pairs.
#pragma once
#include <cstddef>
#include <cstdint>

#include "demcal/dem/contact_law.hpp"
#include "demcal/dem/pair_block.hpp"

namespace demcal::dem::detail {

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
// Pairs [p0, p1) a block at a time; worst takes the largest overlap ratio, count the contacts.
template <bool one_material>
void plain_hertz_pairs(const PlainPairInputs& in, std::size_t p0, std::size_t p1, double& worst, std::size_t& count);
extern template void plain_hertz_pairs<true>(const PlainPairInputs&, std::size_t, std::size_t, double&, std::size_t&);
extern template void plain_hertz_pairs<false>(const PlainPairInputs&, std::size_t, std::size_t, double&, std::size_t&);

}  // namespace demcal::dem::detail
