#include "xystage_driver/device_factory.h"

#include "xystage_driver/fault_injecting_device.h"

#ifdef XYSTAGE_HAVE_COMEDI
#include "xystage_driver/comedi_device.h"
#endif

namespace xystage_driver {

bool comediBackendAvailable() {
#ifdef XYSTAGE_HAVE_COMEDI
  return true;
#else
  return false;
#endif
}

std::unique_ptr<Device> makeDevice(const DeviceParameters& parameters, std::string* why_not) {
  try {
    if (parameters.backend == "simulator") {
      // Controller stalls and loop overruns are injected around the simulator (the hardware has none).
      return std::make_unique<FaultInjectingDevice>(std::make_unique<SimulatedStage>(parameters.simulator),
                                                    parameters.simulator.sample_period);
    }
    if (parameters.backend == "comedi") {
#ifdef XYSTAGE_HAVE_COMEDI
      return std::make_unique<ComediDevice>(parameters.comedi);
#else
      if (why_not)
        *why_not = "backend 'comedi' requested, but this build has no comedilib (install libcomedi-dev and rebuild)";
      return nullptr;
#endif
    }
    if (why_not) *why_not = "backend must be 'simulator' or 'comedi', got '" + parameters.backend + "'";
  } catch (const std::exception& e) {
    if (why_not) *why_not = e.what();
  }
  return nullptr;
}

}  // namespace xystage_driver
