#include "xystage_control/simulated_session.h"

#include <stdexcept>
#include <string>

namespace xystage_control {

SimulatedSession::SimulatedSession(const xystage_driver::SimulatorConfig& simulator, const PidParameterSet& gains,
                                   const TrajectorySettings& settings, double initial_voltage,
                                   const std::array<xystage_driver::TransferFunction, 2>* feedforward_plants) {
  xystage_driver::SimulatorConfig sim = simulator;
  sim.initial_voltage = {initial_voltage, initial_voltage};
  stage_ = std::make_unique<xystage_driver::SimulatedStage>(sim);
  std::string why;
  if (!stage_->open(&why)) throw std::runtime_error("simulated stage: " + why);
  xystage_driver::LoopConfig lc;
  lc.sample_period = sim.sample_period;
  lc.initial_voltage = {initial_voltage, initial_voltage};
  device_ = std::make_unique<xystage_driver::FaultInjectingDevice>(*stage_, sim.sample_period);
  loop_ = std::make_unique<xystage_driver::SteppedLoop>(*device_, lc);
  if (!loop_->start(&why)) throw std::runtime_error("sample loop: " + why);
  const std::array<xystage_driver::TransferFunction, 2>& ff = feedforward_plants ? *feedforward_plants : sim.nominal;
  builder_ = std::make_unique<TrajectoryBuilder>(
      settings, std::array<InverseModel, 2>{InverseModel(ff[0], sim.sample_period),
                                            InverseModel(ff[1], sim.sample_period)});
  law_ = std::make_unique<TrajectoryControlLaw>(
      gains, AxisArray{builder_->inverse(0).dcGain(), builder_->inverse(1).dcGain()});
  loop_->addSampleObserver(&monitor_);
  loop_->addSampleObserver(&recorder_);
  if (!loop_->attachController(law_.get(), &why)) throw std::runtime_error("attach: " + why);
  law_->hold(ControllerMode::kFeedback);
  run(0.5);  // let the closed loop settle where the stage rests
}

SimulatedSession::~SimulatedSession() {
  loop_->detachController(law_.get());
  loop_->removeSampleObserver(&recorder_);
  loop_->removeSampleObserver(&monitor_);
  loop_->stop();
}

void SimulatedSession::run(double seconds) {
  loop_->runSamples(static_cast<std::uint64_t>(std::llround(seconds / loop_->samplePeriod())));
}

xystage_driver::Sample SimulatedSession::latest() const {
  xystage_driver::Sample s;
  monitor_.latest(&s);
  return s;
}

SimulatedSession::Outcome SimulatedSession::move(const TrajectoryRequest& request, bool keep_samples, double tail) {
  Outcome o;
  const xystage_driver::Sample now = latest();
  o.move = builder_->build(request, now.position, &o.why_not);
  if (!o.move) return o;
  o.accepted = true;
  auto record = std::make_shared<MoveRecord>(o.move, loop_->samplePeriod());
  monitor_.arm(record);
  recorder_.target = keep_samples ? &o.samples : nullptr;
  if (keep_samples) o.samples.reserve(o.move->totalSamples() + 16);
  law_->play(o.move);
  // Blocks of at most a second, until the record is complete (or the loop faulted).
  std::uint64_t remaining = o.move->totalSamples() + 2;
  while (!record->done() && remaining > 0) {
    const std::uint64_t n = std::min<std::uint64_t>(remaining, 20000);
    loop_->runSamples(n);
    remaining -= n;
  }
  if (tail > 0.0) run(tail);
  recorder_.target = nullptr;
  monitor_.disarm();
  o.result = record->result();
  return o;
}

}  // namespace xystage_control
