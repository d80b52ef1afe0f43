#include "xystage_control/identification/plant_report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace xystage_control::identification {

namespace {

const char* const kAxis[2] = {"x", "y"};
const char* const kChannel[2][2] = {{"xx", "xy"}, {"yx", "yy"}};  // [out][in]

std::string format(const char* fmt, double v) {
  char t[64];
  std::snprintf(t, sizeof(t), fmt, v);
  return t;
}

/// A coefficient list as plant.yaml writes it: signed exponents and a '.', so that rosparam (YAML 1.1) reads
/// floats.
std::string coefficients(const std::vector<double>& c) {
  std::string s = "[";
  for (std::size_t i = 0; i < c.size(); ++i) s += (i ? ", " : "") + format("%.9e", c[i]);
  return s + "]";
}

double degOf(Complex c) { return std::arg(c) * 180.0 / M_PI; }

}  // namespace

NominalPlant readNominalPlant(const std::string& path) {
  NominalPlant n;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(path + ": cannot be read as YAML: " + e.what());
  }
  const YAML::Node np = root["nominal_plant"];
  if (!np) throw std::invalid_argument(path + ": nominal_plant: missing");
  try {
    n.sample_period = np["sample_period"].as<double>();
  } catch (const std::exception& e) {
    throw std::invalid_argument(path + ": nominal_plant/sample_period: " + e.what());
  }
  if (!(n.sample_period > 0.0) || !std::isfinite(n.sample_period))
    throw std::invalid_argument(path + ": nominal_plant/sample_period: must be > 0 s");
  for (int a = 0; a < 2; ++a) {
    const std::string key = std::string("nominal_plant/") + kAxis[a];
    try {
      n.plant[a] = xystage_driver::TransferFunction(np[kAxis[a]]["numerator"].as<std::vector<double>>(),
                                                    np[kAxis[a]]["denominator"].as<std::vector<double>>());
    } catch (const std::exception& e) {
      throw std::invalid_argument(path + ": " + key + ": " + e.what());
    }
  }
  try {
    n.yx_db = np["cross_coupling_db"]["yx"].as<double>();
    n.xy_db = np["cross_coupling_db"]["xy"].as<double>();
  } catch (const std::exception& e) {
    throw std::invalid_argument(path + ": nominal_plant/cross_coupling_db: " + e.what());
  }
  return n;
}

IdentifiedPlant identifyPlant(const RunResponse& run_x, const RunResponse& run_y, const FitOptions& options,
                              const std::optional<NominalPlant>& nominal, double coupling_min_coherence) {
  IdentifiedPlant p;
  p.sample_period = options.sample_period;
  p.nominal = nominal;
  p.response = combineRuns(run_x, run_y);
  for (int a = 0; a < 2; ++a) {
    try {
      p.direct[a] = fitTransferFunction(p.response.frequency, p.response.g[a][a], p.response.coherence[a][a], options);
    } catch (const FitError& e) {
      throw FitError(std::string("G") + kAxis[a] + kAxis[a] + ": " + e.what());
    }
  }
  // Coupling: cross relative to the direct term of the same input (Gyx / Gxx, Gxy / Gyy), as plant.yaml states it.
  const std::array<double*, 2> level{&p.yx_db, &p.xy_db};
  for (int in = 0; in < 2; ++in) {
    const int out = 1 - in;
    const double db = couplingLevelDb(p.response.g[out][in], p.response.g[in][in], p.response.coherence[out][in],
                                      coupling_min_coherence);
    const std::string name = std::string(kChannel[out][in]);
    if (std::isnan(db)) {
      if (!nominal)
        throw FitError("G" + name + ": no point with coherence >= " + format("%.2f", coupling_min_coherence) +
                       ", and no nominal plant (--nominal) to keep its level from");
      *level[in] = in == 0 ? nominal->yx_db : nominal->xy_db;
      p.coupling_note[in] = "no point with coherence >= " + format("%.2f", coupling_min_coherence) +
                            ": the nominal level kept";
    } else {
      *level[in] = db;
      int points = 0;
      for (double c : p.response.coherence[out][in]) points += c >= coupling_min_coherence;
      p.coupling_note[in] = "median of 20 log10 |G" + name + " / G" + kChannel[in][in] + "| over " +
                            std::to_string(points) + " points with coherence >= " +
                            format("%.2f", coupling_min_coherence);
    }
  }
  return p;
}

