// Iterative learning control: the filter's refusal, one update on an exact linear plant, the
// rollback and stop rules on synthetic errors, boundedness over 100 passes and a correction handed over between
// seeds on the simulator (every effect on), learningKey, LearnedStore and addCorrection.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "xystage_control/learning/learning.h"
#include "xystage_control/testing/simulated_session.h"
#include "xystage_params/config_error.h"

using namespace xystage_control;
using namespace xystage_control::learning;
using xystage_driver::SimulatorConfig;
using xystage_driver::TransferFunction;

namespace {

constexpr double kTs = 5e-5;

// A short FF+FB sine on X: 10 Hz, 2.5 um amplitude (the Table VI sine), 4 periods of which 2 settle (0.4 s a pass).
TrajectoryRequest shortSine(double amplitude = 2.5e-6) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kSine);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  r.offset = {20.5e-6, 20.5e-6};
  r.amplitude = amplitude;
  r.frequency = 10.0;
  r.cycles = 4;
  r.settling_cycles = 2;
  return r;
}

double windowRms(const std::vector<double>& e, std::size_t first, std::size_t last) {
  double s = 0.0;
  for (std::size_t k = first; k < last; ++k) s += e[k] * e[k];
  return std::sqrt(s / double(last - first));
}

std::array<TransferFunction, 2> nominal() {
  return SimulatorConfig().nominal;
}

std::shared_ptr<PreparedTrajectory> build(const TrajectoryRequest& r, const AxisArray& from = {20.5e-6, 20.5e-6}) {
  const TrajectorySettings settings;
  const auto plants = nominal();
  TrajectoryBuilder b(settings, {InverseModel(plants[0], kTs), InverseModel(plants[1], kTs)});
  std::string why;
  auto move = b.build(r, from, &why);
  EXPECT_TRUE(move) << why;
  return move;
}

std::string tempDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("test_learning_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(d);
  return d.string();
}

}  // namespace

TEST(LearningOptions, ValidateNamesTheField) {
  LearningOptions o;
  o.learning_gain = 1.5;
  try {
    o.validate();
    FAIL() << "learning_gain 1.5 accepted";
  } catch (const xystage_params::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("learning/learning_gain"), std::string::npos) << e.what();
  }
  o = LearningOptions{};
  o.patience = 0;
  EXPECT_THROW(o.validate(), xystage_params::ConfigError);
}

TEST(AxisLearningFilter, RefusesAFilterThatCouldAmplifyAndNamesAxisAndFrequency) {
  LearningOptions o;
  o.learning_gain = 1.0;
  o.model_uncertainty = 1.0;  // |Q| (|1 - 1| + 1 * 1) = 1 over Q's pass band
  const auto move = build([] {
    TrajectoryRequest r = shortSine();
    r.axes = kAxisMaskY;
    return r;
  }());
  const PidParameterSet gains = defaultGainSet(nominal(), kTs);
  try {
    makeLearningFilters(*move, nominal(), gains, kTs, o);
    FAIL() << "alpha 1 with uncertainty 1 accepted";
  } catch (const LearningRefused& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("axis Y"), std::string::npos) << what;
    EXPECT_NE(what.find("Hz"), std::string::npos) << what;
    EXPECT_NE(what.find("from 0.1 Hz"), std::string::npos) << what;
  }
  // The default options keep the bound at |1 - 0.5| + 0.5 * 0.3 = 0.65 everywhere.
  const AxisLearningFilter f(nominal()[0], &gains[0], kTs, LearningOptions{});
  EXPECT_NEAR(f.convergenceBound(), 0.65, 1e-12);
  EXPECT_DOUBLE_EQ(f.q(500.0), 1.0);
  EXPECT_DOUBLE_EQ(f.q(1300.0), 0.0);
}

TEST(AxisLearningFilter, RefusesToLearnThroughFeedbackOnly) {
  TrajectoryRequest r = shortSine();
  r.mode = static_cast<int>(ControllerMode::kFeedback);
  EXPECT_THROW(makeLearningFilters(*build(r), nominal(), defaultGainSet(nominal(), kTs), kTs, LearningOptions{}),
               std::invalid_argument);
}

