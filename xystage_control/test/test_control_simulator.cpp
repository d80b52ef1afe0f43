// Tier-2 (in-process integration) tests: the controller closed around the driver's SimulatedStage through its
// loop stepped on the test thread (SteppedLoop), every effect on (mismatch, cross-coupling, hysteresis, creep,
// 1 nm noise, 16-bit DAC/ADC, saturation), fixed seed. The acceptance figures, compared with the
// paper's numbers, on the experiments of config/experiments.yaml (the table experiment_suite runs through ROS).
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "xystage_control/testing/paper_experiments.h"
#include "xystage_control/testing/simulated_session.h"

using namespace xystage_control;
using xystage_driver::SimulatorConfig;

namespace {
constexpr std::uint64_t kSeed = 1;
constexpr double kTs = 5e-5;  // s, the simulator's sample period

const ExperimentTable& table() {
  static const ExperimentTable t = ExperimentTable::load(defaultExperimentsFile());
  return t;
}
const TrajectoryRequest& request(const std::string& label) {
  return table().at(label).request;
}

TrajectoryRequest withMode(TrajectoryRequest r, ControllerMode mode) {
  r.mode = static_cast<int>(mode);
  return r;
}

SimulatorConfig allEffects() {
  SimulatorConfig sim;
  sim.seed = kSeed;
  return sim;
}

std::unique_ptr<SimulatedSession> session(const SimulatorConfig& sim = allEffects()) {
  return std::make_unique<SimulatedSession>(sim, defaultGainSet(sim.nominal, sim.sample_period), TrajectorySettings{});
}

/// A session whose loop runs `law`, made to start in FEEDBACK (as the nodelet makes it), instead of its own,
/// holding for 0.2 s. Members in this order: the session (which detaches the law) goes first.
struct FeedbackLawSession {
  explicit FeedbackLawSession(const SimulatorConfig& sim)
      : law(defaultGainSet(sim.nominal, sim.sample_period), AxisArray{3.715e-6, 3.664e-6}, ControllerMode::kFeedback),
        session(::session(sim)) {
    session->loop().detachController(&session->law());
    std::string why;
    if (!session->loop().attachController(&law, &why)) throw std::runtime_error("attach: " + why);
    session->run(0.2);
  }
  TrajectoryControlLaw law;
  std::unique_ptr<SimulatedSession> session;
};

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
  const TrajectoryRequest& r = request("table6_sine_10hz_fb");
  const MoveResult fb = run(r);
  const MoveResult ff = run(request("table6_sine_10hz_ffb"));
  // the window is the measured cycles after the settling ones, as the table says
  EXPECT_EQ(fb.sample_count,
            static_cast<std::uint64_t>(std::lround((r.cycles - r.settling_cycles) / r.frequency / kTs)));
  EXPECT_NEAR(fb.window_start, r.settling_cycles / r.frequency, 1e-9);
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
  const MoveResult fb = run(request("table6_sine_1hz_fb"));
  const MoveResult ff = run(request("table6_sine_1hz_ffb"));
  EXPECT_LT(fb.max_tracking_error[0], 0.097e-6);
  EXPECT_LT(ff.max_tracking_error[0], 0.041e-6);
  EXPECT_LT(ff.rms_tracking_error[0], fb.rms_tracking_error[0]);
  EXPECT_GT(ff.rms_tracking_error[0], 0.5e-9);  // the noise alone keeps it above ~1 nm: this is measured, not zero
}

TEST(Fig21, FiveMicrometreStepHasTimeConstantUnder15msAndSmallOvershoot) {
  auto s = session();
  const TrajectoryRequest& hold = request("fig21_step_hold");
  const TrajectoryRequest& step = request("fig21_step_5um");
  ASSERT_NEAR(step.target[0] - hold.target[0], 5e-6, 1e-12);  // the paper's 5 um
  ASSERT_TRUE(s->move(hold).accepted);
  const auto o = s->move(step);
  ASSERT_TRUE(o.accepted) << o.why_not;
  const StepFigures& f = o.result.step[0];
  EXPECT_LT(f.time_constant, 15e-3);
  EXPECT_GT(f.time_constant, 1e-3);  // the amplifier's 10 V limit bounds how fast 5 um can go
  EXPECT_LT(f.overshoot, 0.05);
  EXPECT_LT(f.settling_time, 50e-3);
  EXPECT_LT(std::abs(f.steady_state_error), 2e-9);
  // The result's window is the step's whole hold.
  EXPECT_EQ(o.result.sample_count, static_cast<std::uint64_t>(std::lround(step.duration / kTs)));
}

