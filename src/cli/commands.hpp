// Registration of the demcal subcommands; each lives in its own command_<name>.cpp.
#pragma once
#include <CLI/CLI.hpp>

namespace demcal::cli {

void add_doe_command(CLI::App& app);
void add_fit_command(CLI::App& app);
void add_paper_tables_command(CLI::App& app);
void add_export_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_lab_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_protocol_fit_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);
void add_loop_command(CLI::App& app);  // loop and synth

}  // namespace demcal::cli
