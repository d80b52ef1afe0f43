// The driver's parameter mapping (not real-time): which key of config/driver.yaml (private namespace),
// simulator.yaml (~simulator), plant.yaml (nominal_plant) and stage.yaml (stage) fills which field of
// DriverConfig. Only mapping: the rules live in the structs' validate(), the reading, type checks, defaults
// and error text in xystage_params (ParamTree). Every error names the full key and the file it came from.
//
// loadNominalPlants() and loadStageLimits() are the one reader of nominal_plant/ and stage/ for every
// package (the controller links xystage_driver_params for them).
#pragma once

#include <array>
#include <string>

#include "xystage_driver/driver_config.h"
#include "xystage_driver/linear_plant.h"
#include "xystage_params/param_tree.h"

namespace xystage_driver {

using xystage_params::ParamError;

/// nominal_plant/{x,y}/{numerator,denominator} (m/V, highest power first; number-strings accepted).
/// Binds fields <prefix>[0] and <prefix>[1] (the section's field prefix without its '.'). An improper or
/// degenerate plant is refused naming nominal_plant/<axis>, an improper one naming nominal_plant/<axis>/numerator,
/// an unstable one (requireStablePlant: a pole with Re >= 0) naming nominal_plant/<axis>/denominator.
std::array<TransferFunction, kAxisCount> loadNominalPlants(const xystage_params::Section& nominal_plant);

/// stage/{voltage,travel}_{min,max} ([x, y]), validated by DeviceLimits::validate() (fields
/// <prefix>voltage_max[1] ...).
DeviceLimits loadStageLimits(const xystage_params::Section& stage);

/// The whole driver configuration from a tree rooted at the driver's parent namespace (/xystage);
/// `driver` is the driver's namespace relative to it ("driver"). Validated (DriverConfig::validate()).
/// Throws ParamError.
DriverConfig loadDriverConfig(const xystage_params::ParamTree& tree, const std::string& driver);

}  // namespace xystage_driver
