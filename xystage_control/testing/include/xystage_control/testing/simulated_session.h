// In-process closed loop on the driver's simulator: SimulatedStage (in a FaultInjectingDevice) + its LoopCore
// stepped on the caller's thread (SteppedLoop) + TrajectoryControlLaw + MoveMonitor, the same objects the
// nodelets wire together, driven synchronously.
// Used by the integration tests and by control_bench; ROS-free. A harness, not part of the controller: built
// into the library xystage_control_testing, which is not installed (nor is this header).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "xystage_control/control/gain_design.h"
#include "xystage_control/learning/learning.h"
#include "xystage_control/supervision/move_monitor.h"
#include "xystage_control/law/trajectory_control_law.h"
#include "xystage_control/trajectory/trajectory_builder.h"
#include "xystage_driver/fault_injecting_device.h"
#include "xystage_driver/simulated_stage.h"
#include "xystage_driver/testing/stepped_loop.h"

namespace xystage_control {

class SimulatedSession {
 public:
  struct Outcome {
    bool accepted = false;
    std::string why_not;
    MoveResult result;
    std::shared_ptr<PreparedTrajectory> move;
    std::vector<xystage_driver::Sample> samples;  ///< every sample of the move (when asked for)
  };

  /// Starts the loop (stepped) with the stage resting at `initial_voltage` on both axes, attaches the law
  /// and holds the current position in FEEDBACK. Throws std::runtime_error when the loop cannot start.
  /// `feedforward_plants` (m/V): the plants the feedforward inverts; null: the simulator's nominal ones
  /// (ident_bench gives an identified plant here).
  SimulatedSession(const xystage_driver::SimulatorConfig& simulator, const PidParameterSet& gains,
                   const TrajectorySettings& settings, double initial_voltage = 5.0,
                   const std::array<xystage_driver::TransferFunction, 2>* feedforward_plants = nullptr);
  ~SimulatedSession();

  /// Run `seconds` of loop time.
  void run(double seconds);
  /// Validate, play and measure one move; runs the loop until the move is over (plus `tail` s of hold).
  Outcome move(const TrajectoryRequest& request, bool keep_samples = false, double tail = 0.0);
  /// As move() (samples kept by default), with `correction` (V per axis over the trajectory proper, empty for none) added to the feedforward
  /// (learning::addCorrection, within the axes' output range) before the move is handed to the loop; refused (not
  /// accepted, why_not) when it does not fit.
  /// (Not an overload of move(): `{}` for the correction would pick move(request, keep_samples).)
  Outcome moveWithCorrection(const TrajectoryRequest& request, const std::array<std::vector<double>, 2>& correction,
                             bool keep_samples = true, double tail = 0.0);
  /// r - y per moving axis over the trajectory proper of a move played with keep_samples (empty for a held axis).
  static std::array<std::vector<double>, 2> properError(const Outcome& outcome);

  /// What learn() did: one entry per pass played.
  struct Learning {
    std::string key;     ///< learning::learningKey of the move
    std::string status;  ///< LearningRun::status() at the end
    std::vector<learning::PassRecord> history;
    std::vector<MoveResult> results;     ///< the move's metrics each pass (MTE, RMSTE, contour)
    std::vector<std::size_t> clipped;    ///< samples of the correction clipped to the amplifier's range each pass
    std::vector<double> correction_rms;  ///< V, RMS over both axes of the correction played each pass
    std::array<std::vector<double>, 2> correction;  ///< the best correction (what LearnedStore saves)
    std::shared_ptr<PreparedTrajectory> move;        ///< the last pass's move (its correction included)
  };
  /// Plays `request` up to `passes` times (options.max_passes is replaced by it), learning between passes
  /// (learning::LearningRun with the filters of the session's feedforward plants and gains), starting from
  /// `initial` (null: no correction). Throws learning::LearningRefused for a refused filter, std::runtime_error when
  /// the move is refused.
  Learning learn(const TrajectoryRequest& request, learning::LearningOptions options, int passes,
                 const std::array<std::vector<double>, 2>* initial = nullptr);

  const PidParameterSet& gains() const { return gains_; }
  const std::array<xystage_driver::TransferFunction, 2>& feedforwardPlants() const { return plants_; }

  xystage_driver::SteppedLoop& loop() { return *loop_; }
  xystage_driver::SimulatedStage& stage() { return *stage_; }
  TrajectoryControlLaw& law() { return *law_; }
  const TrajectoryBuilder& builder() const { return *builder_; }
  /// Hysteresis compensation of the moves built from now on (TrajectoryBuilder::setHysteresis).
  void setHysteresis(int axis, std::optional<hysteresis::HysteresisModel> model) {
    builder_->setHysteresis(axis, std::move(model));
  }
  /// Where the inverse goes (TrajectoryBuilder::setHysteresisPath).
  void setHysteresisPath(HysteresisPath path) { builder_->setHysteresisPath(path); }
  xystage_driver::Sample latest() const;

 private:
  struct Recorder : xystage_driver::SampleObserver {
    std::vector<xystage_driver::Sample>* target = nullptr;
    void onSamples(const xystage_driver::Sample* s, std::size_t n, std::uint64_t) override {
      if (target != nullptr) target->insert(target->end(), s, s + n);
    }
  };

  Outcome play(Outcome o, bool keep_samples, double tail);

  PidParameterSet gains_;
  std::array<xystage_driver::TransferFunction, 2> plants_;
  std::unique_ptr<xystage_driver::SimulatedStage> stage_;
  std::unique_ptr<xystage_driver::FaultInjectingDevice> device_;  // stalls and overruns around the stage
  std::unique_ptr<xystage_driver::SteppedLoop> loop_;
  std::unique_ptr<TrajectoryControlLaw> law_;
  std::unique_ptr<TrajectoryBuilder> builder_;
  MoveMonitor monitor_;
  Recorder recorder_;
};

}  // namespace xystage_control
