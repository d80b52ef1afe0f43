// Tier-1 tests of a scan goal's image: the plan checked against the built move (every refusal naming its field),
// and a MoveRecord forming the images from the samples of the move as the drain hands them over.
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "test_config.h"
#include "xystage_control/supervision/move_monitor.h"
#include "xystage_control/supervision/scan_imaging.h"
#include "xystage_control/trajectory/raster_trajectory.h"

using namespace xystage_control;
using namespace xystage_control::testing;

namespace {
const AxisArray kFrom{18e-6, 18e-6};
const std::vector<AuxInputLabel> kInputs{{"photodiode", "V"}, {"detector", "nA"}};

TrajectoryRequest raster(int fast = 1, double rate = 20.0, std::int64_t lines = 64) {
  return rasterRequest(fast, rate, lines, {13e-6, 14e-6}, {10e-6, 8e-6});
}

ImageGoal image(std::int64_t nx = 64, std::int64_t ny = 64) {
  ImageGoal g;
  g.input = "detector";
  g.pixels = {nx, ny};
  return g;
}

struct Planned {
  std::shared_ptr<PreparedTrajectory> move;
  std::optional<ImagePlan> plan;
  std::string why;
};

Planned plan(const TrajectoryRequest& r, const ImageGoal& g) {
  Planned p;
  std::string why;
  p.move = builder().build(r, kFrom, &why);
  EXPECT_TRUE(p.move) << why;
  if (p.move) p.plan = planImage(g, r, *p.move, kInputs, &p.why);
  return p;
}

/// The refusal of `g` on `r`: empty when it was planned.
std::string refusal(const TrajectoryRequest& r, const ImageGoal& g) {
  const Planned p = plan(r, g);
  EXPECT_FALSE(p.plan) << "planned, expected a refusal";
  return p.why;
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }
}  // namespace

TEST(ScanImagePlan, ARasterImagesItsRectangleFromTheNamedInputWithItsLines) {
  const Planned p = plan(raster(), image(64, 48));
  ASSERT_TRUE(p.plan) << p.why;
  const ImagePlan& i = *p.plan;
  EXPECT_EQ(i.request.aux_input, 1);
  EXPECT_EQ(i.input.unit, "nA");
  // x is the slow axis of this staircase: 64 lines 10 um / 63 apart, half a spacing more on each side.
  const double spacing = 10e-6 / 63;
  EXPECT_DOUBLE_EQ(i.request.grid.origin[0], 13e-6 - 0.5 * spacing);
  EXPECT_DOUBLE_EQ(i.request.grid.size[0], 10e-6 + spacing);
  EXPECT_EQ(i.request.grid.origin[1], 14e-6);
  EXPECT_EQ(i.request.grid.size[1], 8e-6);
  EXPECT_EQ(i.request.grid.pixels, (std::array<int, 2>{64, 48}));
  EXPECT_EQ(i.request.fast_axis, 1);
  EXPECT_EQ(i.request.binning, Binning::kMeasured);
  ASSERT_EQ(i.lines.line_first.size(), 64u);
  EXPECT_EQ(i.lines.line_first.front(), p.move->trace_starts.front());
  EXPECT_EQ(i.lines.retrace_first[10], p.move->retrace_starts[10]);
  EXPECT_EQ(i.lines.first, p.move->trace_starts.front());
  EXPECT_EQ(i.lines.end, p.move->properSamples() - p.move->trailing_samples);
}

TEST(ScanImagePlan, AGivenGridAndReferenceBinningAreKept) {
  ImageGoal g = image(32, 32);
  g.binning = 1;
  g.origin = {15e-6, 15e-6};
  g.size = {2e-6, 3e-6};
  const Planned p = plan(raster(), g);
  ASSERT_TRUE(p.plan) << p.why;
  EXPECT_EQ(p.plan->request.binning, Binning::kReference);
  EXPECT_EQ(p.plan->request.grid.origin, g.origin);
  EXPECT_EQ(p.plan->request.grid.size, g.size);
}

