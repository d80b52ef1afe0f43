// imaging_bench: image quality against the truth on the simulator, ROS-free, lockstep and seeded like path_bench.
// RASTER goals (FF+FB, every effect of the stage on) over a 1 um line grating whose lines cross the fast axis, seen
// by the simulator's detector on an auxiliary input; the samples go to two ScanImagers, one binning by measured
// position and one by reference, with the result's line and retrace starts. Per image: the grating's pitch measured
// from the trace image against the true pitch, the trace image's registration against the specimen rendered on the
// same pixel grid, and the trace-retrace shift, for both binnings side by side; beside them the same figures of the
// specimen's own field taken at the samples' measured positions (no detector, no sensor error: what sampling the
// field at 20 kHz along a line that every line repeats leaves).
//  1. the acceptance case: 10 x 10 um, N x N pixels (one line per pixel across the lines), Y fast at 20 Hz, with the detector
//     unlimited in bandwidth (the stage's part) and with the shipped first-order 2 kHz detector (its lag added);
//  2. against line rate: 1 Hz up to the fastest rate the trajectory builder accepts for that fast axis (found by
//     bisection), both fast axes, fewer lines per image.
//
//   imaging_bench [--seed N] [--pixels N] [--rate HZ] [--sweep-lines N] [--rates R1,R2,...] [--slow staircase|ramp]
//                 [--ideal] [--grating-shift-nm NM]
//   --ideal: every effect of the stage off and a noise-free detector; --grating-shift-nm: the grating moved along the
//   fast axis (its edges against the samples' positions)
//   (--sweep-lines 0: no sweep; --pixels 64 --sweep-lines 4 --rates 1,50: a quick run)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "xystage_control/imaging/image_quality.h"
#include "xystage_control/imaging/scan_imager.h"
#include "xystage_control/testing/simulated_session.h"
#include "xystage_control/trajectory/raster_trajectory.h"

using namespace xystage_control;
using xystage_driver::SimulatorConfig;

namespace {

constexpr double kNm = 1e9, kUm = 1e6;
constexpr double kPitch = 1e-6;            // m, the grating's true pitch
constexpr double kEdgeOffset = 2.5e-7;     // m, its lines off the whole micrometres (as the fixtures)
constexpr double kSize = 10e-6;            // m, the image's side
constexpr double kOrigin = 13e-6;          // m, its corner on both axes (centred in the reachable range)
constexpr double kShippedBandwidth = 2e3;  // Hz, config/simulator.yaml's detector
constexpr double kPitchBar = 0.005, kRegistrationBar = 5e-9;  // the acceptance figures (relative, m)

/// The simulator with the detector on over the grating, wired to aux input 0; the lines cross `fast`.
/// `ideal`: every effect of the stage off and the detector noise-free (what binning and the estimators contribute).
/// `shift` (m) moves the grating along the fast axis from its usual place.
SimulatorConfig simulatorWithGrating(std::uint64_t seed, int fast, double bandwidth, bool ideal, double shift) {
  SimulatorConfig c = ideal ? SimulatorConfig::ideal() : SimulatorConfig();
  c.seed = seed;
  auto& d = c.detector;
  d.enabled = true;
  d.noise_rms = ideal ? 0.0 : 1e-3;  // config/simulator.yaml's detector
  d.bandwidth = bandwidth;
  d.specimen.kind = "grating";
  d.specimen.contrast = 0.8;
  d.specimen.grating.pitch = kPitch;
  d.specimen.grating.angle = fast == 0 ? 0.0 : M_PI / 2;
  d.specimen.origin = {0.0, 0.0};
  d.specimen.origin[fast] = kEdgeOffset + shift;
  xystage_driver::AuxInputParams input;
  input.input.name = "detector";
  input.input.channel = 2;
  c.aux_inputs = {input};
  return c;
}

TrajectoryRequest raster(int fast, double rate, std::int64_t lines, int slow_mode) {
  return rasterRequest(fast, rate, lines, {kOrigin, kOrigin}, {kSize, kSize}, slow_mode);
}

struct Figures {
  double pitch_error = NAN;    // relative, (measured - true) / true
  double registration = NAN;   // m, of the trace image against the rendered specimen
  double trace_retrace = NAN;  // m, the imager's figure
  double filled = NAN;         // fraction of the trace image's pixels
};

struct Case {
  bool accepted = false;
  std::string why_not;
  std::string failed;  // accepted, but the move did not succeed: why
  double speed = NAN;  // m/s along the fast axis during a trace
  Figures measured, reference;
  /// The specimen's own field at each sample's measured position, binned by it: the image a noise-free detector
  /// would give were the sensors exact; what its registration leaves is the point sampling's (the detector reads
  /// the field at the samples only, and every line repeats the same positions).
  Figures sampled;
};

/// Why an accepted move did not succeed: its outcome and the status bits its samples raised.
std::string describeFailure(const MoveResult& m, const std::vector<xystage_driver::Sample>& samples) {
  namespace fault = xystage_driver::fault;
  std::uint32_t flags = 0;
  for (const auto& s : samples) flags |= s.flags;
  std::string why = m.outcome == MoveOutcome::kFaulted ? "faulted" : "interrupted";
  const std::pair<std::uint32_t, const char*> names[] = {
      {fault::kOscillation, "oscillation"},  {fault::kSaturatedX, "x saturated"},   {fault::kSaturatedY, "y saturated"},
      {fault::kSensorRange, "sensor range"}, {fault::kSlewLimited, "slew limited"}, {fault::kSafeState, "safe state"}};
  const char* sep = " (";
  for (const auto& [bit, name] : names) {
    if (flags & bit) why += sep, why += name, sep = ", ";
  }
  if (std::strcmp(sep, ", ") == 0) why += ")";
  return why;
}

Figures measure(const ScanImager& imager, const GridImage& truth, int fast) {
  Figures f;
  const GridImage trace = GridImage::of(imager.trace());
  const ImageFigures figures = imager.figures();
  f.filled = figures.trace_filled;
  f.trace_retrace = figures.trace_retrace_shift;
  try {
    f.pitch_error = gratingPitch(trace, fast) / kPitch - 1.0;
    f.registration = registrationShift(trace, truth, fast);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "imaging_bench: no figure: %s\n", e.what());
  }
  return f;
}

