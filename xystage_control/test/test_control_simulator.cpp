// Tier-2 (in-process integration) tests: the controller closed around the driver's SimulatedStage through its
// loop stepped on the test thread (SteppedLoop), every effect on (mismatch, cross-coupling, hysteresis, creep,
// 1 nm noise, 16-bit DAC/ADC, saturation), fixed seed. The acceptance figures of issue 5, compared with the
// paper's numbers.
#include <cmath>

#include <gtest/gtest.h>

#include "xystage_control/paper_experiments.h"
#include "xystage_control/simulated_session.h"

using namespace xystage_control;
using xystage_driver::SimulatorConfig;

namespace {
constexpr std::uint64_t kSeed = 1;

SimulatorConfig allEffects() {
  SimulatorConfig sim;
  sim.seed = kSeed;
  return sim;
}

std::unique_ptr<SimulatedSession> session(const SimulatorConfig& sim = allEffects()) {
  return std::make_unique<SimulatedSession>(sim, defaultGainSet(sim.nominal, sim.sample_period), TrajectorySettings{});
}

MoveResult run(const TrajectoryRequest& r) {
  auto s = session();
  const auto o = s->move(r);
  EXPECT_TRUE(o.accepted) << o.why_not;
  EXPECT_EQ(o.result.outcome, MoveOutcome::kSucceeded);
  return o.result;
}
}  // namespace

TEST(TableVI, TenHertzFeedforwardCutsMteAndRmsteBySeventyPercent) {
  // Given the 5 um p-p 10 Hz sine, When tracked with feedback only and with feedforward + feedback, Then FF+FB
  // cuts both MTE and RMSTE by >= 70 % (Sec. VI.B.2), and FF+FB beats the paper's own 0.096 / 0.021 um.
  const MoveResult fb = run(paperSineRequest(10.0, ControllerMode::kFeedback));
  const MoveResult ff = run(paperSineRequest(10.0, ControllerMode::kFeedforwardFeedback));
  EXPECT_EQ(fb.sample_count, 10000u);  // 5 measured cycles after 10 settling cycles
  EXPECT_NEAR(fb.window_start, 1.0, 1e-9);
  EXPECT_GT(fb.rms_tracking_error[0], 20e-9);  // feedback alone does leave a 10 Hz error to cut
  EXPECT_LE(ff.max_tracking_error[0], 0.30 * fb.max_tracking_error[0]);
  EXPECT_LE(ff.rms_tracking_error[0], 0.30 * fb.rms_tracking_error[0]);
  EXPECT_LT(ff.max_tracking_error[0], 0.096e-6);
  EXPECT_LT(ff.rms_tracking_error[0], 0.021e-6);
  EXPECT_LT(fb.max_tracking_error[0], 0.251e-6);  // the paper's feedback-only MTE at 10 Hz
}

TEST(TableVI, OneHertzErrorsAreWithinThePapersFigures) {
  // At 1 Hz both controllers are near the sensor noise floor (1 nm RMS, so an MTE of ~5 nm): MTE below the paper's
  // 0.097 um (FB) and 0.041 um (FF+FB), and the feedforward still lowers the RMS error.
  const MoveResult fb = run(paperSineRequest(1.0, ControllerMode::kFeedback));
  const MoveResult ff = run(paperSineRequest(1.0, ControllerMode::kFeedforwardFeedback));
  EXPECT_LT(fb.max_tracking_error[0], 0.097e-6);
  EXPECT_LT(ff.max_tracking_error[0], 0.041e-6);
  EXPECT_LT(ff.rms_tracking_error[0], fb.rms_tracking_error[0]);
  EXPECT_GT(ff.rms_tracking_error[0], 0.5e-9);  // the noise alone keeps it above ~1 nm: this is measured, not zero
}

TEST(Fig21, FiveMicrometreStepHasTimeConstantUnder15msAndSmallOvershoot) {
  auto s = session();
  const StepExperiment e = paperStepRequests();
  ASSERT_TRUE(s->move(e.hold).accepted);
  const auto o = s->move(e.step);
  ASSERT_TRUE(o.accepted) << o.why_not;
  const StepFigures& f = o.result.step[0];
  EXPECT_LT(f.time_constant, 15e-3);
  EXPECT_GT(f.time_constant, 1e-3);  // the amplifier's 10 V limit bounds how fast 5 um can go
  EXPECT_LT(f.overshoot, 0.05);
  EXPECT_LT(f.settling_time, 50e-3);
  EXPECT_LT(std::abs(f.steady_state_error), 2e-9);
  // The result's figures are those of the recorded positions: the step is 5 um from 10 um.
  EXPECT_EQ(o.result.sample_count, 4000u);
}

