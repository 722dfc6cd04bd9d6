// A virtual test's 3-D snapshot of its final state (a repose heap for ParaView), written by a writer
// that a layer above lab registers (the command line registers io's VTK writer), so that lab does not
// depend on io. No equation: output only.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "demcal/dem/system.hpp"

namespace demcal::lab {

// Writes `system` to files starting with `stem` (a path without extension); returns the paths written.
using SnapshotWriter = std::function<std::vector<std::string>(const std::string& stem, const dem::System& system)>;

// Registered once, before any test runs (tests may run concurrently and only read it).
void set_snapshot_writer(SnapshotWriter writer);

// <dir>/<name>.* through the registered writer; nothing when dir is empty or no writer is registered.
std::vector<std::string> write_snapshot(const std::string& dir, const std::string& name, const dem::System& system);

}  // namespace demcal::lab
