// Tier-2 test of imaging on the simulator in-process (SimulatedSession, every effect on, seed 1): a Y-fast raster over
// the detector's 1 um grating imaged by measured position and by reference, measured against the specimen itself
// (imaging_bench's acceptance case, ROS-free and independent of the Python figures the system test uses).
#include <cmath>

#include <gtest/gtest.h>

#include "xystage_control/imaging/image_quality.h"
#include "xystage_control/imaging/scan_imager.h"
#include "xystage_control/testing/simulated_session.h"
#include "xystage_control/trajectory/raster_trajectory.h"

using namespace xystage_control;
using xystage_driver::SimulatorConfig;

namespace {
constexpr double kPitch = 1e-6;            // m
constexpr double kPitchBar = 0.005;        // relative: the measured-position image's bar
constexpr double kRegistrationBar = 5e-9;  // m
constexpr double kSpeed = 10e-6 / 0.025;   // m/s: a 10 um trace in half a 20 Hz line (turnarounds inside)

SimulatorConfig withGrating(double bandwidth) {
  SimulatorConfig c;
  c.seed = 1;
  c.detector.enabled = true;
  c.detector.noise_rms = 1e-3;
  c.detector.bandwidth = bandwidth;
  c.detector.specimen.contrast = 0.8;
  c.detector.specimen.grating.pitch = kPitch;
  c.detector.specimen.grating.angle = M_PI / 2;  // varying along y, the fast axis
  c.detector.specimen.origin = {0.0, 2.5e-7};
  xystage_driver::AuxInputParams input;
  input.input.name = "detector";
  input.input.channel = 2;
  c.aux_inputs = {input};
  return c;
}

struct Figures {
  double pitch_error, registration, trace_retrace;
};

/// The 10 x 10 um, 256 x 256 image of a Y-fast 20 Hz raster, by `binning`, measured against the rendered specimen.
std::array<Figures, 2> imageBothWays(const SimulatorConfig& sim) {
  SimulatedSession session(sim, defaultGainSet(sim.nominal, sim.sample_period), TrajectorySettings());
  const TrajectoryRequest r = rasterRequest(1, 20.0, 256, {13e-6, 13e-6}, {10e-6, 10e-6});
  const auto o = session.move(r, true);
  EXPECT_TRUE(o.accepted) << o.why_not;
  EXPECT_EQ(o.result.outcome, MoveOutcome::kSucceeded);
  ScanLines lines;
  lines.line_first = o.result.line_first_index;
  lines.retrace_first = o.result.retrace_first_index;
  lines.first = lines.line_first.front();
  lines.end = o.result.trajectory_first_index + o.move->properSamples();
  ImageRequest image;
  image.grid.origin = r.raster_origin;
  image.grid.size = r.raster_size;
  image.grid.pixels = {256, 256};
  image.fast_axis = 1;
  const GridImage truth = renderSpecimen(*xystage_driver::makeSpecimen(sim.detector.specimen), image.grid);
  std::array<Figures, 2> out{};
  for (Binning binning : {Binning::kMeasured, Binning::kReference}) {
    image.binning = binning;
    ScanImager imager(image, lines);
    imager.addSamples(o.samples.data(), o.samples.size());
    const GridImage trace = GridImage::of(imager.trace());
    out[static_cast<int>(binning)] = {gratingPitch(trace, 1) / kPitch - 1.0, registrationShift(trace, truth, 1),
                                      imager.figures().trace_retrace_shift};
  }
  return out;
}
}  // namespace

TEST(ImagingOnSimulator, AGratingScannedYFastAt20HzMeetsThePitchAndRegistrationBarsByMeasuredPosition) {
  // Given the grating seen by a detector without a bandwidth limit (the stage's part only)
  const auto [measured, reference] = imageBothWays(withGrating(0.0));
  // Then by measured position the pitch is within 0.5 % and the registration within 5 nm
  EXPECT_LT(std::abs(measured.pitch_error), kPitchBar);
  EXPECT_LT(std::abs(measured.registration), kRegistrationBar);
  EXPECT_LT(std::abs(measured.trace_retrace), 10e-9);
  // And by reference the stage's lag shows: the grating reads over 1 % short, displaced by over 15 nm, and trace and
  // retrace apart by over 100 nm (about 2.9 %, 34 nm and 166 nm on this seed)
  EXPECT_LT(reference.pitch_error, -0.01);
  EXPECT_GT(reference.registration, 15e-9);
  EXPECT_GT(std::abs(reference.trace_retrace), 100e-9);
}

TEST(ImagingOnSimulator, AFirstOrderDetectorShiftsTheImageAlongTheScanInEitherBinning) {
  // Given the same scan seen by the shipped 2 kHz first-order detector (mean delay 1 / (2 pi f))
  constexpr double kBandwidth = 2e3;
  const auto unlimited = imageBothWays(withGrating(0.0));
  const auto lagging = imageBothWays(withGrating(kBandwidth));
  const double mean_lag = kSpeed / (2 * M_PI * kBandwidth);  // 31.8 nm
  for (int b = 0; b < 2; ++b) {
    // Then the trace image moves along the scan by a good part of the mean lag, in either binning
    const double moved = lagging[b].registration - unlimited[b].registration;
    EXPECT_GT(moved, 0.5 * mean_lag) << "binning " << b;
    EXPECT_LT(moved, 1.0 * mean_lag) << "binning " << b;
    // And the retrace the other way: trace and retrace part by twice that
    EXPECT_NEAR(unlimited[b].trace_retrace - lagging[b].trace_retrace, 2 * moved, 0.3 * moved) << "binning " << b;
  }
}
