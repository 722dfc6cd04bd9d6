// The registered snapshot writer.
#include "demcal/lab/snapshot.hpp"

#include <filesystem>

namespace demcal::lab {

namespace {
SnapshotWriter& registered() {
  static SnapshotWriter writer;
  return writer;
}
}  // namespace

void set_snapshot_writer(SnapshotWriter writer) { registered() = std::move(writer); }

std::vector<std::string> write_snapshot(const std::string& dir, const std::string& name, const dem::System& system) {
  if (dir.empty() || !registered()) return {};
  std::filesystem::create_directories(dir);
  return registered()((std::filesystem::path(dir) / name).string(), system);
}

}  // namespace demcal::lab
