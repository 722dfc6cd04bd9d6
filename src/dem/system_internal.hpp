// What two or more System sources (system*.cpp) use: helpers, and members every caller can inline.
//
// The helpers: a pair's JKR length, a rigid motion's velocity, the parallel loops' thread count and
// one particle's half-kick; the members: the periodic image shifts and the overlap with a plane wall.
#pragma once
#include <cstddef>
#include <cstdint>
#include <limits>
#include <omp.h>

#include "demcal/dem/system.hpp"

namespace demcal::dem::detail {

// s_δ of a pair (0 if it has no cohesion): the only cube root of the JKR law, cached per pair.
inline double jkr_length_of(const PairConstants& k, double r_eff) {
  return k.params.normal == NormalModel::jkr && k.params.surface_energy > 0.0
             ? jkr::length_scale(k.e_star, r_eff, k.params.surface_energy)
             : 0.0;
}
// The image code of a pair with no periodic shift (image_code in system_neighbours.cpp).
inline constexpr std::uint8_t no_shift = 13;  // code of (0,0,0) in (sx+1) + 3(sy+1) + 9(sz+1)
// Velocity of the point x of something moving rigidly like a PlaneWall (a wall, a mesh, a kinematic
// group): v + ω × (x − pivot) [m/s].
template <class Rigid>
Vec3 rigid_velocity(const Rigid& r, const Vec3& x) {
  return r.velocity + r.angular_velocity.cross(x - r.pivot);
}
// Below this many particles a parallel region costs more than it saves (results are identical).
inline constexpr std::size_t parallel_threshold = 256;
// The threads of the parallel loops: SystemOptions::threads, or OpenMP's default when 0.
inline int thread_count(const SystemOptions& o) { return o.threads > 0 ? o.threads : omp_get_max_threads(); }
// One particle's half-kick (System::half_kick's and the flat kicks'); v, w, f, t point at its 3
// components; roll_moment is its type A moments' sum, applied after the torques (contact_law.hpp).
template <bool implicit_rolling = true>
[[gnu::always_inline]] inline void flat_half_kick(double* v, double* w, const double* f, const double* t, double im,
                                                  double ii, double roll_moment, double h, const Vec3& g) {
  const bool moves = im > 0.0;
  for (int c = 0; c < 3; ++c) {
    const double kicked = v[c] + h * (f[c] * im + g[c]);
    v[c] = moves ? kicked : v[c];
    w[c] += (h * ii) * t[c];
  }
  if constexpr (implicit_rolling) rolling_friction_kick(w, roll_moment, ii, h);
}

}  // namespace demcal::dem::detail

namespace demcal::dem {

// Defined here, so that compute_forces can inline its 27 image shifts as before the split.
inline Vec3 System::image_shift(std::uint8_t code) const {
  const int s[3] = {code % 3 - 1, (code / 3) % 3 - 1, code / 9 - 1};
  Vec3 r;
  for (int a = 0; a < 3; ++a) r[a] = s[a] * (box_hi_[a] - box_lo_[a]);
  return r;
}

inline Vec3 System::pair_vector(std::size_t p) const {
  Vec3 d = x_[pair_i_[p]] - x_[pair_j_[p]];
  if (pair_shift_[p] != detail::no_shift) d -= image_shift(pair_shift_[p]);
  return d;
}

// Inline: the force loop asks it for every particle and wall each step.
[[gnu::always_inline]] inline double System::wall_overlap(std::size_t i, const PlaneWall& w) const {
  const Vec3 d = x_[i] - w.point;
  const double h = d.dot(w.normal);
  if (w.radius > 0.0 && (d - h * w.normal).squaredNorm() > w.radius * w.radius)
    return -std::numeric_limits<double>::infinity();
  return radius_[i] - h;
}

}  // namespace demcal::dem
