// A loop split into one contiguous share per thread, run with work stealing: each thread takes the
// chunks of its own share from the front, then those left in the other shares from the back.
//
// A thread thus mostly works on the share whose data it wrote last (when the shares match those of
// the loops around it), yet a thread on a slower core ends no later than the rest: the two vCPUs of
// this project's machines differ in speed for seconds at a time (perf: equal shares of a DEM step's
// pairs took one thread 65 % longer), and with fixed shares the faster one waited at the next
// barrier. The loop's iterations must be independent of each other; which thread runs a
// chunk then changes no result. No equation: chunk k of share s is items
// [b_s + k·c, min(b_{s+1}, b_s + (k+1)·c)) for share bounds b and chunk size c.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

namespace demcal::core {

class StealingShares {
 public:
  StealingShares() = default;
  // Share s holds items [bounds[s], bounds[s + 1]) (bounds non-decreasing, at least two), in
  // chunks of `chunk` items (chunk ≥ 1).
  StealingShares(const std::vector<std::size_t>& bounds, std::size_t chunk) {
    if (bounds.size() < 2) throw std::invalid_argument("StealingShares: bounds must be at least two items");
    reset(bounds.size() - 1, chunk, [&](std::size_t s) { return bounds[s]; });
  }
  // Sets up the next loop: n_shares shares, share s holding items [bound(s), bound(s + 1)), in
  // chunks of `chunk` items. The storage of earlier loops is reused, so a loop run at every step
  // (the DEM force passes and kicks) allocates nothing once it has seen its share count; with one
  // share, run() then makes a single call over everything.
  template <class Bound>
  void reset(std::size_t n_shares, std::size_t chunk, Bound&& bound) {
    if (n_shares == 0 || chunk == 0) throw std::invalid_argument("StealingShares: needs a share and a chunk ≥ 1");
    chunk_ = chunk;
    bounds_.resize(n_shares + 1);
    for (std::size_t s = 0; s <= n_shares; ++s) bounds_[s] = bound(s);
    if (!std::is_sorted(bounds_.begin(), bounds_.end()))
      throw std::invalid_argument("StealingShares: the bounds must not decrease");
    if (n_shares > capacity_) {
      ends_ = std::make_unique<Ends[]>(n_shares);
      capacity_ = n_shares;
    }
    n_shares_ = n_shares;
    for (std::size_t s = 0; s < n_shares; ++s) {
      const std::size_t n_chunks = (bounds_[s + 1] - bounds_[s] + chunk_ - 1) / chunk_;
      if (n_chunks > UINT32_MAX) throw std::invalid_argument("StealingShares: more than 2^32 - 1 chunks in one share");
      ends_[s].packed.store(std::uint64_t{n_chunks} << 32, std::memory_order_relaxed);
    }
  }
  std::size_t shares() const { return n_shares_; }
  // Runs body(i0, i1) on every chunk that thread `me` (0 ≤ me < shares()) takes; every thread of
  // the team calls it once, and together they run every chunk exactly once. With one share it
  // runs the whole share in one call.
  template <class Body>
  void run(std::size_t me, Body&& body) {
    const std::size_t n = n_shares_;
    if (n == 1) {
      body(bounds_[0], bounds_[1]);
      return;
    }
    std::uint32_t k;
    while (take(me, false, k)) body(begin(me, k), end(me, k));
    for (std::size_t o = 1; o < n; ++o) {
      const std::size_t s = (me + o) % n;
      while (take(s, true, k)) body(begin(s, k), end(s, k));
    }
  }

 private:
  std::size_t begin(std::size_t s, std::uint32_t k) const { return bounds_[s] + k * chunk_; }
  std::size_t end(std::size_t s, std::uint32_t k) const { return std::min(bounds_[s + 1], begin(s, k) + chunk_); }
  // Takes share s's front (or back) chunk k, if any is left. The chunks' results are published by
  // whatever joins the threads afterwards (a barrier), so the counters need atomicity only.
  bool take(std::size_t s, bool back, std::uint32_t& k) {
    std::atomic<std::uint64_t>& a = ends_[s].packed;
    std::uint64_t e = a.load(std::memory_order_relaxed);
    for (;;) {
      const auto front = static_cast<std::uint32_t>(e), last = static_cast<std::uint32_t>(e >> 32);
      if (front >= last) return false;
      const std::uint64_t next = back ? (std::uint64_t{last - 1u} << 32) | front : e + 1;
      if (a.compare_exchange_weak(e, next, std::memory_order_relaxed)) {
        k = back ? last - 1u : front;
        return true;
      }
    }
  }
  struct alignas(64) Ends {  // a cache line each: the next front chunk (low 32 bits) and the end
    std::atomic<std::uint64_t> packed{0};
  };
  std::vector<std::size_t> bounds_;
  std::size_t chunk_ = 1, n_shares_ = 0, capacity_ = 0;
  std::unique_ptr<Ends[]> ends_;
};

}  // namespace demcal::core
