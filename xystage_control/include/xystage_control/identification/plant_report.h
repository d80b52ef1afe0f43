// From two estimated runs to the identified plant and its files (xystage_identify_fit): the fit of both direct
// channels, the coupling levels, and the writers of plant.yaml (exactly config/plant.yaml's schema), frf.csv and
// fit_report.txt. Not real-time, ROS-free.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "xystage_control/identification/estimation.h"
#include "xystage_control/identification/fit.h"

namespace xystage_control::identification {

/// The nominal model to compare with (config/plant.yaml).
struct NominalPlant {
  std::array<xystage_driver::TransferFunction, 2> plant{xystage_driver::TransferFunction({0.0}, {1.0}),
                                                        xystage_driver::TransferFunction({0.0}, {1.0})};
  double yx_db = -50.0, xy_db = -45.0;
  double sample_period = 5e-5;  ///< s
};

/// Reads nominal_plant/{x,y}/{numerator,denominator} and cross_coupling_db/{yx,xy} of a plant.yaml (yaml-cpp, no
/// ROS). Throws std::invalid_argument naming the file and key.
NominalPlant readNominalPlant(const std::string& path);

struct IdentifiedPlant {
  double sample_period = 5e-5;
  PlantResponse response;                    ///< raw (sampled-loop) estimates, g[out][in]
  std::array<FitResult, 2> direct;           ///< Gxx, Gyy
  double yx_db = 0.0, xy_db = 0.0;           ///< coupling levels written (dB of |cross / direct|)
  std::array<std::string, 2> coupling_note;  ///< how each level was found
  std::optional<NominalPlant> nominal;
  std::vector<std::string> sources;          ///< the run files
};

/// Fits Gxx and Gyy (FitError when a fit is unusable) and measures the coupling levels: the median of
/// 20 log10 |G_cross / G_direct| over the points whose cross-channel coherence is >= coupling_min_coherence; when
/// no point qualifies, the nominal level (if given, else -inf refused) and a note saying so.
IdentifiedPlant identifyPlant(const RunResponse& run_x, const RunResponse& run_y, const FitOptions& options,
                              const std::optional<NominalPlant>& nominal, double coupling_min_coherence = 0.9);

/// config/plant.yaml's schema: nominal_plant/{sample_period, x, y, cross_coupling_db/{yx, xy}}.
std::string plantYaml(const IdentifiedPlant& p);
/// frequency_hz, then per channel xx, yx, xy, yy: data magnitude (m/V) and phase (deg, ZOH-corrected, i.e. the
/// continuous equivalent), coherence, fit magnitude and phase, nominal magnitude and phase (empty without one).
std::string frfCsv(const IdentifiedPlant& p);
/// Fit summary, poles, zeros, DC gains, coupling, per-frequency errors and the maxima over 1 Hz - 2 kHz.
std::string fitReport(const IdentifiedPlant& p);

/// Gain of a run's excited channel at its lowest excited frequencies: the mean |G| of the lowest three points
/// with coherence >= 0.9 (m/V) and the mean of their frequencies (Hz).
struct AmplitudeGain {
  int axis = 0;
  double amplitude = 0.0;
  double frequency = 0.0;
  double gain = 0.0;
  std::vector<double> frequencies;  ///< Hz, the points averaged
};
AmplitudeGain lowFrequencyGain(const RunResponse& run);

/// Writes `text` to `path`; throws std::runtime_error naming the file when it cannot.
void writeText(const std::string& path, const std::string& text);

}  // namespace xystage_control::identification