// Exact linear plant (every effect off), the feedforward computed from a plant 25 % too strong: the FF+FB error is
// repeatable and linear, and one update with the filter of the true plant leaves (1 - alpha) of it.
TEST(LearningOnSimulator, OneUpdateOnAnExactLinearPlantLeavesOneMinusAlphaOfTheError) {
  constexpr double kAlpha = 0.5;
  constexpr double kRatioTolerance = 0.01;  // edges of the finite window, DC left to the integrator (measured 0.5006)
  const SimulatorConfig sim = SimulatorConfig::ideal();
  std::array<TransferFunction, 2> wrong = sim.nominal;
  for (auto& p : wrong) {
    std::vector<double> num = p.numerator();
    for (double& c : num) c *= 1.25;
    p = TransferFunction(num, p.denominator());
  }
  const PidParameterSet gains = defaultGainSet(sim.nominal, kTs);
  SimulatedSession session(sim, gains, TrajectorySettings{}, 5.0, &wrong);
  const TrajectoryRequest r = shortSine();
  const auto first = session.moveWithCorrection(r, {});
  ASSERT_TRUE(first.accepted) << first.why_not;
  const std::size_t n = first.move->properSamples(), w0 = first.move->settling_samples;
  const auto e1 = SimulatedSession::properError(first);
  LearningOptions o;
  o.learning_gain = kAlpha;
  LearningRun run(makeLearningFilters(*first.move, {session.stage().truePlant(0), session.stage().truePlant(1)},
                                      gains, kTs, o),
                  n, o);
  run.addPass(e1, w0, n);
  const auto second = session.moveWithCorrection(r, run.nextCorrection());
  ASSERT_TRUE(second.accepted) << second.why_not;
  const auto e2 = SimulatedSession::properError(second);
  const double before = windowRms(e1[0], w0, n), after = windowRms(e2[0], w0, n);
  EXPECT_GT(before, 5e-9);  // there is something to learn (no noise: all of it repeatable)
  EXPECT_NEAR(after / before, 1.0 - kAlpha, kRatioTolerance) << "before " << before << " after " << after;
}

// Synthetic errors on an open-loop filter: the rules, not the plant.
class LearningRules : public ::testing::Test {
 protected:
  static constexpr std::size_t kN = 2000;
  std::array<std::vector<double>, 2> error(double amplitude) const {
    std::array<std::vector<double>, 2> e;
    e[0].resize(kN);
    for (std::size_t k = 0; k < kN; ++k) e[0][k] = amplitude * std::sin(2 * M_PI * 5.0 * k / double(kN));
    return e;
  }
  LearningRun makeRun(const LearningOptions& o) const {
    std::array<std::optional<AxisLearningFilter>, 2> f;
    f[0].emplace(nominal()[0], nullptr, kTs, o);
    return LearningRun(std::move(f), kN, o);
  }
};

TEST_F(LearningRules, APassWhoseErrorGrewIsRolledBackWithHalfTheGain) {
  LearningOptions o;
  LearningRun run = makeRun(o);
  run.addPass(error(10e-9), 0, kN);
  const std::vector<double> after_first = run.nextCorrection()[0];
  run.addPass(error(5e-9), 0, kN);  // better: the best so far
  run.addPass(error(8e-9), 0, kN);  // 60 % worse than the best: rolled back
  ASSERT_EQ(run.history().size(), 3u);
  EXPECT_TRUE(run.history()[2].rolled_back);
  EXPECT_FALSE(run.history()[1].rolled_back);
  EXPECT_DOUBLE_EQ(run.learningGain(), 0.25);
  EXPECT_NE(run.status().find("rolled back pass 3"), std::string::npos) << run.status();
  // The next correction starts again from the best pass's (pass 2 played after_first) with alpha / 2.
  AxisLearningFilter f(nominal()[0], nullptr, kTs, o);
  const std::vector<double> expected = f.update(after_first, error(5e-9)[0], 0.25);
  for (std::size_t k = 0; k < kN; k += 97) EXPECT_NEAR(run.nextCorrection()[0][k], expected[k], 1e-12);
  EXPECT_EQ(run.bestCorrection()[0], after_first);
}

