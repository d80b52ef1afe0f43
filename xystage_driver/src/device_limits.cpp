// The rules on the stage limits and the axis calibration (config/stage.yaml, driver.yaml calibration/):
// one place, used by the simulator, the comedi backend and the parameter loader alike.
#include <cmath>

#include "xystage_driver/device.h"
#include "xystage_params/config_error.h"

namespace xystage_driver {

using xystage_params::element;
using xystage_params::require;
using xystage_params::requireRelated;

void AxisCalibration::validate() const {
  require(std::isfinite(sensor_gain) && sensor_gain != 0.0, "sensor_gain", "must be finite and non-zero (m/V)");
  require(std::isfinite(sensor_offset), "sensor_offset", "must be finite (m)");
  require(std::isfinite(output_gain) && output_gain != 0.0, "output_gain", "must be finite and non-zero (V/V)");
  require(std::isfinite(output_offset), "output_offset", "must be finite (V)");
}

void DeviceLimits::validate() const {
  for (int a = 0; a < kAxisCount; ++a) {
    requireRelated(std::isfinite(voltage_min[a]) && std::isfinite(voltage_max[a]) && voltage_max[a] > voltage_min[a],
                   {element("voltage_max", a), element("voltage_min", a)}, "voltage_max must exceed voltage_min (V)");
    requireRelated(std::isfinite(travel_min[a]) && std::isfinite(travel_max[a]) && travel_max[a] > travel_min[a],
                   {element("travel_max", a), element("travel_min", a)}, "travel_max must exceed travel_min (m)");
  }
}

}  // namespace xystage_driver