TEST(Fig20, ThreeNanometreStaircaseIsResolved) {
  // Given the table's 10 steps of 3 nm, Then the mean position over the last half of each level rises by
  // 3 nm +- 1 nm at every step (the sensor noise is 1 nm RMS per sample, 0.03 nm on a 1000-sample mean).
  const TrajectoryRequest& r = request("fig20_staircase_3nm");
  ASSERT_EQ(r.step_height, 3e-9);
  ASSERT_EQ(r.step_count, 10);
  auto s = session();
  const auto o = s->move(r, true);
  ASSERT_TRUE(o.accepted) << o.why_not;
  const std::size_t dwell = std::lround(r.step_dwell / kTs), first = o.move->approach_samples;
  ASSERT_GE(o.samples.size(), first + 11 * dwell);
  const auto levels = staircaseLevels(o.samples, first, dwell, 11);
  ASSERT_EQ(levels.size(), 11u);
  for (std::size_t level = 1; level <= 10; ++level)
    EXPECT_NEAR(levels[level].mean - levels[level - 1].mean, 3e-9, 1e-9) << "level " << level;
}

TEST(Fig26, TenMicrometreCirclesAtTheFeasibleSpeeds) {
  // 62.8 and 125.6 um/s (1 and 2 Hz): contour error well under 1 % of the radius, and doubling the speed does
  // not more than double it.
  const MoveResult slow = run(request("fig26_circle_62um_s"));
  const MoveResult fast = run(request("fig26_circle_126um_s"));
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
  for (const char* label : {"fig26_circle_251um_s", "fig26_circle_502um_s"}) {
    auto s = session();
    const auto o = s->move(request(label));
    EXPECT_FALSE(o.accepted);
    EXPECT_NE(o.why_not.find("x axis"), std::string::npos) << o.why_not;
    EXPECT_NE(o.why_not.find("0 .. 10 V"), std::string::npos) << o.why_not;
  }
}

TEST(Fig27, CircleErrorsStayWithinBoundsUpToEightHertz) {
  // At 4 and 8 Hz the first of the table's fallbacks that the amplifier can drive is the largest radius (7.5 and
  // 4 um), and its contour error stays below 1 % of the radius.
  struct Case {
    const char* label;
    double radius, frequency;
  };
  for (const Case c : {Case{"fig26_circle_251um_s", 7.5e-6, 4.0}, Case{"fig26_circle_502um_s", 4e-6, 8.0}}) {
    const TrajectoryRequest* accepted = nullptr;
    MoveResult result;
    for (const TrajectoryRequest& f : table().at(c.label).fallbacks) {
      auto s = session();
      const auto o = s->move(f);
      if (!o.accepted) continue;
      accepted = &f;
      result = o.result;
      break;
    }
    ASSERT_NE(accepted, nullptr) << c.label << ": no fallback accepted";
    EXPECT_EQ(accepted->amplitude, c.radius) << c.label;
    EXPECT_EQ(accepted->frequency, c.frequency) << c.label;
    EXPECT_EQ(result.outcome, MoveOutcome::kSucceeded) << c.label;
    EXPECT_LT(result.rms_contour_error, 0.01 * c.radius) << c.label;
  }
}

TEST(TableV, ClosedLoopCrossCouplingIsBelowOnePointFivePercent) {
  // X tracks the table's 30 um p-p triangle while Y holds in closed loop: Y's peak-to-peak motion is below 1.5 %
  // of X's (Table V), and below the open-loop coupling of the model (-50 dB = 0.32 %), which the Y loop rejects.
  const TrajectoryRequest& r = request("table5_cross_coupling");
  ASSERT_EQ(r.axes, kAxisMaskX);
  auto s = session();
  const auto o = s->move(r, true);
  ASSERT_TRUE(o.accepted) << o.why_not;
  const AxisArray pp = peakToPeak(o.samples, o.move->approach_samples + o.move->settling_samples);
  EXPECT_NEAR(pp[0], 2 * r.amplitude, 0.1e-6);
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
  const auto o = s->move(withMode(request("table6_sine_10hz_fb"), ControllerMode::kFeedforward));
  ASSERT_TRUE(o.accepted) << o.why_not;
  EXPECT_LT(o.result.max_tracking_error[0], 0.7e-9);
  // And it is the inversion that does it: a static inverse p / G(0) would be off by microns (|Gxx(10 Hz)| is a
  // fifth of G(0)), which the feedback-free path cannot hide.
  EXPECT_GT(o.result.max_tracking_error[0], 1e-12);
}

