// Tier-1 tests of the discrete PID (Eq. 44) and its practical additions, against closed forms.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_control/control/pid.h"

using namespace xystage_control;

namespace {
constexpr double kTs = 50e-6;
constexpr double kTol = 1e-9;  // V, arithmetic round-off on volt-sized numbers

PidGains unlimited(double kp, double ki, double kd) {
  PidGains g;
  g.kp = kp;
  g.ki = ki;
  g.kd = kd;
  g.output_min = -1e9;
  g.output_max = 1e9;
  return g;
}
}  // namespace

TEST(AxisPid, ReproducesEquation44WithoutFilterAndLimits) {
  // Given a random error sequence at a constant reference, When the PID runs with Tf = 0 and no saturation,
  // Then u(k) = Kp e(k) + Ki sum_{i=1..k} e(i) Ts + Kd (e(k) - e(k-1)) / Ts (Eq. 44 with u_ff = 0).
  const double kp = 1.3e7, ki = 1.6e9, kd = 20.0;
  AxisPid pid(PidParameters::make(unlimited(kp, ki, kd), kTs));
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 1e-7);
  const double reference = 1e-5;
  double sum = 0.0, previous_error = 0.0;
  for (int k = 1; k <= 500; ++k) {
    const double measured = reference - noise(rng);
    const double e = reference - measured;
    sum += e * kTs;
    // The first sample has no previous measurement: its derivative is zero (e(0) taken equal to e(1)).
    const double derivative = k == 1 ? 0.0 : kd * (e - previous_error) / kTs;
    const double expected = kp * e + ki * sum + derivative;
    ASSERT_NEAR(pid.update(reference, measured, 0.0).output, expected, kTol * std::max(1.0, std::abs(expected)))
        << "sample " << k;
    previous_error = e;
  }
}

TEST(AxisPid, ASampleAfterSkippedPeriodsIntegratesAndDifferentiatesOverTheElapsedTime) {
  // Given a PID fed a measurement ramp (slope v) at a constant reference, When one sample comes 4 periods after the
  // previous one (the loop skipped 3 slots), Then with periods = 4 the integral grows by Ki 4 Ts e, as over four
  // samples of the same error, and the derivative stays -Kd v (no 4x kick from the 4x larger difference).
  const double kp = 1e6, ki = 2e9, kd = 20.0, v = 1e-3;  // v: m/s
  AxisPid stepped(PidParameters::make(unlimited(kp, ki, 0.0), kTs));
  AxisPid skipping(PidParameters::make(unlimited(kp, ki, 0.0), kTs));
  const double reference = 2e-6, measured = 1e-6;
  for (int k = 0; k < 10; ++k) {
    stepped.update(reference, measured, 0.0);
    skipping.update(reference, measured, 0.0);
  }
  for (int k = 0; k < 4; ++k) stepped.update(reference, measured, 0.0);
  skipping.update(reference, measured, 0.0, 4);
  EXPECT_NEAR(skipping.integral(), stepped.integral(), kTol);
  EXPECT_NEAR(skipping.integral() - 10 * ki * kTs * (reference - measured), ki * 4 * kTs * (reference - measured), kTol);

  AxisPid derivative(PidParameters::make(unlimited(0.0, 0.0, kd), kTs));
  double y = 0.0;
  for (int k = 0; k < 10; ++k) derivative.update(reference, y += v * kTs, 0.0);
  EXPECT_NEAR(derivative.update(reference, y += v * kTs, 0.0).derivative, -kd * v, kTol);
  EXPECT_NEAR(derivative.update(reference, y += 4 * v * kTs, 0.0, 4).derivative, -kd * v, kTol);
  EXPECT_NEAR(derivative.update(reference, y += v * kTs, 0.0).derivative, -kd * v, kTol) << "back to one period";
}

TEST(AxisPid, ALongSkipIntoSaturationResetsTheIntegralToTheLimitInsteadOfWindingUp) {
  // Given back-calculation with Tt = 20 Ts, When a sample comes 1000 periods late with a large error (the output
  // saturates), Then the tracking gain is capped at one step (1000 Ts / Tt > 1) and the integral lands exactly
  // where the output sits at the limit: I = u_max - u_ff - Kp e (no derivative: Kd = 0).
  PidGains g = unlimited(1e6, 2e9, 0.0);
  g.output_min = 0.0;
  g.output_max = 10.0;
  g.tracking_time = 20 * kTs;
  AxisPid pid(PidParameters::make(g, kTs));
  pid.initialise(5e-6, 5e-6, 2.0, 5.0);
  const double reference = 5e-6, measured = 1e-6, feedforward = 2.0;
  const PidTerms t = pid.update(reference, measured, feedforward, 1000);
  EXPECT_TRUE(t.saturated);
  EXPECT_NEAR(t.output, 10.0, kTol);
  EXPECT_NEAR(pid.integral(), 10.0 - feedforward - g.kp * (reference - measured), kTol);
  // And the next regular sample starts from there, not from a wound-up integral.
  EXPECT_NEAR(pid.update(reference, measured, feedforward).output, 10.0, kTol) << "still pushed into the limit";
  EXPECT_LT(pid.update(reference, reference, feedforward).output, 10.0) << "leaves the limit as soon as e = 0";
}

