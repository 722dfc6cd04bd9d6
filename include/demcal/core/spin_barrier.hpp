// A barrier for the threads of one team that waits by spinning, not by sleeping in the kernel.
//
// Why not OpenMP's barrier or std::barrier: on this project's machines a system call costs 1 µs
// (a futex wake, timed by a loop of 200,000), and libgomp made one at every barrier, fork and join
// of a DEM step (strace -c of a 5,000-sphere bench on two threads: 216,740 futex calls in 43,000
// steps, five per step); std::barrier (libstdc++ 12) puts a waiter to sleep in a futex after 16
// spins (bits/atomic_wait.h), and waking it costs more. That bed's step takes ~200 µs, so each
// call is ~0.5 % of it. The threads of the team should each have a core (as OpenMP's team does);
// if they have not, a waiter yields its core after spin_limit spins, so a team larger than the
// machine is slower but still correct. No equation: arrival k of n (0-based) in a round is the
// last if k = n − 1.
#pragma once
#include <atomic>
#include <cstdint>
#include <thread>

namespace demcal::core {

class SpinBarrier {
 public:
  SpinBarrier() = default;
  // Copies and moves (of the object that owns it) happen between rounds, when no thread waits at
  // it: the new barrier starts idle, as a fresh one.
  SpinBarrier(const SpinBarrier&) noexcept {}
  SpinBarrier& operator=(const SpinBarrier&) noexcept { return *this; }
  // Waits until n_threads threads (all passing the same n ≥ 1) have called it in this round.
  // Rounds follow each other: a thread may call it again as soon as it has returned.
  void arrive_and_wait(std::uint32_t n_threads) {
    if (n_threads <= 1) return;
    const std::uint32_t round = round_.load(std::memory_order_acquire);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) == n_threads - 1) {
      // The count is reset before the round is released, so the next round's arrivals (which
      // come after they see the new round) count from 0.
      arrived_.store(0, std::memory_order_relaxed);
      round_.store(round + 1, std::memory_order_release);
      return;
    }
    for (std::uint32_t spins = 0; round_.load(std::memory_order_acquire) == round;) {
      if (spins < spin_limit) {
        ++spins;
#if defined(__x86_64__) || defined(__i386__)
        __builtin_ia32_pause();
#endif
      } else {
        std::this_thread::yield();
      }
    }
  }

 private:
  // 2^14 pause instructions, 0.3 ms on this machine kind (2^20 took 19–20 ms): far longer than a
  // step's waits when each thread has a core (a few µs), short enough that threads sharing a core
  // (tests run side by side, a campaign's jobs) soon let each other run.
  static constexpr std::uint32_t spin_limit = 1u << 14;
  // On separate lines: the waiters read round_ while the arrivals write arrived_.
  alignas(64) std::atomic<std::uint32_t> arrived_{0};
  alignas(64) std::atomic<std::uint32_t> round_{0};
};

}  // namespace demcal::core