std::string plantYaml(const IdentifiedPlant& p) {
  std::ostringstream s;
  s << "# The stage's plants IDENTIFIED by xystage_identify_fit (xystage_control/README.md, \"Identification\"), in\n"
       "# the schema of config/plant.yaml: displacement (m) per amplifier input voltage (V), coefficients highest\n"
       "# power of s first, monic denominators; continuous-time (the sampled estimate corrected for the ZOH).\n";
  for (const std::string& src : p.sources) s << "# from " << src << "\n";
  s << "nominal_plant:\n";
  s << "  sample_period: " << format("%.6e", p.sample_period) << "          # s, Ts of the loop that measured it\n";
  for (int a = 0; a < 2; ++a) {
    const xystage_driver::TransferFunction& g = p.direct[a].model;
    std::vector<double> num = g.numerator();
    // TransferFunction pads the numerator to the denominator's length; plant.yaml lists the fitted order.
    while (num.size() > 1 && num.front() == 0.0) num.erase(num.begin());
    s << "  " << kAxis[a] << ":                             # G" << kAxis[a] << kAxis[a] << "(s); DC gain "
      << format("%.4e", g.dcGain()) << " m/V; against the measured response 1 Hz-2 kHz: coherence-weighted RMS "
      << format("%.2f", p.direct[a].measured_weighted_error) << " %, max "
      << format("%.2f", p.direct[a].measured_max_magnitude_error) << " %, "
      << format("%.2f", p.direct[a].measured_max_phase_error) << " deg\n";
    s << "    numerator: " << coefficients(num) << "\n";
    s << "    denominator: " << coefficients(g.denominator()) << "\n";
  }
  s << "  cross_coupling_db:             # dB of |G_cross| below the direct term\n";
  s << "    yx: " << format("%.3f", p.yx_db) << "                    # Y motion caused by the X input, relative to Gxx ("
    << p.coupling_note[0] << ")\n";
  s << "    xy: " << format("%.3f", p.xy_db) << "                    # X motion caused by the Y input, relative to Gyy ("
    << p.coupling_note[1] << ")\n";
  return s.str();
}

std::string frfCsv(const IdentifiedPlant& p) {
  std::ostringstream s;
  s << "frequency_hz";
  for (const char* ch : {"xx", "yx", "xy", "yy"})
    for (const char* col : {"data_mag", "data_phase_deg", "coherence", "fit_mag", "fit_phase_deg", "nominal_mag",
                            "nominal_phase_deg"})
      s << "," << ch << "_" << col;
  s << "\n";
  const double k_yx = std::pow(10.0, p.yx_db / 20.0), k_xy = std::pow(10.0, p.xy_db / 20.0);
  for (std::size_t b = 0; b < p.response.frequency.size(); ++b) {
    const double f = p.response.frequency[b];
    s << format("%.9g", f);
    for (const auto& [out, in] : {std::pair{0, 0}, std::pair{1, 0}, std::pair{0, 1}, std::pair{1, 1}}) {
      const FitResult& direct = p.direct[in];
      // The column's ZOH correction (the direct fit's) applies to its cross term too: Gcross = k Gdirect.
      const Complex correction = direct.data[b] / p.response.g[in][in][b];
      const Complex data = p.response.g[out][in][b] * correction;
      const double k = out == in ? 1.0 : (in == 0 ? k_yx : k_xy);
      const Complex fit = k * direct.model.frequencyResponse(f);
      s << "," << format("%.9e", std::abs(data)) << "," << format("%.6f", degOf(data)) << ","
        << format("%.6f", p.response.coherence[out][in][b]) << "," << format("%.9e", std::abs(fit)) << ","
        << format("%.6f", degOf(fit));
      if (p.nominal) {
        const double kn = out == in ? 1.0 : std::pow(10.0, (in == 0 ? p.nominal->yx_db : p.nominal->xy_db) / 20.0);
        const Complex nom = kn * p.nominal->plant[in].frequencyResponse(f);
        s << "," << format("%.9e", std::abs(nom)) << "," << format("%.6f", degOf(nom));
      } else {
        s << ",,";
      }
    }
    s << "\n";
  }
  return s.str();
}