TEST(AxisPid, DerivativeFilterIsFirstOrderOnMeasurement) {
  // Given Kd and Tf, When the measurement steps by dy once, Then D(k) = -Kd dy / (Tf + Ts) (Tf/(Tf+Ts))^k, and a
  // reference step produces no derivative kick at all.
  const double kd = 2.0, tf = 5 * kTs, dy = 1e-6;
  AxisPid pid(PidParameters::make(
      [&] {
        PidGains g = unlimited(0.0, 0.0, kd);
        g.derivative_filter_time = tf;
        return g;
      }(),
      kTs));
  pid.update(0.0, 0.0, 0.0);
  EXPECT_NEAR(pid.update(1e-5, 0.0, 0.0).derivative, 0.0, kTol);  // set-point step: no kick
  for (int k = 0; k < 20; ++k) {
    const double expected = -kd * dy / (tf + kTs) * std::pow(tf / (tf + kTs), k);
    ASSERT_NEAR(pid.update(1e-5, dy, 0.0).derivative, expected, 1e-12) << "sample " << k;
  }
}

TEST(AxisPid, OutputIsLimitedToTheAmplifierRange) {
  PidGains g = unlimited(1e7, 0.0, 0.0);
  g.output_min = 0.0;
  g.output_max = 10.0;
  AxisPid pid(PidParameters::make(g, kTs));
  EXPECT_NEAR(pid.update(1e-5, 0.0, 0.0).output, 10.0, kTol);  // 100 V requested
  EXPECT_NEAR(pid.update(0.0, 1e-5, 0.0).output, 0.0, kTol);   // -100 V requested
  EXPECT_TRUE(pid.update(0.0, 1e-5, 0.0).saturated);
}

TEST(AxisPid, BackCalculationSettlesAtItsClosedFormEquilibrium) {
  // Given a constant error that saturates the output, When the PID runs long enough with back-calculation
  // time constant Tt, Then dI = Ki e Ts + Ts/Tt (u_sat - u) = 0 with u = Kp e + I + Ki e Ts, i.e.
  // I = u_max - Kp e + Ki e (Tt - Ts) (no windup).
  const double kp = 1e6, ki = 1e8, tt = 2e-3, e = 2e-5;
  PidGains g = unlimited(kp, ki, 0.0);
  g.output_min = 0.0;
  g.output_max = 10.0;
  g.tracking_time = tt;
  AxisPid pid(PidParameters::make(g, kTs));
  for (int k = 0; k < 20000; ++k) pid.update(e, 0.0, 0.0);
  const double expected = g.output_max - kp * e + ki * e * (tt - kTs);
  EXPECT_NEAR(pid.integral(), expected, 1e-6 * std::abs(expected));
  // And without anti-windup the integral would be Ki e t = 4e4 V: back-calculation keeps it at volts.
  EXPECT_LT(std::abs(pid.integral()), 20.0);
}

TEST(AxisPid, ConditionalIntegrationFreezesOnlyWhilePushingIntoTheLimit) {
  PidGains g = unlimited(1e6, 1e8, 0.0);
  g.output_min = 0.0;
  g.output_max = 10.0;
  g.anti_windup = AntiWindup::kConditionalIntegration;
  AxisPid pid(PidParameters::make(g, kTs));
  pid.update(2e-5, 0.0, 0.0);  // 20 V requested, e > 0: saturated high, no integration
  const double frozen = pid.integral();
  for (int k = 0; k < 100; ++k) pid.update(2e-5, 0.0, 0.0);
  EXPECT_NEAR(pid.integral(), frozen, kTol);
  // A negative error with the output back inside the range integrates again: I += Ki Ts e.
  pid.update(0.0, 1e-6, 5.0);
  EXPECT_NEAR(pid.integral(), frozen + 1e8 * kTs * (-1e-6), kTol);
}