/// Plays the raster on a fresh session and images it both ways.
Case imageRaster(const SimulatorConfig& sim, const TrajectorySettings& settings, const TrajectoryRequest& request,
                 int fast_pixels) {
  const int fast = request.raster_fast_axis;
  SimulatedSession session(sim, defaultGainSet(sim.nominal, sim.sample_period), settings);
  auto o = session.move(request, true);
  Case c;
  c.accepted = o.accepted;
  c.why_not = o.why_not;
  if (!o.accepted) return c;
  const MoveResult& m = o.result;
  c.speed = request.raster_size[fast] / (o.move->trace_samples * sim.sample_period);
  if (m.outcome != MoveOutcome::kSucceeded) {
    c.failed = describeFailure(m, o.samples);
    return c;
  }
  ScanLines lines;
  lines.line_first = m.line_first_index;
  lines.retrace_first = m.retrace_first_index;
  lines.first = m.line_first_index.front();
  lines.end = m.trajectory_first_index + o.move->properSamples();
  ImageRequest image;
  image.grid.origin = request.raster_origin;
  image.grid.size = request.raster_size;
  image.grid.pixels[fast] = fast_pixels;
  image.grid.pixels[1 - fast] = static_cast<int>(request.raster_lines);
  image.aux_input = 0;
  image.fast_axis = fast;
  const auto specimen = xystage_driver::makeSpecimen(sim.detector.specimen);
  const GridImage truth = renderSpecimen(*specimen, image.grid);
  for (Binning binning : {Binning::kMeasured, Binning::kReference}) {
    image.binning = binning;
    ScanImager imager(image, lines);
    imager.addSamples(o.samples.data(), o.samples.size());
    (binning == Binning::kMeasured ? c.measured : c.reference) = measure(imager, truth, fast);
  }
  for (auto& s : o.samples) s.aux[0] = specimen->at(s.position[0], s.position[1]);
  image.binning = Binning::kMeasured;
  ScanImager sampled(image, lines);
  sampled.addSamples(o.samples.data(), o.samples.size());
  c.sampled = measure(sampled, truth, fast);
  return c;
}

/// |reference| / |measured|, "-" when either is missing.
std::string worseBy(double reference, double measured) {
  if (!std::isfinite(reference) || !std::isfinite(measured) || measured == 0.0) return "      -";
  char s[32];
  std::snprintf(s, sizeof(s), "%6.1fx", std::abs(reference) / std::abs(measured));
  return s;
}

void printHeader(const char* first) {
  std::printf("%-22s | %-36s | %-36s | %-15s | %s\n", first, "measured position", "reference", "reference worse by",
              "sampled field");
  std::printf("%-22s | %9s %8s %8s %8s | %9s %8s %8s %8s | %7s %7s | %9s %8s\n", "", "pitch err", "reg", "tr-retr",
              "filled", "pitch err", "reg", "tr-retr", "filled", "pitch", "reg", "pitch err", "reg");
  std::printf("%-22s | %9s %8s %8s %8s | %9s %8s %8s %8s | %15s | %9s %8s\n", "", "%", "nm", "nm", "%", "%", "nm", "nm",
              "%", "", "%", "nm");
}

