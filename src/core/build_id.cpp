#include "demcal/core/build_id.hpp"

#include "demcal/core/version.hpp"

namespace demcal::core {

const std::string& build_id() {
  // The only file that includes the generated description, so a new commit recompiles just this one.
  static const std::string id = std::string(demcal::version) + "+" +
#include "demcal/core/git_description.inc"
      ;
  return id;
}

}  // namespace demcal::core