TEST(AxisPid, RetuningDoesNotBumpTheOutput) {
  // Given a PID holding an error in steady operation, When Kp is doubled and Ki tripled, Then the next output
  // differs from the last only by the integral's normal increment (Ki_new e Ts), not by (Kp_new - Kp) e.
  const double e = 1e-7;
  PidGains g = unlimited(1e7, 1e9, 0.0);
  AxisPid pid(PidParameters::make(g, kTs));
  double u = 0.0;
  for (int k = 0; k < 100; ++k) u = pid.update(e, 0.0, 0.0).output;
  g.kp *= 2.0;
  g.ki *= 3.0;
  pid.setParameters(PidParameters::make(g, kTs));
  const double u_next = pid.update(e, 0.0, 0.0).output;
  EXPECT_NEAR(u_next - u, g.ki * e * kTs, 1e-9);
  EXPECT_GT(1e7 * e, 100.0 * std::abs(u_next - u - g.ki * e * kTs) + 0.5);  // a naive retune would jump 1 V
}

TEST(AxisPid, InitialiseStartsFromTheGivenOutput) {
  // Bumpless switch from another mode: after initialise(.., u0) the next output is u0 plus one integral step.
  PidGains g = unlimited(1e7, 1e9, 0.0);
  g.output_min = 0.0;
  g.output_max = 10.0;
  AxisPid pid(PidParameters::make(g, kTs));
  const double r = 1e-5, y = 1e-5 - 2e-8, ff = 2.0, u0 = 4.2;
  pid.initialise(r, y, ff, u0);
  EXPECT_NEAR(pid.update(r, y, ff).output, u0 + 1e9 * kTs * (r - y), 1e-9);
}

TEST(AxisPid, NonFiniteInputHoldsTheLastOutput) {
  AxisPid pid(PidParameters::make(unlimited(1e7, 1e9, 0.0), kTs));
  const double u = pid.update(1e-6, 0.0, 0.0).output;
  const double integral = pid.integral();
  EXPECT_NEAR(pid.update(1e-6, NAN, 0.0).output, u, kTol);
  EXPECT_NEAR(pid.update(INFINITY, 0.0, 0.0).output, u, kTol);
  EXPECT_NEAR(pid.integral(), integral, kTol);
}

TEST(AxisPid, InvalidGainsAreRejectedByName) {
  PidGains g;
  g.kp = -1.0;
  try {
    PidParameters::make(g, kTs);
    FAIL() << "negative kp accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kp"), std::string::npos) << e.what();
  }
  g.kp = 1.0;
  g.notches[1] = NotchSpec{12000.0, 100.0, 0.0};  // above Nyquist (10 kHz)
  EXPECT_THROW(PidParameters::make(g, kTs), std::invalid_argument);
  g.notches[1] = NotchSpec{};
  g.output_min = 10.0;
  EXPECT_THROW(PidParameters::make(g, kTs), std::invalid_argument);
}

TEST(Notch, CentreGainIsTheDepthAndDcGainIsOne) {
  // Given a 340 Hz notch (the unloaded resonance, Table V) of depth 0.1, When a sine at f0 is filtered,
  // Then its steady amplitude is 0.1 of the input, and a constant passes unchanged.
  const NotchSpec spec{340.0, 60.0, 0.1};
  Biquad notch(BiquadCoefficients::notch(spec, kTs));
  double peak = 0.0;
  const int n = 40000;
  for (int k = 0; k < n; ++k) {
    const double y = notch.filter(std::sin(2 * M_PI * 340.0 * k * kTs));
    if (k > n / 2) peak = std::max(peak, std::abs(y));
  }
  EXPECT_NEAR(peak, 0.1, 2e-3);
  Biquad dc(BiquadCoefficients::notch(spec, kTs));
  double y = 0.0;
  for (int k = 0; k < 20000; ++k) y = dc.filter(3.0);
  EXPECT_NEAR(y, 3.0, 1e-9);
  // The PID's own frequency response reflects the notch too.
  PidGains g = unlimited(1.0, 0.0, 0.0);
  g.notches[0] = spec;
  EXPECT_NEAR(std::abs(pidFrequencyResponse(PidParameters::make(g, kTs), 340.0)), 0.1, 1e-6);
  // Far away from the centre (here 3 widths off) the gain is back near 1.
  EXPECT_GT(std::abs(pidFrequencyResponse(PidParameters::make(g, kTs), 30.0)), 0.99);
}

TEST(Notch, SteadyStateSwitchInIsBumpless) {
  Biquad notch(BiquadCoefficients::notch(NotchSpec{500.0, 100.0, 0.0}, kTs));
  notch.setSteadyState(2.5);
  for (int k = 0; k < 10; ++k) ASSERT_NEAR(notch.filter(2.5), 2.5, 1e-12);
}
