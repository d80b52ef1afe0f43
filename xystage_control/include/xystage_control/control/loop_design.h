// Gains derived from the identified plant instead of trial and error: a PI(D) whose open loop crosses
// 0 dB at a chosen frequency, and the crossover, phase and gain margins of the resulting sampled loop,
// computed from the frequency response of the ZOH-discretised plant (what the 20 kHz loop really sees).
#pragma once

#include <complex>
#include <string>

#include "xystage_control/control/pid.h"
#include "xystage_driver/linear_plant.h"

namespace xystage_control {

/// Frequency response of a ZOH-discretised plant on the unit circle, G(e^{j w Ts}) = C (zI - A)^-1 B + D.
std::complex<double> discreteFrequencyResponse(const xystage_driver::DiscreteStateSpace& plant, double frequency_hz,
                                               double sample_period);

struct LoopMargins {
  double crossover_frequency = 0.0;        ///< Hz, lowest |L| = 1 crossing
  double phase_margin = 0.0;               ///< deg, worst over all gain crossings
  double gain_margin = 0.0;                ///< dB, worst over all -180 deg crossings (inf when none)
  double phase_crossover_frequency = 0.0;  ///< Hz, where the gain margin is taken (0 when none)
  double peak_sensitivity = 0.0;           ///< max |1 / (1 + L)|, a robustness measure (Ms)
  int gain_crossings = 0;
};

/// Margins of L = C(z) G(z) over 0.1 Hz .. Nyquist, from a dense logarithmic grid refined by bisection.
LoopMargins computeMargins(const PidParameters& controller, const xystage_driver::DiscreteStateSpace& plant,
                           double sample_period);

/// The least a gain set offered at run time must keep (dynamic_reconfigure): 30 deg and 6 dB,
/// the usual textbook floor; the default design keeps 65 deg and 27-40 dB.
struct MarginRequirement {
  double min_phase_margin = 30.0;  ///< deg
  double min_gain_margin = 6.0;    ///< dB
};

/// Empty when `m` meets `r`; otherwise why, with the margins and where they are taken. A gain margin below 0 dB
/// (|L| > 1 where L crosses -180 deg) means the sampled closed loop is unstable, and the text says so.
std::string marginShortfall(const LoopMargins& m, const MarginRequirement& r);

/// "phase margin 65.0 deg at 100.0 Hz, gain margin 39.8 dB at 4070 Hz, max |S| 1.08".
std::string describeMargins(const LoopMargins& m);

/// Rule used for the default gains: a PI controller C = Kp (1 + w_i / s) with w_i = w_c / integral_ratio,
/// Kp chosen so that |C G| = 1 at the crossover w_c on the discretised plant. Kd = 0 (see README: the
/// plant's phase at the crossover already leaves > 60 deg, and D would amplify the 1 nm sensor noise).
PidGains designPi(const xystage_driver::DiscreteStateSpace& plant, double crossover_hz, double integral_ratio,
                  double sample_period, const PidGains& limits_and_filters);

/// The default rule (config/controller.yaml): crossover at `crossover_hz`, and the PI zero placed as high as a
/// phase margin of `phase_margin_deg` at that crossover allows (more low-frequency gain where the plant has
/// phase to spare: Gyy keeps 12 deg more than Gxx at 100 Hz). Returns the integral ratio used in *ratio.
/// Throws std::invalid_argument when the plant alone leaves less than the requested margin.
PidGains designPiForPhaseMargin(const xystage_driver::DiscreteStateSpace& plant, double crossover_hz,
                                double phase_margin_deg, double sample_period, const PidGains& limits_and_filters,
                                double* ratio = nullptr);

}  // namespace xystage_control
