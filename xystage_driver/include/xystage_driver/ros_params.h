// ROS parameter loading for the driver (not real-time): reads config/driver.yaml (private namespace),
// config/simulator.yaml (~simulator), config/plant.yaml (nominal_plant) and config/stage.yaml (stage)
// into the ROS-free config structs. Every error names the full parameter name.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <ros/node_handle.h>

#include "xystage_driver/comedi_config.h"
#include "xystage_driver/sample_loop.h"
#include "xystage_driver/simulated_stage.h"

namespace xystage_driver {

/// A missing, mistyped or out-of-range parameter; what() names it fully, e.g.
/// "parameter /xystage/driver/simulator/noise/position_rms: must be >= 0 (got -1)".
class ParamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Typed access to the parameters under one namespace. Integers are accepted where doubles are expected.
class ParamReader {
 public:
  explicit ParamReader(const ros::NodeHandle& nh) : nh_(nh) {}
  ParamReader child(const std::string& ns) const { return ParamReader(ros::NodeHandle(nh_, ns)); }

  bool has(const std::string& key) const { return nh_.hasParam(key); }
  double getDouble(const std::string& key) const;
  int getInt(const std::string& key) const;
  bool getBool(const std::string& key) const;
  std::string getString(const std::string& key) const;
  /// A list of exactly `size` numbers (any size when size < 0).
  std::vector<double> getDoubles(const std::string& key, int size) const;
  std::vector<int> getInts(const std::string& key, int size) const;
  AxisArray getAxisArray(const std::string& key) const;

  /// Optional parameter: the default is used (and reported through `used_defaults`) when absent.
  double getDouble(const std::string& key, double fallback, std::vector<std::string>* used_defaults) const;
  int getInt(const std::string& key, int fallback, std::vector<std::string>* used_defaults) const;
  bool getBool(const std::string& key, bool fallback, std::vector<std::string>* used_defaults) const;

  /// Full name of a key, for messages.
  std::string fullName(const std::string& key) const { return nh_.resolveName(key); }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  ros::NodeHandle nh_;
};

/// Nominal plants (m/V) from `nominal_plant/{x,y}/{numerator,denominator}`.
std::array<TransferFunction, kAxisCount> loadNominalPlants(const ParamReader& nominal_plant);
/// Stage limits from `stage/{voltage,travel}_{min,max}`.
DeviceLimits loadStageLimits(const ParamReader& stage);
/// Per-axis calibration from `calibration/{x,y}/{sensor_gain,sensor_offset,output_gain,output_offset}`.
std::array<AxisCalibration, kAxisCount> loadCalibration(const ParamReader& calibration);

/// ~simulator/... plus the shared nominal plant, cross-coupling (nominal_plant/cross_coupling_db) and limits.
SimulatorConfig loadSimulatorConfig(const ParamReader& simulator, const ParamReader& nominal_plant,
                                    const DeviceLimits& limits, const std::array<AxisCalibration, kAxisCount>& calibration,
                                    double sample_period);
/// Loop parameters from the driver's private namespace (pacing, realtime/, safety/, ...).
LoopConfig loadLoopConfig(const ParamReader& driver, const DeviceLimits& limits);
/// ~comedi/... (device file, subdevices, channels, ranges, aref, calibration).
ComediConfig loadComediConfig(const ParamReader& comedi, const DeviceLimits& limits,
                              const std::array<AxisCalibration, kAxisCount>& calibration);

}  // namespace xystage_driver
