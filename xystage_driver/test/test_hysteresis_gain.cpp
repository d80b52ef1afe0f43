// Small-signal vs large-signal gain of the simulator's hysteresis model (issue 12 item 6; the table in
// xystage_driver/README.md, "Hysteresis: small-signal vs large-signal gain"). Exact sines about 5 V at 1 Hz, hysteresis on
// and every other effect off; the fundamental of the position (DFT over whole periods after the transient)
// relative to the fundamental the same sine gives through Eqs. (37)-(38) alone (hysteresis off), per axis.
#include <cmath>
#include <complex>
#include <cstdio>

#include <gtest/gtest.h>

#include "xystage_driver/simulated_stage.h"

using namespace xystage_driver;

namespace {
constexpr double kTs = 5e-5;
constexpr double kFrequency = 1.0;           // Hz: far below the first resonance, above the creep's timescale
constexpr double kBias = 5.0;                // V, centre of the 0-10 V range
constexpr int kTransientPeriods = 2;         // > 12 x the 79 ms slowest pole, and the play operators wiped out
constexpr int kMeasuredPeriods = 2;
constexpr double kGainTolerance = 0.01;      // of the linear gain (1 percentage point)
constexpr double kInitialSlope = 1.0 - 3 * 0.12;  // 1 - 3 rho with rho = loop_width 0.12: the operator's first slope

/// Fundamental (complex amplitude, m) of the position of `axis` driven by bias + amplitude sin(2 pi f t).
std::complex<double> fundamental(bool hysteresis, int axis, double amplitude) {
  SimulatorConfig config = SimulatorConfig::ideal();
  config.hysteresis.enabled = hysteresis;
  config.initial_voltage = {kBias, kBias};
  SimulatedStage stage(config);
  std::string why;
  EXPECT_TRUE(stage.open(&why)) << why;
  const int per_period = static_cast<int>(std::lround(1.0 / (kFrequency * kTs)));
  std::complex<double> sum = 0.0;
  for (int k = 0; k < (kTransientPeriods + kMeasuredPeriods) * per_period; ++k) {
    const double phase = 2.0 * M_PI * k / per_period;
    AxisArray voltage{kBias, kBias};
    voltage[axis] = kBias + amplitude * std::sin(phase);
    DeviceReading reading;
    EXPECT_TRUE(stage.read(reading));
    if (k >= kTransientPeriods * per_period) sum += reading.position[axis] * std::exp(std::complex<double>(0, -phase));
    EXPECT_TRUE(stage.write(voltage));
  }
  return 2.0 * sum / static_cast<double>(kMeasuredPeriods * per_period);
}

double relativeGain(int axis, double amplitude) {
  return std::abs(fundamental(true, axis, amplitude)) / std::abs(fundamental(false, axis, amplitude));
}

struct Row {
  double amplitude;  // V
  double gain;       // relative to Eqs. (37)-(38), the README's table
};
// Measured by this test (printed when it runs); the issue measured -31 / -26 / -16 / -1 % from outside.
constexpr Row kTable[] = {{0.5, 0.688}, {1.0, 0.737}, {2.0, 0.836}, {4.0, 0.989}};

}  // namespace

TEST(HysteresisGain, SmallSignalGainIsBelowTheIdentifiedPlantAndGrowsWithAmplitude) {
  // Given the simulator with hysteresis only, when sines of 0.5 .. 4 V about 5 V drive each axis at 1 Hz,
  // then the gain of the fundamental relative to Eqs. (37)-(38) is the README's table (the same on both axes:
  // the operator acts on the voltage, before the plant).
  for (int axis = 0; axis < 2; ++axis) {
    double previous = 0.0;
    for (const Row& row : kTable) {
      const double gain = relativeGain(axis, row.amplitude);
      std::printf("axis %c, %.1f V amplitude: gain %.3f of Eqs. (37)-(38) (%+.1f %%)\n", "XY"[axis], row.amplitude,
                  gain, 100.0 * (gain - 1.0));
      EXPECT_NEAR(gain, row.gain, kGainTolerance) << "axis " << axis << ", " << row.amplitude << " V";
      EXPECT_GT(gain, previous) << "the gain must grow with the amplitude";
      EXPECT_GT(gain, kInitialSlope) << "never below the operator's initial slope 1 - 3 rho";
      previous = gain;
    }
  }
}

TEST(HysteresisGain, WithoutHysteresisTheGainIsTheIdentifiedPlants) {
  // Cross-check of the reference: hysteresis off, the fundamental is A |G(j w)| of Eqs. (37)-(38) (the hold's
  // half-sample delay changes no magnitude at 1 Hz).
  for (int axis = 0; axis < 2; ++axis) {
    const double expected = 1.0 * std::abs(paperPlantSi(axis).frequencyResponse(kFrequency));
    EXPECT_NEAR(std::abs(fundamental(false, axis, 1.0)) / expected, 1.0, 1e-3) << "axis " << axis;
  }
}