void printRow(const char* label, const Case& c) {
  if (!c.accepted) {
    std::printf("%-22s | refused: %s\n", label, c.why_not.c_str());
    return;
  }
  if (!c.failed.empty()) {
    std::printf("%-22s | accepted, but the move %s: no image\n", label, c.failed.c_str());
    return;
  }
  const auto part = [](const Figures& f) {
    std::printf(" %9.3f %8.2f %8.2f %8.1f |", 100 * f.pitch_error, f.registration * kNm, f.trace_retrace * kNm,
                100 * f.filled);
  };
  std::printf("%-22s |", label);
  part(c.measured);
  part(c.reference);
  std::printf(" %s %s | %9.3f %8.2f\n", worseBy(c.reference.pitch_error, c.measured.pitch_error).c_str(),
              worseBy(c.reference.registration, c.measured.registration).c_str(), 100 * c.sampled.pitch_error,
              c.sampled.registration * kNm);
}

/// The fastest line rate in [ok, bad) the builder accepts for this raster, to 0.1 %, and the refusal above it.
double fastestAccepted(const SimulatorConfig& sim, const TrajectorySettings& settings, TrajectoryRequest r, double ok,
                       double bad, std::string* why_above) {
  SimulatedSession session(sim, defaultGainSet(sim.nominal, sim.sample_period), settings);
  const AxisArray from = session.latest().position;
  while (bad / ok > 1.001) {
    const double mid = std::sqrt(ok * bad);
    r.raster_line_rate = mid;
    std::string why;
    if (session.builder().build(r, from, &why)) {
      ok = mid;
    } else {
      bad = mid;
      *why_above = why;
    }
  }
  return ok;
}