TEST_F(LearningRules, StopsWhenTheErrorStopsFalling) {
  LearningOptions o;  // stop_improvement 2 %, patience 2
  LearningRun run = makeRun(o);
  run.addPass(error(10e-9), 0, kN);
  run.addPass(error(5e-9), 0, kN);
  EXPECT_FALSE(run.finished());
  run.addPass(error(4.95e-9), 0, kN);  // 1 %
  EXPECT_FALSE(run.finished());
  run.addPass(error(4.93e-9), 0, kN);  // 1.4 % below the best: the second pass in a row
  EXPECT_TRUE(run.finished());
  EXPECT_NE(run.status().find("converged"), std::string::npos) << run.status();
  EXPECT_EQ(run.nextCorrection(), run.bestCorrection());
  EXPECT_THROW(run.addPass(error(1e-9), 0, kN), std::logic_error);
}

TEST_F(LearningRules, StopsAtMaxPasses) {
  LearningOptions o;
  o.max_passes = 2;
  LearningRun run = makeRun(o);
  run.addPass(error(10e-9), 0, kN);
  run.addPass(error(5e-9), 0, kN);
  EXPECT_TRUE(run.finished());
  EXPECT_NE(run.status().find("max_passes"), std::string::npos);
}

// 100 passes with noise (every effect on): the correction settles, it does not creep away.
TEST(LearningOnSimulator, CorrectionStaysBoundedOver100Passes) {
  SimulatorConfig sim;
  sim.seed = 11;
  SimulatedSession session(sim, defaultGainSet(sim.nominal, kTs), TrajectorySettings{});
  TrajectoryRequest r = shortSine();
  r.cycles = 3;  // 0.3 s a pass
  LearningOptions o;
  o.patience = 1000;  // no stop rule: all 100 passes
  const SimulatedSession::Learning l = session.learn(r, o, 100);
  ASSERT_EQ(l.history.size(), 100u);
  double early = 0.0, late = 0.0, late_error = 0.0;
  for (int i = 20; i < 30; ++i) early = std::max(early, l.correction_rms[i]);
  for (int i = 90; i < 100; ++i) {
    late = std::max(late, l.correction_rms[i]);
    late_error = std::max(late_error, l.history[i].rms_error[0]);
  }
  constexpr double kGrowth = 1.2;  // the correction's RMS may wander with the noise, not grow
  EXPECT_LT(late, kGrowth * early) << "correction RMS passes 21-30 " << early << " V, 91-100 " << late << " V";
  EXPECT_LT(late_error, 0.5 * l.history[0].rms_error[0]);
  EXPECT_LT(late_error, 3e-9);
}

// A correction learned on seed 1, saved and loaded, still converges on seed 2 (other mismatch, other noise).
TEST(LearningOnSimulator, CorrectionLoadedOnAnotherSeedStillConverges) {
  const TrajectoryRequest r = shortSine();
  SimulatorConfig s1;
  s1.seed = 1;
  SimulatedSession teach(s1, defaultGainSet(s1.nominal, kTs), TrajectorySettings{});
  const SimulatedSession::Learning taught = teach.learn(r, LearningOptions{}, 10);
  const LearnedStore store(tempDir("handover"));
  LearnedCorrection saved;
  saved.key = taught.key;
  saved.sample_period = kTs;
  saved.correction = taught.correction;
  saved.history = taught.history;
  std::string why;
  ASSERT_TRUE(store.save(saved, &why)) << why;

  SimulatorConfig s2;
  s2.seed = 2;
  SimulatedSession session(s2, defaultGainSet(s2.nominal, kTs), TrajectorySettings{});
  const auto plain = session.move(r);
  const auto loaded = store.load(taught.key, kTs, taught.move->properSamples(), &why);
  ASSERT_TRUE(loaded) << why;
  const SimulatedSession::Learning l = session.learn(r, LearningOptions{}, 10, &loaded->correction);
  // The loaded correction already helps on the other stage, and learning from it converges near the noise floor.
  EXPECT_LT(l.history[0].rms_error[0], 0.6 * plain.result.rms_tracking_error[0]);
  double best = HUGE_VAL;
  for (const PassRecord& p : l.history) best = std::min(best, p.rms_error[0]);
  EXPECT_LT(best, 2.5e-9);
  std::filesystem::remove_all(store.directory());
}

