// Auxiliary analog inputs (driver ~aux_inputs): the rules on the list, shared by every backend, and the
// simulator's inputs, which read the detector model (or ground). ROS-free.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "xystage_driver/detector.h"
#include "xystage_driver/device.h"

namespace xystage_driver {

/// One entry of driver ~aux_inputs: the input, and for the simulator what produces its voltage.
struct AuxInputParams {
  AuxInputConfig input;
  std::string source = "detector";  ///< simulator only: detector (the detector model) | ground (0 V)
};

/// The inputs of a parameter list, in order.
std::vector<AuxInputConfig> auxInputConfigs(const std::vector<AuxInputParams>& params);

/// At most kAuxInputCount inputs, names unique and non-empty, channels >= 0 and distinct, range >= 0, scale finite
/// and non-zero, offset finite, unit non-empty. Throws xystage_params::ConfigError naming "aux_inputs[i].<field>".
void validateAuxInputs(const std::vector<AuxInputConfig>& inputs);
/// validateAuxInputs, and each source one the simulator knows; `detector_enabled`: whether a 'detector' source has
/// a detector (`detector_field` is named when not).
void validateSimulatedAuxInputs(const std::vector<AuxInputParams>& inputs, bool detector_enabled,
                                const std::string& detector_field = "detector.enabled");

/// The simulator's auxiliary inputs: each reads its source's voltage v and reports scale * v + offset.
class SimulatedAuxInputs {
 public:
  /// Throws xystage_params::ConfigError for an invalid list or detector.
  SimulatedAuxInputs(const std::vector<AuxInputParams>& inputs, const DetectorConfig& detector, double sample_period,
                     std::uint64_t seed);

  // ---- not real-time safe ----
  std::vector<AuxInputConfig> configs() const { return configs_; }
  /// The detector model, nullptr when it is off.
  const Detector* detector() const { return detector_.get(); }

  // ---- real-time safe ----
  bool active() const noexcept { return count_ > 0; }
  void reset(const AxisArray& true_position) noexcept;
  /// Fills aux[0..count) for the sample at `true_position` (the rest untouched).
  void read(const AxisArray& true_position, AuxArray& aux) noexcept;
  /// A sample period passes without a reading.
  void advance(const AxisArray& true_position) noexcept;

 private:
  enum class Source : std::uint8_t { kDetector, kGround };
  std::vector<AuxInputConfig> configs_;
  std::array<Source, kAuxInputCount> sources_{};
  int count_ = 0;
  std::unique_ptr<Detector> detector_;
};

}  // namespace xystage_driver