bool parseRates(const char* text, std::vector<double>* rates) {
  rates->clear();
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || *end != '\0' || !(v > 0.0)) return false;
    rates->push_back(v);
  }
  std::sort(rates->begin(), rates->end());
  return !rates->empty();
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1;
  int pixels = 256;
  double rate = 20.0;
  std::int64_t sweep_lines = 32;
  int slow_mode = 0;
  bool ideal = false;
  double grating_shift = 0.0;  // m
  std::vector<double> rates{1, 2, 5, 10, 20, 50, 100, 200, 500};
  const char* usage =
      "usage: imaging_bench [--seed N] [--pixels N] [--rate HZ] [--sweep-lines N] [--rates R1,R2,...] "
      "[--slow staircase|ramp] [--ideal] [--grating-shift-nm NM]\n";
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--seed") == 0 && has_value) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (std::strcmp(argv[i], "--pixels") == 0 && has_value) {
      pixels = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--rate") == 0 && has_value) {
      rate = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--sweep-lines") == 0 && has_value) {
      sweep_lines = std::atoll(argv[++i]);
    } else if (std::strcmp(argv[i], "--rates") == 0 && has_value) {
      if (!parseRates(argv[++i], &rates)) {
        std::fprintf(stderr, "imaging_bench: --rates wants positive numbers separated by commas, got %s\n", argv[i]);
        return 2;
      }
    } else if (std::strcmp(argv[i], "--grating-shift-nm") == 0 && has_value) {
      grating_shift = std::atof(argv[++i]) * 1e-9;
    } else if (std::strcmp(argv[i], "--ideal") == 0) {
      ideal = true;
    } else if (std::strcmp(argv[i], "--slow") == 0 && has_value) {
      const std::string mode = argv[++i];
      if (mode != "staircase" && mode != "ramp") {
        std::fprintf(stderr, "imaging_bench: --slow must be staircase or ramp, got %s\n", mode.c_str());
        return 2;
      }
      slow_mode = mode == "ramp" ? 1 : 0;
    } else {
      std::fprintf(stderr, "%s", usage);
      return 2;
    }
  }
  if (pixels < 8 || pixels > 4096 || !(rate > 0.0) || sweep_lines < 0 || sweep_lines == 1) {
    std::fprintf(stderr, "imaging_bench: --pixels must be 8 .. 4096, --rate positive, --sweep-lines 0 or >= 2\n%s",
                 usage);
    return 2;
  }
  const TrajectorySettings settings;
  std::printf(
      "imaging_bench: simulator seed %llu, %s, FF+FB; a %.0f nm line grating "
      "(contrast 0.8) across the fast axis, its lines %.1f nm off the whole micrometres; detector noise %s; "
      "images %.0f x %.0f um from (%.0f, %.0f) um, %s slow axis\n",
      static_cast<unsigned long long>(seed), ideal ? "every effect of the stage OFF" : "every effect of the stage on",
      kPitch * kNm, (kEdgeOffset + grating_shift) * kNm, ideal ? "off" : "1 mV RMS", kSize * kUm, kSize * kUm,
      kOrigin * kUm, kOrigin * kUm, slow_mode == 0 ? "staircase" : "ramp");
  std::printf(
      "pitch err: the trace image's pitch (spectrum peak) against the true pitch; reg: its registration "
      "against the specimen rendered on the same grid (cross-correlation peak); tr-retr: retrace against "
      "trace, along the fast axis\n\n");

  std::printf("== 1. Y fast, %.3g Hz lines, %d x %d pixels (%d lines) ==\n", rate, pixels, pixels, pixels);
  printHeader("detector");
  Case acceptance;
  for (double bandwidth : {0.0, kShippedBandwidth}) {
    const Case c = imageRaster(simulatorWithGrating(seed, 1, bandwidth, ideal, grating_shift), settings,
                               raster(1, rate, pixels, slow_mode), pixels);
    char label[64];
    if (bandwidth == 0.0) {
      std::snprintf(label, sizeof(label), "unlimited bandwidth");
      acceptance = c;
    } else {
      std::snprintf(label, sizeof(label), "%.0f kHz first order", bandwidth / 1e3);
    }
    printRow(label, c);
    if (bandwidth > 0.0 && c.accepted) {
      std::printf(
          "%-22s   (a first-order detector lags a scan of %.0f um/s by v / (2 pi f) = %.1f nm, in either "
          "binning)\n",
          "", c.speed * kUm, c.speed / (2 * M_PI * bandwidth) * kNm);
    }
  }
  if (acceptance.accepted) {
    const bool pass = std::abs(acceptance.measured.pitch_error) <= kPitchBar &&
                      std::abs(acceptance.measured.registration) <= kRegistrationBar;
    std::printf(
        "measured position, unlimited detector: pitch within %.1f %% and registration within %.0f nm: %s "
        "(%.3f %%, %.2f nm); by reference %.3f %%, %.2f nm\n",
        100 * kPitchBar, kRegistrationBar * kNm, pass ? "yes" : "NO", 100 * acceptance.measured.pitch_error,
        acceptance.measured.registration * kNm, 100 * acceptance.reference.pitch_error,
        acceptance.reference.registration * kNm);
  }
  if (sweep_lines == 0) return 0;

  std::printf(
      "\n== 2. Against line rate: %lld lines per image, %d pixels along the fast axis, detector unlimited in "
      "bandwidth ==\n",
      static_cast<long long>(sweep_lines), pixels);
  for (int fast : {1, 0}) {
    const SimulatorConfig sim = simulatorWithGrating(seed, fast, 0.0, ideal, grating_shift);
    printHeader(fast == 0 ? "X fast" : "Y fast");
    const auto play = [&](double r) {
      const Case c = imageRaster(sim, settings, raster(fast, r, sweep_lines, slow_mode), pixels);
      char label[64];
      if (std::isfinite(c.speed)) {
        std::snprintf(label, sizeof(label), "%7.2f Hz %5.0f um/s", r, c.speed * kUm);
      } else {
        std::snprintf(label, sizeof(label), "%7.2f Hz", r);
      }
      printRow(label, c);
      return c;
    };
    double accepted = 0.0, played = 0.0, faulted = 0.0;  // the fastest accepted, played well; the slowest faulted
    const auto note = [&](double r, const Case& c) {
      if (!c.accepted) return;
      accepted = std::max(accepted, r);
      if (c.failed.empty()) {
        played = std::max(played, r);
      } else if (faulted == 0.0 || r < faulted) {
        faulted = r;
      }
    };
    bool refused = false;
    for (double r : rates) {
      const Case c = play(r);
      if (c.accepted) {
        note(r, c);
        continue;
      }
      refused = true;
      if (accepted == 0.0) break;
      std::string why_above = c.why_not;
      const double limit =
          fastestAccepted(sim, settings, raster(fast, r, sweep_lines, slow_mode), accepted, r, &why_above);
      note(limit, play(limit));
      std::printf("%-22s   (the fastest line rate the trajectory builder accepts; just above: %s)\n", "",
                  why_above.c_str());
      break;
    }
    if (!refused) std::printf("%-22s   (every rate listed was accepted)\n", "");
    // Accepted but faulted on the stage: the fastest rate that plays, by bisection on playing it (to 1 %).
    if (faulted > 0.0 && played > 0.0 && played < faulted) {
      double ok = played, bad = faulted;
      while (bad / ok > 1.01) {
        const double mid = std::sqrt(ok * bad);
        const Case c = imageRaster(sim, settings, raster(fast, mid, sweep_lines, slow_mode), pixels);
        (c.accepted && c.failed.empty() ? ok : bad) = mid;
      }
      play(ok);
      std::printf("%-22s   (the fastest line rate that played without a fault, to 1 %%; %.2f Hz faulted)\n", "", bad);
    }
    std::printf("\n");
  }
  return 0;
}
