// demcal command line: one subcommand per job (doe, fit, paper-tables, export, simulate, bench, lab).
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>

#include "commands.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/version.hpp"
#include "demcal/io/vtk_output.hpp"
#include "demcal/lab/snapshot.hpp"

int main(int argc, char** argv) {
  // A test given a VTK directory (lab --vtk, a campaign's verification runs) leaves its final state there.
  demcal::lab::set_snapshot_writer(demcal::io::write_system_snapshot);
  CLI::App app{"demcal: design-of-experiments calibration of DEM contact parameters"};
  app.set_version_flag("--version", demcal::version);
  app.require_subcommand(1);
  demcal::cli::add_doe_command(app);
  demcal::cli::add_fit_command(app);
  demcal::cli::add_paper_tables_command(app);
  demcal::cli::add_export_command(app);
  demcal::cli::add_simulate_command(app);
  demcal::cli::add_bench_command(app);
  demcal::cli::add_lab_command(app);
  demcal::cli::add_sweep_command(app);
  demcal::cli::add_protocol_fit_command(app);
  demcal::cli::add_calibrate_command(app);
  demcal::cli::add_loop_command(app);
  // DEMCAL_PARSE_ONLY=1: parse and check the command line, run nothing (the docs' commands are checked
  // so). The main app's parse-complete callback comes after every check and before any subcommand runs.
  if (std::getenv("DEMCAL_PARSE_ONLY")) app.parse_complete_callback([] { throw CLI::Success(); });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version end with 0; every command-line error with 2, as an input error does.
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const demcal::core::InputError& e) {
    std::cerr << "demcal: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "demcal: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
