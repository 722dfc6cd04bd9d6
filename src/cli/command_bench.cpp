// demcal bench: DEM kernel throughput on a settled powder bed (the demcal_bench benchmark).
#include <string>

#include "commands.hpp"
#include "demcal/io/bench.hpp"

namespace demcal::cli {

void add_bench_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "DEM kernel throughput on a settled powder bed: particle-steps/s, "
                                          "contacts per particle, peak RSS, wall times");
  struct Args { io::BedBenchOptions options; std::string model = "both"; };
  auto a = std::make_shared<Args>();
  cmd->add_option("--steps", a->options.timed_steps, "steps timed per thread count")->capture_default_str();
  cmd->add_option("--size", a->options.size, "spheres across the periodic bed (25: 5000 spheres, 50: 20000)")
      ->capture_default_str();
  cmd->add_option("--repeat", a->options.repeats, "timed runs per thread count (best and median printed)")
      ->capture_default_str();
  cmd->add_flag("--shuffled", a->options.shuffled,
               "add the bed's spheres in random order (as a factory does), to time memory locality");
  cmd->add_flag("--no-reorder{false}", a->options.reorder,
               "never renumber the particles in cell order (to time what the renumbering gains)");
  cmd->add_flag("--fixed-team{false}", a->options.adapt_threads,
               "always the full team of threads, even while one thread is faster (to time what adapting gains)");
  cmd->add_option("--model", a->model, "jkr (JKR + type A rolling) | hertz | both")
      ->check(CLI::IsMember({"jkr", "hertz", "both"}))->capture_default_str();
  cmd->add_option("--threads", a->options.threads, "thread counts to time, comma-separated")
      ->delimiter(',')->default_str("1,2");
  cmd->callback([a] {
    if (a->model != "both") a->options.models = {a->model};
    io::run_bed_bench(a->options);
  });
}

}  // namespace demcal::cli