TEST(ScanImagePlan, NoImageAskedIsNoPlanAndNoRefusal) {
  const Planned p = plan(raster(), ImageGoal{});
  EXPECT_FALSE(p.plan);
  EXPECT_EQ(p.why, "");
}

TEST(ScanImagePlan, EveryBadRequestIsRefusedNamingItsField) {
  EXPECT_TRUE(has(refusal(raster(), image(0, 64)), "image_pixels[0] (along x) must be 1 .. 4096, got 0"));
  EXPECT_TRUE(has(refusal(raster(), image(64, -3)), "image_pixels[1]"));
  // 20 Hz lines: a trace is 500 samples of the fast axis (y).
  const std::string many = refusal(raster(1, 20.0), image(64, 600));
  EXPECT_TRUE(has(many, "image_pixels[1] (along y, the fast axis) must be at most the 500 samples of a trace, got 600"))
      << many;
  ImageGoal unknown = image();
  unknown.input = "camera";
  const std::string why = refusal(raster(), unknown);
  EXPECT_TRUE(has(why, "image_input 'camera' is not one of the driver's auxiliary inputs (photodiode, detector"))
      << why;
  ImageGoal binning = image();
  binning.binning = 7;
  EXPECT_TRUE(has(refusal(raster(), binning), "image_binning must be IMAGE_BINNING_MEASURED (0) or "
                                              "IMAGE_BINNING_REFERENCE (1), got 7"));
  ImageGoal size = image();
  size.size = {-1e-6, 1e-6};
  EXPECT_TRUE(has(refusal(raster(), size), "image_size[0] must be >= 0 m"));
  size.size = {NAN, 1e-6};
  EXPECT_TRUE(has(refusal(raster(), size), "image_size[0]"));
  size.size = {0.0, 1e-6};
  EXPECT_TRUE(has(refusal(raster(), size), "image_size[0] must be > 0 m when the other is given"));
  ImageGoal origin = image();
  origin.origin = {1e-6, INFINITY};
  EXPECT_TRUE(has(refusal(raster(), origin), "image_origin[1] must be finite"));
  origin.origin = {1e-6, 0.0};
  EXPECT_TRUE(has(refusal(raster(), origin), "image_origin is set but image_size is 0"));
  ImageGoal stray;
  stray.pixels = {64, 64};
  EXPECT_TRUE(has(refusal(raster(), stray), "image_pixels is set but image_input is empty"));
  EXPECT_TRUE(has(refusal(raster(1, 1.0, 8), image(2100, 2100)), "more than the 4194304 an image may have"));
  TrajectoryRequest sine;
  sine.type = static_cast<int>(Shape::kSine);
  sine.axes = kAxisMaskX;
  sine.offset = {18e-6, 18e-6};
  sine.amplitude = 1e-6;
  sine.frequency = 10.0;
  EXPECT_TRUE(has(refusal(sine, image()), "only RASTER and PATH goals form an image, this goal is SINE"));
  std::string no_inputs;
  const Planned p = plan(raster(), image());
  EXPECT_FALSE(planImage(image(), raster(), *p.move, {}, &no_inputs));
  EXPECT_TRUE(has(no_inputs, "(it has none;")) << no_inputs;
}

