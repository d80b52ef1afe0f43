// Chooses the Device backend from the `backend` parameter: the simulator (default) or comedi.
#pragma once

#include <memory>
#include <string>

#include "xystage_driver/comedi_config.h"
#include "xystage_driver/simulated_stage.h"

namespace xystage_driver {

struct DeviceParameters {
  std::string backend = "simulator";  ///< "simulator" or "comedi"
  SimulatorConfig simulator;
  ComediConfig comedi;
};

/// True when this build includes the comedilib backend.
bool comediBackendAvailable();

/// A closed device of the requested backend (the simulator wrapped in a FaultInjectingDevice), or nullptr with
/// the reason (unknown backend, comedi not built, invalid configuration).
std::unique_ptr<Device> makeDevice(const DeviceParameters& parameters, std::string* why_not);

}  // namespace xystage_driver
