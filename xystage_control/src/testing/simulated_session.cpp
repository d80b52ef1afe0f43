#include "xystage_control/testing/simulated_session.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace xystage_control {

SimulatedSession::SimulatedSession(const xystage_driver::SimulatorConfig& simulator, const PidParameterSet& gains,
                                   const TrajectorySettings& settings, double initial_voltage,
                                   const std::array<xystage_driver::TransferFunction, 2>* feedforward_plants)
    : gains_(gains), plants_(feedforward_plants ? *feedforward_plants : simulator.nominal) {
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
  return play(std::move(o), keep_samples, tail);
}

SimulatedSession::Outcome SimulatedSession::moveWithCorrection(const TrajectoryRequest& request,
                                                               const std::array<std::vector<double>, 2>& correction,
                                                               bool keep_samples, double tail) {
  Outcome o;
  const xystage_driver::Sample now = latest();
  o.move = builder_->build(request, now.position, &o.why_not);
  if (!o.move) return o;
  const double lo = std::max(gains_[0].gains.output_min, gains_[1].gains.output_min);
  const double hi = std::min(gains_[0].gains.output_max, gains_[1].gains.output_max);
  try {
    learning::addCorrection(*o.move, correction, lo, hi);
  } catch (const std::invalid_argument& e) {
    o.why_not = e.what();
    o.move.reset();
    return o;
  }
  return play(std::move(o), keep_samples, tail);
}

SimulatedSession::Outcome SimulatedSession::play(Outcome o, bool keep_samples, double tail) {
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

namespace xystage_control {

std::array<std::vector<double>, 2> SimulatedSession::properError(const Outcome& o) {
  std::array<std::vector<double>, 2> e;
  if (!o.move || o.move->start_index < 0) return e;
  const PreparedTrajectory& t = *o.move;
  const std::uint64_t first = static_cast<std::uint64_t>(t.start_index.load()) + t.approach_samples;
  const std::size_t n = t.properSamples();
  for (int a = 0; a < 2; ++a) {
    if (t.moving[a]) e[a].assign(n, 0.0);
  }
  for (const xystage_driver::Sample& s : o.samples) {
    if (s.index < first || s.index >= first + n) continue;
    for (int a = 0; a < 2; ++a) {
      if (t.moving[a]) e[a][s.index - first] = s.reference[a] - s.position[a];
    }
  }
  return e;
}

SimulatedSession::Learning SimulatedSession::learn(const TrajectoryRequest& request,
                                                   learning::LearningOptions options, int passes,
                                                   const std::array<std::vector<double>, 2>* initial) {
  options.max_passes = passes;
  Learning out;
  std::optional<learning::LearningRun> run;
  const double ts = loop_->samplePeriod();
  const double lo = std::max(gains_[0].gains.output_min, gains_[1].gains.output_min);
  const double hi = std::min(gains_[0].gains.output_max, gains_[1].gains.output_max);
  for (int pass = 0; pass < passes && !(run && run->finished()); ++pass) {
    std::string why;
    std::shared_ptr<PreparedTrajectory> move = builder_->build(request, latest().position, &why);
    if (!move) throw std::runtime_error("learn: move refused: " + why);
    if (!run) {
      options.rest_extension = learning::restExtension(*move);
      out.key = learning::learningKey(*move);
      run.emplace(learning::makeLearningFilters(*move, plants_, gains_, ts, options), move->properSamples(), options,
                  initial);
    }
    out.clipped.push_back(run->limitToRange(*move, lo, hi));
    const std::array<std::vector<double>, 2>& c = run->nextCorrection();
    double sum = 0.0;
    std::size_t count = 0;
    for (const auto& v : c) {
      for (double x : v) sum += x * x;
      count += v.size();
    }
    out.correction_rms.push_back(count > 0 ? std::sqrt(sum / count) : 0.0);
    learning::addCorrection(*move, c, lo, hi);
    Outcome o;
    o.move = move;
    o = play(std::move(o), true, 0.0);
    if (o.result.outcome != MoveOutcome::kSucceeded) {
      throw std::runtime_error("learn: pass " + std::to_string(pass + 1) + " did not succeed");
    }
    out.results.push_back(o.result);
    const std::size_t n = move->properSamples();
    run->addPass(properError(o), move->settling_samples, n - move->trailing_samples);
    out.move = move;
  }
  out.status = run->status();
  out.history = run->history();
  out.correction = run->bestCorrection();
  return out;
}

}  // namespace xystage_control
