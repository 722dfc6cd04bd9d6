// Which build of demcal is running: the version plus the git description of its sources, part of every run-store key.
#pragma once
#include <string>

namespace demcal::core {

// "<version>+<git describe --always --dirty>", e.g. "0.1.0+1a6e5df" or "0.1.0+1a6e5df-dirty";
// "<version>+unknown" when built outside a git checkout. Taken at build time (cmake/write_build_id.cmake).
// Uncommitted edits all read "-dirty": two differently edited trees of one commit share an id.
const std::string& build_id();

}  // namespace demcal::core
