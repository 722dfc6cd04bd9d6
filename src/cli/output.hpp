// What the commands share: reading their inputs (parameter sets, configs, lists, overrides), the units responses are
// shown in, and the files every report-writing command produces (plain text files and the report's tables as CSV).
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "demcal/core/parameter_set.hpp"
#include "demcal/core/report.hpp"

namespace demcal::cli {

// NAME=VALUE overrides, so a sweep can be run from the shell without editing the parameter file; InputError("--set ...")
// for a malformed spec or a name the set does not hold.
void apply_override(core::ParameterSet& s, const std::string& spec);

// Responses are SI; people read lengths in mm and angles in degrees: value × per_si in `name`.
struct DisplayUnit {
  std::string name;
  double per_si;
};
DisplayUnit display_unit(const std::string& si_unit);

// The paper-data set is the one `demcal export --paper-data` writes (its inversion at its default seed), not
// one per run seed: its values move in the ninth digit with the sampling seed, and a chaotic heap turns
// that into another angle, so --seed would change the parameters as well as the pour.
core::ParameterSet load_parameters(const std::string& file, bool paper, const std::string& data);

// The repose and mixing tests need their apparatus; the bundled geometry unless the config names one.
nlohmann::json with_default_geometry(const std::string& test, nlohmann::json config);

// The JSON object of --config FILE (empty path: {}); InputError("--config") if unreadable or not JSON.
nlohmann::json load_config(const std::string& path);

// "0.1,0.2,0.3" as numbers; InputError(field) naming an item that is not a number.
std::vector<double> parse_list(const std::string& text, const std::string& field);

// A small test's run gains little from a second thread, so by default (0) each core runs a replicate of its own.
int jobs_or_cores(int jobs);

// Writes `text` to `path`; InputError("--out", ...) if it cannot.
void write_text(const std::filesystem::path& path, const std::string& text);
// Every report table as CSV too (tables/<section>-<k>.csv), for spreadsheets and scripts.
std::vector<std::string> write_tables(const core::Report& report, const std::filesystem::path& dir);

}  // namespace demcal::cli
