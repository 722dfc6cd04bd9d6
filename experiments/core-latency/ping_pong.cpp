// One cache line passed back and forth between two vCPUs: the one-way time of a line that one core
// wrote and the other reads (what a thread pays for every pair result or position it reads along
// the face of another thread's share). Build and run (Linux, two vCPUs at least):
//   g++ -O2 -pthread experiments/core-latency/ping_pong.cpp -o /tmp/ping_pong && /tmp/ping_pong [cpu_a] [cpu_b]
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

namespace {

alignas(64) std::atomic<long> turn{0};  // even: cpu_a's move, odd: cpu_b's

bool pin_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

// Waits for its turn (parity) and hands the line over, `moves` times.
void play(long first, long moves) {
  for (long k = first; k < moves; k += 2) {
    while (turn.load(std::memory_order_acquire) != k) {}
    turn.store(k + 1, std::memory_order_release);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int cpu_a = argc > 1 ? std::atoi(argv[1]) : 0, cpu_b = argc > 2 ? std::atoi(argv[2]) : 1;
  if (cpu_a == cpu_b) {  // both spinning on one vCPU would hand over once a scheduler time slice
    std::fprintf(stderr, "ping_pong: cpu_a and cpu_b must differ (got %d twice)\n", cpu_a);
    return 2;
  }
  constexpr long moves = 2'000'000;
  bool pinned_b = true;
  std::thread other([&] {
    pinned_b = pin_to(cpu_b);
    play(1, moves);
  });
  if (!pin_to(cpu_a)) std::fprintf(stderr, "ping_pong: cannot pin to cpu %d\n", cpu_a);
  const auto t0 = std::chrono::steady_clock::now();
  play(0, moves);
  other.join();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!pinned_b) std::fprintf(stderr, "ping_pong: cannot pin to cpu %d\n", cpu_b);
  std::printf("cpu %d <-> cpu %d: %.1f ns one way (%ld moves in %.3f s)\n", cpu_a, cpu_b, s / moves * 1e9, moves, s);
}
