#include "xystage_driver/master_watch.h"

#include <cmath>

#include "xystage_params/config_error.h"

namespace xystage_driver {

using xystage_params::require;
using xystage_params::requireRelated;

void MasterLossConfig::validate() const {
  require(std::isfinite(check_period) && check_period >= 0.01 && check_period <= 10.0, "check_period",
          "must be in [0.01, 10] s");
  requireRelated(std::isfinite(check_timeout) && check_timeout >= check_period && check_timeout <= 60.0,
                 {"check_timeout", "check_period"}, "check_timeout must be in [check_period, 60] s");
  // A shutdown before the first check after the loss could not tell a blip from a loss.
  requireRelated(std::isfinite(shutdown_after) && shutdown_after >= check_period && shutdown_after <= 3600.0,
                 {"shutdown_after", "check_period"}, "shutdown_after must be in [check_period, 3600] s");
}

const char* describeMasterCheck(MasterCheck check) {
  switch (check) {
    case MasterCheck::kNotYet:
      return "not checked yet";
    case MasterCheck::kRegistered:
      return "answers and lists this node";
    case MasterCheck::kUnreachable:
      return "does not answer";
    case MasterCheck::kUnregistered:
      return "answers but no longer lists this node (restarted: roscpp does not re-register)";
    case MasterCheck::kTimedOut:
      return "has not answered a check within master_loss/check_timeout";
  }
  return "?";
}

}  // namespace xystage_driver