TEST(LearningOnSimulator, TheLearnedCorrectionLeavesNoDipAtTheEndOfACircle) {
  // Given a 2 Hz, 10 um circle FF+FB (every effect on, seed 1), which ends with Y at full speed, When it is learned,
  // Then a pass with the learned correction has no repeatable error at the end of Y: the last kTail samples stay
  // within kTailLimit (the sensor noise is 1 nm RMS), and Y's MTE is within 30 % of X's (the circle's acceptance bar).
  // Before the correction was bridged across the DFT's padding, its jump to 0 after the move was rounded by Q into
  // the last samples and learned there: Y's last 6 samples read -5..-7 nm and Y's MTE was 1.3-1.8 x X's.
  constexpr std::size_t kTail = 20;
  constexpr double kTailLimit = 4e-9, kYOverX = 1.3;
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kCircle);
  r.axes = kAxisMaskX | kAxisMaskY;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  r.offset = {20.5e-6, 20.5e-6};
  r.amplitude = 10e-6;
  r.frequency = 2.0;
  r.cycles = 4;
  r.settling_cycles = 1;
  SimulatorConfig sim;
  sim.seed = 1;
  SimulatedSession session(sim, defaultGainSet(sim.nominal, kTs), TrajectorySettings{});
  const SimulatedSession::Learning l = session.learn(r, LearningOptions{}, 10);
  const SimulatedSession::Outcome o = session.moveWithCorrection(r, l.correction);
  const auto e = SimulatedSession::properError(o);
  const std::size_t n = o.move->properSamples();
  double tail = 0.0;
  for (std::size_t k = n - kTail; k < n; ++k) tail = std::max(tail, std::abs(e[1][k]));
  EXPECT_LT(tail, kTailLimit);
  EXPECT_LT(o.result.max_tracking_error[1], kYOverX * o.result.max_tracking_error[0])
      << "Y MTE " << o.result.max_tracking_error[1] << " m, X " << o.result.max_tracking_error[0] << " m";
  std::printf("learned circle: Y's last %zu samples within %.2f nm; MTE X %.2f Y %.2f nm\n", kTail, tail * 1e9,
              o.result.max_tracking_error[0] * 1e9, o.result.max_tracking_error[1] * 1e9);
}

