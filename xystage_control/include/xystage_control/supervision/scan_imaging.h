// What a scan goal asks for an image, checked against the move it will image before anything moves: which auxiliary
// input, the pixel grid (by default the raster's rectangle or the path's bounding box), the binning, and the scan's
// parts (traces and retraces) in samples of the trajectory proper, where the MoveRecord feeds its ScanImager.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "xystage_control/imaging/scan_imager.h"
#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

/// The Trajectory goal's image_* fields (SI; counts signed so that a negative one from C++ is caught).
struct ImageGoal {
  std::string input;                        ///< auxiliary input's name, "" = no image
  std::array<std::int64_t, 2> pixels{0, 0};  ///< columns (x), rows (y)
  int binning = 0;                          ///< 0 = measured position, 1 = reference
  AxisArray origin{};                       ///< m
  AxisArray size{};                         ///< m; both 0 = the scan's own extent

  bool requested() const { return !input.empty(); }
};

/// An auxiliary input as the driver names it (~aux_inputs, in the order of Sample::aux).
struct AuxInputLabel {
  std::string name, unit;
};

/// A checked image request and where its samples come from. `lines` count samples of the trajectory proper.
struct ImagePlan {
  ImageRequest request;
  ScanLines lines;
  AuxInputLabel input;
};

/// The plan for imaging `move` (built from `request`), or nullopt with *why naming the field ("image_pixels[0] must
/// be 1 .. 4096, got 0"). A goal without image_input gets nullopt and an empty *why, unless it sets another image
/// field (refused: "image_pixels is set but image_input is empty").
std::optional<ImagePlan> planImage(const ImageGoal& goal, const TrajectoryRequest& request,
                                   const PreparedTrajectory& move, const std::vector<AuxInputLabel>& inputs,
                                   std::string* why);

}  // namespace xystage_control
