// Throughput of the DEM kernel on a settled bed of scaled powder spheres (issue 3, "Speed"):
// particle-steps per second = N·steps / wall time, for JKR + type A rolling and plain
// Hertz–Mindlin, per thread count, with the average number of contacts per particle.
// Shared by the demcal_bench executable (bench target) and `demcal bench`.
#pragma once
#include <cstdio>
#include <string>
#include <vector>

namespace demcal::io {

struct BedBenchOptions {
  long timed_steps = 8000;        // steps timed per thread count
  int size = 25;                  // the bed is size × size × layers spheres
  int layers = 8;
  std::vector<std::string> models{"jkr", "hertz"};  // "jkr" (JKR + type A rolling), "hertz"
  std::vector<int> threads{1, 2};
  long max_settle_steps = 200000;  // settling stops earlier once the bed is at rest
  // Add the lattice's spheres in a random order (seeded), as a factory adds particles wherever they
  // fall: neighbours in space are then far apart in memory unless the kernel reorders them.
  bool shuffled = false;
  // Timed runs per thread count, one after another on the same bed; with more than one the best and
  // the median are printed too (on a shared machine the best is the closest to an idle one).
  int repeats = 1;
  bool reorder = true;  // the kernel's renumbering in cell order (SystemOptions::reorder_interval)
  bool adapt_threads = true;  // one thread while it is faster than the team (SystemOptions::adapt_threads)
};

// InputError naming the option ("--steps", "--size", "--model", "--threads") and its range.
void validate(const BedBenchOptions& options);

// Settles each bed, then times it; prints one header line, one line per bed and one per thread
// count (M particle-steps/s, wall time, contacts/particle, neighbour rebuilds, peak RSS) to `out`.
void run_bed_bench(const BedBenchOptions& options, std::FILE* out = stdout);

}  // namespace demcal::io