TEST(ScanImagePlan, APathImagesItsBoundingBoxAndMayNotHaveMorePixelsThanSamples) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kPath);
  r.axes = kAxisMaskX | kAxisMaskY;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  const int n = 4000;  // 0.2 s: a circle of radius 2 um around (18, 19) um
  for (int k = 0; k < n; ++k) {
    const double phi = 2.0 * M_PI * k / (n - 1);
    r.path_x.push_back(18e-6 + 2e-6 * std::sin(phi) * std::sin(0.5 * phi));
    r.path_y.push_back(19e-6 - 2e-6 * std::cos(phi) * std::sin(0.5 * phi));
  }
  const Planned p = plan(r, image(50, 50));
  ASSERT_TRUE(p.plan) << p.why;
  const auto& g = p.plan->request.grid;
  double lo[2] = {1, 1}, hi[2] = {-1, -1};
  for (int a = 0; a < 2; ++a) {
    for (double v : a == 0 ? r.path_x : r.path_y) lo[a] = std::min(lo[a], v), hi[a] = std::max(hi[a], v);
    EXPECT_NEAR(g.origin[a], lo[a], 1e-15);
    EXPECT_NEAR(g.size[a], hi[a] - lo[a], 1e-6 * (hi[a] - lo[a]) + 1e-15);
    EXPECT_GE(g.origin[a] + g.size[a], hi[a]);  // the maximum falls inside the last pixel
  }
  EXPECT_TRUE(p.plan->lines.line_first.empty());
  EXPECT_TRUE(has(refusal(r, image(70, 70)), "image_pixels: 70 x 70 pixels is more than the PATH's 4000 samples"));
}

TEST(ScanImageRecord, TheMoveRecordImagesTheScanSamplesTraceAndRetraceApart) {
  // A 64-line raster whose samples come back exactly on the reference, with the detector reading x + 2 y (in um):
  // every trace pixel is filled and holds the value of where its samples were.
  const TrajectoryRequest r = raster(1, 50.0, 64);
  const Planned p = plan(r, image(16, 32));
  ASSERT_TRUE(p.plan) << p.why;
  const PreparedTrajectory& m = *p.move;
  MoveRecord record(p.move, kTs);
  record.attachImager(std::make_unique<ScanImager>(p.plan->request, p.plan->lines));
  m.start_index.store(1000);
  for (std::size_t k = 0; k < m.totalSamples(); ++k) {
    xystage_driver::Sample s{};
    s.index = 1000 + k;
    for (int a = 0; a < 2; ++a) {
      s.reference[a] = k < m.approach_samples ? kFrom[a] : m.reference[a][k - m.approach_samples];
      s.position[a] = s.reference[a];
    }
    s.aux[1] = s.position[0] * 1e6 + 2.0 * s.position[1] * 1e6;
    s.aux[0] = -1.0;  // another input: never in the image
    record.consume(s, 0);
  }
  ASSERT_TRUE(record.done());
  const ScanImager& imager = *record.imager();
  EXPECT_TRUE(imager.complete());
  const ImageFigures f = imager.figures();
  EXPECT_DOUBLE_EQ(f.trace_filled, 1.0);
  EXPECT_GT(f.retrace_filled, 0.9);
  const auto& grid = imager.trace().grid();
  const auto pixel = grid.pixelSize();
  double worst = 0.0;
  for (int iy = 0; iy < 32; ++iy) {
    for (int ix = 0; ix < 16; ++ix) {
      const double cx = (grid.origin[0] + (ix + 0.5) * pixel[0]) * 1e6, cy = (grid.origin[1] + (iy + 0.5) * pixel[1]) * 1e6;
      worst = std::max(worst, std::abs(imager.trace().mean(ix, iy) - (cx + 2.0 * cy)));
    }
  }
  // A pixel's samples spread over it: the mean is within half a pixel of its centre on each axis (0.31 + 2 x 0.125).
  EXPECT_LT(worst, 0.5 * pixel[0] * 1e6 + 2.0 * 0.5 * pixel[1] * 1e6);
  EXPECT_GT(worst, 0.0);
  // The samples in a pixel: of the scan's, from the first trace to the end of the last retrace (none of the approach),
  // all but the one per line at the turnaround on the far edge of the fast axis (pixels are half-open).
  std::uint64_t binned = 0;
  for (const ScanImage* image : {&imager.trace(), &imager.retrace()})
    for (std::uint32_t c : image->counts()) binned += c;
  EXPECT_EQ(f.samples_used, binned);
  EXPECT_EQ(f.samples_used, p.plan->lines.end - p.plan->lines.first - 64);
}