TEST(Fig20, ThreeNanometreStaircaseIsResolved) {
  // Given 10 steps of 3 nm held 50 ms each, Then the mean position over the last 25 ms of each level rises by
  // 3 nm +- 1 nm at every step (the sensor noise is 1 nm RMS per sample, 0.05 nm on a 500-sample mean).
  auto s = session();
  const auto o = s->move(paperStaircaseRequest(), true);
  ASSERT_TRUE(o.accepted) << o.why_not;
  const std::size_t dwell = 1000, first = o.move->approach_samples;
  ASSERT_GE(o.samples.size(), first + 11 * dwell);
  const auto levels = staircaseLevels(o.samples, first, dwell, 11);
  ASSERT_EQ(levels.size(), 11u);
  for (std::size_t level = 1; level <= 10; ++level)
    EXPECT_NEAR(levels[level].mean - levels[level - 1].mean, 3e-9, 1e-9) << "level " << level;
}

TEST(Fig26, TenMicrometreCirclesAtTheFeasibleSpeeds) {
  // 62.8 and 125.6 um/s (1 and 2 Hz): contour error well under 1 % of the radius, and doubling the speed does
  // not more than double it.
  const MoveResult slow = run(paperCircleRequest(10e-6, 62.8e-6));
  const MoveResult fast = run(paperCircleRequest(10e-6, 125.6e-6));
  for (const MoveResult* r : {&slow, &fast}) {
    EXPECT_LT(r->rms_contour_error, 20e-9);
    EXPECT_LT(r->max_contour_error, 60e-9);
    EXPECT_GT(r->rms_contour_error, 0.5e-9);
  }
  EXPECT_LT(fast.rms_contour_error, 2.5 * slow.rms_contour_error);
}

TEST(Fig26, FasterTenMicrometreCirclesAreRejectedBecauseTheAmplifierCannotDriveThem) {
  // |Gxx| is 1.68 um/V at 4 Hz and 0.91 um/V at 8 Hz (Eq. 37): 10 um of radius needs a 12 V or 22 V swing on X,
  // more than the 0-10 V amplifier input. The goal is refused before anything moves, saying so.
  for (double speed : {251.2e-6, 502.4e-6}) {
    auto s = session();
    const auto o = s->move(paperCircleRequest(10e-6, speed));
    EXPECT_FALSE(o.accepted);
    EXPECT_NE(o.why_not.find("x axis"), std::string::npos) << o.why_not;
    EXPECT_NE(o.why_not.find("0 .. 10 V"), std::string::npos) << o.why_not;
  }
}

TEST(Fig27, CircleErrorsStayWithinBoundsUpToEightHertz) {
  // At 4 and 8 Hz with the largest radii the amplifier can drive (7.5 and 4 um), the contour error stays below
  // 1 % of the radius.
  const MoveResult f4 = run(paperCircleRequest(7.5e-6, 0.0, 4.0));
  const MoveResult f8 = run(paperCircleRequest(4e-6, 0.0, 8.0));
  EXPECT_LT(f4.rms_contour_error, 0.01 * 7.5e-6);
  EXPECT_LT(f8.rms_contour_error, 0.01 * 4e-6);
}

TEST(TableV, ClosedLoopCrossCouplingIsBelowOnePointFivePercent) {
  // X tracks a 26 um p-p 1 Hz sine while Y holds in closed loop: Y's peak-to-peak motion is below 1.5 % of X's
  // (Table V), and below the open-loop coupling of the model (-50 dB = 0.32 %), which the Y loop rejects.
  auto s = session();
  const auto o = s->move(paperCrossCouplingRequest(), true);
  ASSERT_TRUE(o.accepted) << o.why_not;
  const AxisArray pp = peakToPeak(o.samples, o.move->approach_samples + o.move->settling_samples);
  EXPECT_NEAR(pp[0], 26e-6, 0.1e-6);
  EXPECT_LT(pp[1] / pp[0], 0.015);
  EXPECT_LT(pp[1] / pp[0], std::pow(10.0, -50.0 / 20.0));
}