TEST(Determinism, SameSeedGivesTheSameResult) {
  const MoveResult a = run(request("table6_sine_10hz_ffb"));
  const MoveResult b = run(request("table6_sine_10hz_ffb"));
  EXPECT_EQ(a.max_tracking_error[0], b.max_tracking_error[0]);  // bit-identical by design (seeded simulator)
  EXPECT_EQ(a.rms_tracking_error[0], b.rms_tracking_error[0]);
}

TEST(Faults, SensorFaultDuringAMoveEndsItAsFaulted) {
  auto s = session();
  TrajectoryRequest r = request("table6_sine_10hz_ffb");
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
  FeedbackLawSession f(allEffects());
  SimulatedSession* s = f.session.get();
  std::string why;
  xystage_driver::FaultInjection fault;
  fault.kind = xystage_driver::FaultKind::kSensorNan;
  fault.axis = 1;
  fault.duration_samples = 100;
  ASSERT_TRUE(s->loop().injectFault(fault, &why)) << why;
  s->run(0.1);
  EXPECT_FALSE(f.law.running());
  std::uint32_t cleared = 0;
  ASSERT_TRUE(s->loop().resetFault(&why, &cleared)) << why;
  s->run(0.3);
  EXPECT_TRUE(f.law.running());
  const xystage_driver::Sample held = s->loop().latestSample();
  EXPECT_EQ(held.mode[0], ControllerMode::kFeedback);
  EXPECT_EQ(held.flags & xystage_driver::fault::kSafeState, 0u);
  EXPECT_NEAR(held.position[0], held.reference[0], 10e-9);
  EXPECT_NEAR(held.position[1], held.reference[1], 10e-9);
  s->loop().detachController(&f.law);
}

namespace {
// Issue 11 item 2: X gains inside dynamic_reconfigure's ranges that make the loop unstable.
PidParameterSet unstableOnX(const SimulatorConfig& sim) {
  PidParameterSet g = defaultGainSet(sim.nominal, sim.sample_period);
  PidGains x = g[0].gains;
  x.kp = 1e9;   // V/m
  x.ki = 1e12;  // V/(m s)
  g[0] = PidParameters::make(x, sim.sample_period);
  return g;
}

constexpr double kOscillationDetectionBound = 50e-3;  // s of loop time from the new gains to OSCILLATION

// Steps the session one sample at a time until the loop is in its safe state; returns the samples run (or
// `limit` when it never got there).
std::uint64_t samplesUntilSafe(SimulatedSession& s, std::uint64_t limit) {
  for (std::uint64_t n = 1; n <= limit; ++n) {
    s.loop().runSamples(1);
    if (s.loop().latestSample().flags & xystage_driver::fault::kSafeState) return n;
  }
  return limit;
}
}  // namespace

TEST(Faults, UnstableGainsDuringAMoveLatchOscillationWithinFiftyMillisecondsAndFaultTheMove) {
  // Given the 10 Hz FF+FB sine running for 0.3 s, When X's gains become kp 1e9 V/m, ki 1e12 V/(m s), Then the
  // command chatters between the rails and the safety layer latches OSCILLATION within 50 ms of loop time; the
  // move ends FAULTED, the law is stopped and the output holds.
  SimulatorConfig sim = allEffects();
  auto s = session(sim);
  std::string why;
  auto move = s->builder().build(request("table6_sine_10hz_ffb"), s->latest().position, &why);
  ASSERT_NE(move, nullptr) << why;
  MoveMonitor monitor;
  auto record = std::make_shared<MoveRecord>(move, kTs);
  monitor.arm(record);
  s->loop().addSampleObserver(&monitor);
  s->law().play(move);
  s->run(0.3);
  ASSERT_EQ(s->loop().latestSample().flags & xystage_driver::fault::kSafeState, 0u) << "healthy before";
  s->law().setGains(unstableOnX(sim));
  const std::uint64_t n = samplesUntilSafe(*s, 20000);
  const double detection = n * kTs;
  std::printf("[ measured ] unstable gains during the 10 Hz sine: OSCILLATION after %llu samples = %.2f ms\n",
              static_cast<unsigned long long>(n), detection * 1e3);
  EXPECT_LT(detection, kOscillationDetectionBound);
  const xystage_driver::Sample tripped = s->loop().latestSample();
  EXPECT_EQ(xystage_driver::describeFaultFlags(tripped.flags &
                                               (xystage_driver::fault::kFaultMask | xystage_driver::fault::kSafeState)),
            "OSCILLATION|SAFE_STATE");
  s->run(0.1);
  s->loop().removeSampleObserver(&monitor);
  EXPECT_EQ(record->result().outcome, MoveOutcome::kFaulted);
  EXPECT_FALSE(s->law().running());
  EXPECT_EQ(s->loop().latestSample().command[0], tripped.command[0]) << "the output holds where it tripped";
}

