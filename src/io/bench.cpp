#include "demcal/io/bench.hpp"

#include <algorithm>
#include <chrono>
#include <fmt/format.h>
#include <omp.h>
#include <random>
#include <sys/resource.h>
#include <time.h>

#include "demcal/core/error.hpp"
#include "demcal/dem/system.hpp"

namespace demcal::io {

using namespace demcal::dem;
using core::InputError;

namespace {
constexpr double d = 1.27e-3, r = d / 2, spacing = 1.1 * d;

// CPU time of the whole process [s]: on a shared machine it moves far less than wall time when
// another job takes the second core, so two builds can be compared on one thread by it.
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

System make_bed(bool cohesive, int nx, int ny, int nz, bool shuffled, bool reorder) {
  const Material powder{"powder", 3e7, 0.296, 1833};
  InteractionTable t({powder});
  PairParams p;
  p.restitution = 0.15;
  p.static_friction = 0.89;
  if (cohesive) {
    p.normal = NormalModel::jkr;
    p.surface_energy = 0.16;
    p.rolling = RollingModel::constant_torque;
    p.rolling_friction = 0.32;
  }
  t.set_pair(0, 0, p);
  SystemOptions so;
  if (!reorder) so.reorder_interval = 0;
  System s(std::move(t), so);
  s.add_wall(PlaneWall{Vec3::Zero(), Vec3::UnitZ(), 0});
  s.set_periodic(0, 0.0, nx * spacing);
  s.set_periodic(1, 0.0, ny * spacing);
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(-0.03 * d, 0.03 * d);
  std::vector<Vec3> sites;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        sites.emplace_back((i + 0.5) * spacing + u(rng), (j + 0.5) * spacing + u(rng), r + 0.05 * d + k * spacing + u(rng));
  if (shuffled) std::shuffle(sites.begin(), sites.end(), rng);
  for (const Vec3& x : sites) {
    SphereSpec sp;
    sp.radius = r;
    sp.position = x;
    s.add_sphere(sp);
  }
  s.check_no_overlaps();
  s.set_time_step(3.3e-6);
  return s;
}

void bench_bed(std::FILE* out, bool cohesive, const BedBenchOptions& o) {
  System s = make_bed(cohesive, o.size, o.size, o.layers, o.shuffled, o.reorder);
  s.set_adapt_threads(o.adapt_threads);
  // Settling is not timed per thread count; it runs on the most threads asked for.
  omp_set_num_threads(*std::max_element(o.threads.begin(), o.threads.end()));
  const auto t0 = std::chrono::steady_clock::now();
  // Settled: kinetic energy per particle below 1e-4 of the energy of falling one diameter.
  const double ke_settled = 1e-4 * s.size() * s.mass(0) * 9.81 * d;
  long settle_steps = 0;
  while (settle_steps < o.max_settle_steps) {
    s.run(1000);
    settle_steps += 1000;
    if (settle_steps >= 12000 && s.kinetic_energy() < ke_settled) break;
  }
  const double settle_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string model = cohesive ? "JKR + type A rolling" : "Hertz-Mindlin      ";
  fmt::print(out, "bed {}x{}x{} = {} spheres{}{}, {}: settled {} steps ({:.3g} s sim, {:.1f} s wall), KE {:.3g} J\n",
             o.size, o.size, o.layers, s.size(), o.shuffled ? " added in random order" : "", o.reorder ? "" : " (never reordered)", model, settle_steps, s.time(), settle_s, s.kinetic_energy());
  std::fflush(out);
  for (int threads : o.threads) {
    omp_set_num_threads(threads);
    std::vector<double> rates;
    for (int rep = 0; rep < o.repeats; ++rep) {
      const std::size_t rebuilds0 = s.neighbour_rebuilds();
      const std::uint64_t team0 = s.timed_team_steps(), full0 = s.full_team_steps();
      double contacts = 0, pairs = 0;
      const auto t1 = std::chrono::steady_clock::now();
      const double cpu1 = process_cpu_s();
      const long chunk = 100;
      long timed = 0;
      for (; timed < o.timed_steps; timed += chunk) {
        s.run(chunk);
        contacts += s.contact_count();
        pairs += s.neighbour_pair_count();
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      const double cpu = process_cpu_s() - cpu1;
      const double rate = static_cast<double>(s.size()) * timed / wall;
      rates.push_back(rate);
      const std::uint64_t team_steps = s.timed_team_steps() - team0;
      const std::string team = threads == 1 ? ""
          : !o.adapt_threads ? " | team fixed"
          : fmt::format(" | full team {:.0f} % of steps", team_steps ? 100.0 * (s.full_team_steps() - full0) / team_steps : 100.0);
      fmt::print(out,
                 "  {} | {} thread{} | {:6.2f} M particle-steps/s | {} steps in {:.2f} s | "
                 "{:.2f} contacts/particle | {:.2f} listed pairs/particle | {} rebuilds | peak RSS {:.0f} MB | CPU {:.2f} s ({:.2f} M per CPU-s){}\n",
                 model, threads, threads > 1 ? "s" : " ", rate / 1e6, timed, wall,
                 2.0 * contacts / static_cast<double>(timed / chunk) / s.size(),
                 pairs / static_cast<double>(timed / chunk) / s.size(), s.neighbour_rebuilds() - rebuilds0,
                 peak_rss_mb(), cpu, static_cast<double>(s.size()) * timed / cpu / 1e6, team);
      std::fflush(out);
    }
    if (rates.size() > 1) {
      std::sort(rates.begin(), rates.end());
      const std::size_t m = rates.size();
      const double median = m % 2 ? rates[m / 2] : 0.5 * (rates[m / 2 - 1] + rates[m / 2]);
      fmt::print(out, "  {} | {} thread{} | best {:.2f} M, median {:.2f} M, worst {:.2f} M particle-steps/s of {} runs\n",
                 model, threads, threads > 1 ? "s" : " ", rates.back() / 1e6, median / 1e6, rates.front() / 1e6, m);
      std::fflush(out);
    }
  }
}
}  // namespace

void validate(const BedBenchOptions& o) {
  core::require_in_range("--steps", static_cast<long long>(o.timed_steps), 100LL, 100000000LL);
  // The periodic period must hold 3 interaction ranges: at least 4 spheres across.
  core::require_in_range("--size", static_cast<long long>(o.size), 4LL, 200LL);
  core::require_in_range("layers", static_cast<long long>(o.layers), 1LL, 100LL);
  core::require_in_range("max_settle_steps", static_cast<long long>(o.max_settle_steps), 1000LL, 100000000LL);
  if (o.models.empty()) throw InputError("--model", "give jkr, hertz or both");
  for (const auto& m : o.models)
    if (m != "jkr" && m != "hertz") throw InputError("--model", fmt::format("is '{}'; allowed: jkr, hertz, both", m));
  if (o.threads.empty()) throw InputError("--threads", "give at least one thread count");
  for (int t : o.threads) core::require_in_range("--threads", static_cast<long long>(t), 1LL, 1024LL);
  core::require_in_range("--repeat", static_cast<long long>(o.repeats), 1LL, 1000LL);
}

void run_bed_bench(const BedBenchOptions& o, std::FILE* out) {
  validate(o);
  fmt::print(out, "demcal DEM bench: d = 1.27 mm, rho 1833, G 3e7, nu 0.296, e 0.15, mu_s 0.89; "
                  "JKR gamma 0.16, mu_r 0.32; dt 3.3e-6 s; periodic x, y; floor\n");
  for (bool cohesive : {true, false})
    if (std::find(o.models.begin(), o.models.end(), cohesive ? "jkr" : "hertz") != o.models.end())
      bench_bed(out, cohesive, o);
}

}  // namespace demcal::io