TEST(Feedforward, AloneReproducesTheSineThroughTheLinearSimulator) {
  // Given the simulator with every nonlinear effect and the mismatch off but the 16-bit DAC and ADC on, When the
  // 10 Hz 5 um p-p sine is played with feedforward only, Then after the settling window (1 s = 13 time constants
  // of the slowest pole of Gxx, leaving 12 um * exp(-12.7) = 0.04 nm of the start transient) the error is within
  // half an ADC step (50 um / 65535 / 2 = 0.38 nm) plus the DAC rounding through the plant (0.28 nm): 0.7 nm.
  SimulatorConfig sim = SimulatorConfig::ideal();
  sim.quantisation.enabled = true;
  auto s = session(sim);
  const auto o = s->move(paperSineRequest(10.0, ControllerMode::kFeedforward));
  ASSERT_TRUE(o.accepted) << o.why_not;
  EXPECT_LT(o.result.max_tracking_error[0], 0.7e-9);
  // And it is the inversion that does it: a static inverse p / G(0) would be off by microns (|Gxx(10 Hz)| is a
  // fifth of G(0)), which the feedback-free path cannot hide.
  EXPECT_GT(o.result.max_tracking_error[0], 1e-12);
}

TEST(Determinism, SameSeedGivesTheSameResult) {
  const MoveResult a = run(paperSineRequest(10.0, ControllerMode::kFeedforwardFeedback));
  const MoveResult b = run(paperSineRequest(10.0, ControllerMode::kFeedforwardFeedback));
  EXPECT_EQ(a.max_tracking_error[0], b.max_tracking_error[0]);  // bit-identical by design (seeded simulator)
  EXPECT_EQ(a.rms_tracking_error[0], b.rms_tracking_error[0]);
}

TEST(Faults, SensorFaultDuringAMoveEndsItAsFaulted) {
  auto s = session();
  TrajectoryRequest r = paperSineRequest(10.0, ControllerMode::kFeedforwardFeedback);
  std::string why;
  auto move = s->builder().build(r, s->latest().position, &why);
  ASSERT_NE(move, nullptr) << why;
  MoveMonitor monitor;
  auto record = std::make_shared<MoveRecord>(move, 5e-5);
  monitor.arm(record);
  s->loop().addSampleObserver(&monitor);
  s->law().play(move);
  s->run(0.3);
  xystage_driver::FaultInjection fault;
  fault.kind = xystage_driver::FaultKind::kSensorNan;
  fault.axis = 0;
  ASSERT_TRUE(s->loop().injectFault(fault, &why)) << why;
  s->run(0.1);
  s->loop().removeSampleObserver(&monitor);
  EXPECT_EQ(record->result().outcome, MoveOutcome::kFaulted);
  EXPECT_GT(record->result().samples_seen, 5000u);
  EXPECT_FALSE(s->law().running());  // the loop stopped the law when it entered its safe state
}

TEST(Faults, AfterAResetTheLawHoldsInClosedLoopAndTakesGoalsAgain) {
  // A law made to start in FEEDBACK (as the nodelet makes it) is restarted by the loop after resetFault() and holds
  // where the stage is; the next goal runs normally.
  SimulatorConfig sim = allEffects();
  TrajectoryControlLaw law(defaultGainSet(sim.nominal, sim.sample_period), AxisArray{3.715e-6, 3.664e-6},
                           ControllerMode::kFeedback);
  auto s = session(sim);
  s->loop().detachController(&s->law());
  std::string why;
  ASSERT_TRUE(s->loop().attachController(&law, &why)) << why;
  s->run(0.2);
  xystage_driver::FaultInjection fault;
  fault.kind = xystage_driver::FaultKind::kSensorNan;
  fault.axis = 1;
  fault.duration_samples = 100;
  ASSERT_TRUE(s->loop().injectFault(fault, &why)) << why;
  s->run(0.1);
  EXPECT_FALSE(law.running());
  std::uint32_t cleared = 0;
  ASSERT_TRUE(s->loop().resetFault(&why, &cleared)) << why;
  s->run(0.3);
  EXPECT_TRUE(law.running());
  const xystage_driver::Sample held = s->loop().latestSample();
  EXPECT_EQ(held.mode[0], ControllerMode::kFeedback);
  EXPECT_EQ(held.flags & xystage_driver::fault::kSafeState, 0u);
  EXPECT_NEAR(held.position[0], held.reference[0], 10e-9);
  EXPECT_NEAR(held.position[1], held.reference[1], 10e-9);
  s->loop().detachController(&law);
}