std::string fitReport(const IdentifiedPlant& p) {
  std::ostringstream s;
  s << "Identification fit report (xystage_identify_fit)\n";
  for (const std::string& src : p.sources) s << "  run: " << src << "\n";
  s << "  estimation: " << p.response.method << "\n";
  s << "  ZOH: the sampled response corrected to the continuous plant (half-sample delay, then the exact ZOH\n"
       "       ratio of the fit, then a sampled-domain refinement); errors below are against the corrected data.\n\n";
  for (int a = 0; a < 2; ++a) {
    const FitResult& r = p.direct[a];
    s << "G" << kAxis[a] << kAxis[a] << ": " << r.summary << "\n";
    s << "  DC gain " << format("%.6e", r.model.dcGain()) << " m/V";
    if (p.nominal) s << " (nominal " << format("%.6e", p.nominal->plant[a].dcGain()) << " m/V, "
                     << format("%+.2f", 100.0 * (r.model.dcGain() / p.nominal->plant[a].dcGain() - 1.0)) << " %)";
    s << "\n  against the measured response (model's ZOH discretisation / raw estimate), 1 Hz - 2 kHz: "
         "coherence-weighted RMS error "
      << format("%.3f", r.measured_weighted_error) << " %, max " << format("%.3f", r.measured_max_magnitude_error)
      << " % magnitude, " << format("%.3f", r.measured_max_phase_error) << " deg phase\n";
    s << "  against the ZOH-corrected data: max " << format("%.3f", r.max_magnitude_error) << " % magnitude, "
      << format("%.3f", r.max_phase_error) << " deg phase\n";
    s << "  not checked against a known plant (on the simulator, ident_bench compares with its true plant)\n";
    s << "  stable: every pole in the left half-plane; proper: numerator order <= denominator order\n";
    s << "  poles (rad/s):";
    for (Complex z : r.poles) s << " " << format("%.5g", z.real()) << format("%+.5gj", z.imag());
    s << "\n  zeros (rad/s):";
    for (Complex z : r.zeros) s << " " << format("%.5g", z.real()) << format("%+.5gj", z.imag());
    s << "\n";
  }
  s << "\ncross coupling: yx " << format("%.2f", p.yx_db) << " dB (" << p.coupling_note[0] << ")";
  if (p.nominal) s << ", nominal " << format("%.1f", p.nominal->yx_db) << " dB";
  s << "\n                xy " << format("%.2f", p.xy_db) << " dB (" << p.coupling_note[1] << ")";
  if (p.nominal) s << ", nominal " << format("%.1f", p.nominal->xy_db) << " dB";
  s << "\n\nper frequency: f (Hz) | Gxx: mag err %, phase err deg, coherence, fitted | Gyy: the same\n";
  for (std::size_t b = 0; b < p.response.frequency.size(); ++b) {
    char line[200];
    std::snprintf(line, sizeof(line), "%10.3f | %8.3f %8.3f %8.5f %d | %8.3f %8.3f %8.5f %d\n", p.response.frequency[b],
                  p.direct[0].magnitude_error[b], p.direct[0].phase_error[b], p.response.coherence[0][0][b],
                  int(p.direct[0].used[b]), p.direct[1].magnitude_error[b], p.direct[1].phase_error[b],
                  p.response.coherence[1][1][b], int(p.direct[1].used[b]));
    s << line;
  }
  return s.str();
}

AmplitudeGain lowFrequencyGain(const RunResponse& run) {
  AmplitudeGain g;
  g.axis = run.excited_axis;
  g.amplitude = run.amplitude;
  const std::vector<Complex> col = run.column(run.excited_axis);
  int n = 0;
  for (std::size_t b = 0; b < col.size() && n < 3; ++b) {
    if (run.coherence[run.excited_axis][b] < 0.9) continue;
    g.gain += std::abs(col[b]);
    g.frequency += run.frequency[b];
    g.frequencies.push_back(run.frequency[b]);
    ++n;
  }
  if (n > 0) {
    g.gain /= n;
    g.frequency /= n;
  }
  return g;
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error(path + ": cannot be written");
}

}  // namespace xystage_control::identification