TEST(Faults, UnstableGainsAtHoldLatchOscillationAndAResetWithTheGainsStillUnstableTripsAgain) {
  // At hold (no move), the same gains trip within the same bound. A reset is accepted (the chatter stopped with
  // the held output), the law restarts, and with the gains unchanged it trips again; with the nominal gains back,
  // a reset holds the stage without tripping.
  SimulatorConfig sim = allEffects();
  FeedbackLawSession f(sim);
  TrajectoryControlLaw& law = f.law;
  SimulatedSession* s = f.session.get();
  std::string why;
  law.setGains(unstableOnX(sim));
  const std::uint64_t first = samplesUntilSafe(*s, 20000);
  std::printf("[ measured ] unstable gains at hold: OSCILLATION after %llu samples = %.2f ms\n",
              static_cast<unsigned long long>(first), first * kTs * 1e3);
  EXPECT_LT(first * kTs, kOscillationDetectionBound);
  EXPECT_NE(s->loop().latestSample().flags & xystage_driver::fault::kOscillation, 0u);
  std::uint32_t cleared = 0;
  ASSERT_TRUE(s->loop().resetFault(&why, &cleared)) << why;
  EXPECT_EQ(cleared & xystage_driver::fault::kOscillation, xystage_driver::fault::kOscillation);
  const std::uint64_t again = samplesUntilSafe(*s, 20000);
  EXPECT_LT(again * kTs, kOscillationDetectionBound) << "still unstable: trips again";
  law.setGains(defaultGainSet(sim.nominal, sim.sample_period));
  ASSERT_TRUE(s->loop().resetFault(&why, &cleared)) << why;
  s->run(0.5);
  EXPECT_EQ(s->loop().latestSample().flags & xystage_driver::fault::kSafeState, 0u);
  EXPECT_TRUE(law.running());
  s->loop().detachController(&law);
}

TEST(Faults, EveryExperimentOfTheTableStaysFarBelowTheOscillationThreshold) {
  // Every experiment of config/experiments.yaml (and every fallback the amplifier can drive), played from the
  // session's hold with all effects on, succeeds without OSCILLATION, and makes at most 3 large (5 V) reversals
  // within any 50 ms window on one axis: the detector needs 10.
  constexpr std::uint32_t kLegitimateReversalsBound = 3;
  std::uint32_t worst = 0;
  std::string worst_label;
  for (const Experiment& e : table().experiments()) {
    std::vector<TrajectoryRequest> requests{e.request};
    requests.insert(requests.end(), e.fallbacks.begin(), e.fallbacks.end());
    for (const TrajectoryRequest& r : requests) {
      auto s = session();
      const auto o = s->move(r);
      if (!o.accepted) continue;  // refused before anything moved (the 10 um circles at 4 and 8 Hz)
      EXPECT_EQ(o.result.outcome, MoveOutcome::kSucceeded) << e.label;
      EXPECT_EQ(s->loop().latestSample().flags & xystage_driver::fault::kOscillation, 0u) << e.label;
      const std::uint32_t peak = s->loop().safetyCounters().reversals_peak;
      EXPECT_LE(peak, kLegitimateReversalsBound) << e.label;
      if (peak >= worst) {
        worst = peak;
        worst_label = e.label;
      }
    }
  }
  std::printf("[ measured ] most large reversals in one 50 ms window over the table: %u (%s)\n", worst,
              worst_label.c_str());
}