TEST(LearningKey, SameRequestSameKeyChangedAmplitudeAnotherKey) {
  const std::string a = learningKey(*build(shortSine()));
  const std::string b = learningKey(*build(shortSine(), {19e-6, 21e-6}));  // another start: another approach only
  const std::string c = learningKey(*build(shortSine(2.4e-6)));
  EXPECT_EQ(a.size(), 16u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(LearnedStore, RoundTripIsBitExactAndALoadThatDoesNotMatchSaysWhy) {
  const LearnedStore store(tempDir("store"));
  LearnedCorrection l;
  l.key = "0123456789abcdef";
  l.sample_period = kTs;
  l.correction[0] = {1.0 / 3.0, -2.5e-300, 0.1, std::nextafter(1.0, 2.0)};
  l.description = "sine: test";
  PassRecord p;
  p.pass = 1;
  p.rms_error = {1.0 / 7.0 * 1e-9, 0.0};
  p.max_error = {3.3e-9, 0.0};
  p.learning_gain = 0.5;
  l.history = {p};
  std::string why;
  ASSERT_TRUE(store.save(l, &why)) << why;
  const auto back = store.load(l.key, kTs, 4, &why);
  ASSERT_TRUE(back) << why;
  ASSERT_EQ(back->correction[0].size(), 4u);
  EXPECT_EQ(std::memcmp(back->correction[0].data(), l.correction[0].data(), 4 * sizeof(double)), 0);
  EXPECT_TRUE(back->correction[1].empty());
  EXPECT_EQ(back->history[0].rms_error[0], p.rms_error[0]);
  EXPECT_EQ(back->sample_period, kTs);
  EXPECT_EQ(back->description, l.description);

  EXPECT_FALSE(store.load("fedcba9876543210", kTs, 4, &why));
  EXPECT_NE(why.find("no learned correction"), std::string::npos) << why;
  EXPECT_FALSE(store.load(l.key, 1e-4, 4, &why));
  EXPECT_NE(why.find("sample_period"), std::string::npos) << why;
  EXPECT_FALSE(store.load(l.key, kTs, 5, &why));
  EXPECT_NE(why.find("samples of axis X is 4"), std::string::npos) << why;
  // A file whose content is another key's (copied by hand) is refused.
  const std::filesystem::path d(store.directory());
  std::filesystem::copy_file(d / (l.key + ".yaml"), d / "00000000000000aa.yaml");
  std::filesystem::copy_file(d / (l.key + ".bin"), d / "00000000000000aa.bin");
  EXPECT_FALSE(store.load("00000000000000aa", kTs, 4, &why));
  EXPECT_NE(why.find("key is " + l.key), std::string::npos) << why;
  std::filesystem::remove_all(d);
}

TEST(AddCorrection, RefusesAWrongLengthAndAnOutOfRangeSumAndLeavesTheMove) {
  auto move = build(shortSine());
  const std::vector<double> ff = move->feedforward[0];
  const std::size_t n = move->properSamples();
  std::array<std::vector<double>, 2> c;
  c[0].assign(n - 1, 0.0);
  try {
    addCorrection(*move, c, 0.0, 10.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("samples"), std::string::npos) << e.what();
  }
  c[0].assign(n, 0.0);
  c[0][n / 2] = 20.0;
  try {
    addCorrection(*move, c, 0.0, 10.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("outside [0, 10] V"), std::string::npos) << e.what();
  }
  EXPECT_EQ(move->feedforward[0], ff);
  c[0][n / 2] = 0.25;
  addCorrection(*move, c, 0.0, 10.0);
  EXPECT_DOUBLE_EQ(move->feedforward[0][n / 2], ff[n / 2] + 0.25);
  c[1].assign(n, 0.0);  // Y is held
  EXPECT_THROW(addCorrection(*move, c, 0.0, 10.0), std::invalid_argument);
}

// A PATH is not periodic: the update runs on the trajectory proper with 0.25 s of rest appended (restExtension).
TEST(LearningOnSimulator, APathIsLearnedThroughTheRestExtension) {
  SimulatorConfig sim;  // every effect on
  sim.seed = 4;
  SimulatedSession session(sim, defaultGainSet(sim.nominal, kTs), TrajectorySettings{});
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kPath);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  for (int k = 0; k < 8000; ++k) {  // 0.4 s: two raised-cosine bumps of 3 um
    r.path_x.push_back(20.5e-6 + 1.5e-6 * (1.0 - std::cos(2 * M_PI * 5.0 * k * kTs)));
  }
  const SimulatedSession::Learning l = session.learn(r, LearningOptions{}, 10);
  ASSERT_GE(l.history.size(), 3u);
  EXPECT_EQ(learning::restExtension(*l.move), 0.25);
  double best = HUGE_VAL;
  for (const PassRecord& p : l.history) best = std::min(best, p.rms_error[0]);
  EXPECT_LT(best, 0.5 * l.history[0].rms_error[0]) << "pass 1 " << l.history[0].rms_error[0] << " m";
  EXPECT_LT(best, 2.5e-9);
}
