// The imaging core: pixels are the mean of their samples and empty ones are NaN, a raster's samples go to the trace
// or the retrace image by its line starts, binning by reference or by measured position, and the trace-retrace
// shift of a lagging scan is twice the lag, computed here from the scan's own arithmetic.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "xystage_control/imaging/scan_imager.h"

using xystage_control::Binning;
using xystage_control::ImageRequest;
using xystage_control::PixelGrid;
using xystage_control::ScanImage;
using xystage_control::ScanImager;
using xystage_control::ScanLines;
using xystage_driver::Sample;

namespace {
PixelGrid grid(double width, double height, int nx, int ny) {
  PixelGrid g;
  g.origin = {10e-6, 20e-6};
  g.size = {width, height};
  g.pixels = {nx, ny};
  return g;
}
}  // namespace

TEST(PixelGrid, RefusesBadFieldsByName) {
  PixelGrid g = grid(1e-6, 1e-6, 4, 4);
  g.pixels[1] = 0;
  EXPECT_THROW({
    try { g.validate(); } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("pixels[1]"), std::string::npos) << e.what();
      throw;
    }
  }, std::invalid_argument);
  g = grid(-1e-6, 1e-6, 4, 4);
  EXPECT_THROW(g.validate(), std::invalid_argument);
  g = grid(1e-6, 1e-6, 4, 4);
  g.origin[0] = std::nan("");
  EXPECT_THROW(g.validate(), std::invalid_argument);
}

TEST(ScanImage, PixelsAreTheMeanOfTheirSamplesAndEmptyOnesNaN) {
  ScanImage image(grid(4e-6, 2e-6, 4, 2));  // 1 um pixels from (10, 20) um
  image.add(10.5e-6, 20.5e-6, 1.0);
  image.add(10.9e-6, 20.1e-6, 3.0);
  image.add(13.5e-6, 21.5e-6, 7.0);
  image.add(14.5e-6, 20.5e-6, 100.0);        // outside
  image.add(std::nan(""), 20.5e-6, 100.0);   // no position
  image.add(11.5e-6, 20.5e-6, std::nan(""));  // no value
  EXPECT_EQ(image.count(0, 0), 2u);
  EXPECT_DOUBLE_EQ(image.mean(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(image.mean(3, 1), 7.0);
  EXPECT_TRUE(std::isnan(image.mean(1, 0)));
  EXPECT_DOUBLE_EQ(image.filledFraction(), 2.0 / 8.0);
  EXPECT_EQ(image.valueRange(), std::make_pair(2.0, 7.0));
  const std::vector<float> rows = image.rows();
  EXPECT_FLOAT_EQ(rows[1 * 4 + 3], 7.0f);
  EXPECT_TRUE(std::isnan(rows[1]));
  int first = -1, last = -1;
  ASSERT_TRUE(image.takeChangedRows(&first, &last));
  EXPECT_EQ(first, 0);
  EXPECT_EQ(last, 1);
  EXPECT_FALSE(image.takeChangedRows(&first, &last));
  image.add(12.5e-6, 21.5e-6, 1.0);
  ASSERT_TRUE(image.takeChangedRows(&first, &last));
  EXPECT_EQ(first, 1);
  EXPECT_EQ(last, 1);
}

namespace {
// A sinusoidal specimen along x, 1 um period, between 0 and 1.
double specimen(double x) { return 0.5 + 0.5 * std::sin(2.0 * M_PI * x / 1e-6); }

// An X-fast raster over 10 x 10 um at `per_line` samples per line (trace then retrace), the stage lagging its
// reference by `lag` against the direction of motion; the detector (aux input 2) reads the specimen where the stage is.
std::vector<Sample> xFastRaster(int lines, int per_line, double lag, ScanLines* scan) {
  std::vector<Sample> samples;
  scan->first = 500;
  for (int line = 0; line < lines; ++line) {
    scan->line_first.push_back(scan->first + line * per_line);
    scan->retrace_first.push_back(scan->first + line * per_line + per_line / 2);
    for (int k = 0; k < per_line; ++k) {
      const double phase = static_cast<double>(k) / per_line;
      const bool trace = phase < 0.5;
      Sample s;
      s.index = scan->first + line * per_line + k;
      s.reference = {10e-6 + 10e-6 * (trace ? 2.0 * phase : 2.0 - 2.0 * phase), 20e-6 + (line + 0.5) * 10e-6 / lines};
      s.position = {s.reference[0] - (trace ? lag : -lag), s.reference[1]};
      s.aux[2] = specimen(s.position[0]);
      samples.push_back(s);
    }
  }
  scan->end = scan->first + lines * per_line;
  return samples;
}
}  // namespace

TEST(ScanImager, ReferenceBinningShowsTwiceTheLagBetweenTraceAndRetraceAndMeasuredBinningNone) {
  ScanLines scan;
  const double lag = 60e-9;
  const std::vector<Sample> samples = xFastRaster(32, 4000, lag, &scan);
  ImageRequest request;
  request.grid = grid(10e-6, 10e-6, 200, 32);  // 50 nm pixels along the fast axis
  request.grid.origin = {10e-6, 20e-6};
  request.aux_input = 2;
  request.fast_axis = 0;
  for (Binning binning : {Binning::kReference, Binning::kMeasured}) {
    request.binning = binning;
    ScanImager imager(request, scan);
    imager.addSamples(samples.data(), samples.size() / 2);
    EXPECT_FALSE(imager.complete());
    imager.addSamples(samples.data() + samples.size() / 2, samples.size() - samples.size() / 2);
    EXPECT_TRUE(imager.complete());
    const auto f = imager.figures();
    // The samples in a pixel: all but those the lag or a turnaround puts beyond the grid's x edges.
    std::uint64_t binned = 0;
    for (const ScanImage* image : {&imager.trace(), &imager.retrace()})
      for (std::uint32_t c : image->counts()) binned += c;
    EXPECT_EQ(f.samples_used, binned);
    EXPECT_LT(f.samples_used, samples.size());
    EXPECT_GT(f.samples_used, 0.99 * samples.size());
    EXPECT_GT(f.trace_filled, 0.98);
    EXPECT_GT(f.retrace_filled, 0.98);
    EXPECT_NEAR(f.value_min, 0.0, 0.01);
    EXPECT_NEAR(f.value_max, 1.0, 0.01);
    // By reference the trace sees each feature `lag` further on, the retrace `lag` earlier: retrace - trace = -2 lag.
    const double expected = binning == Binning::kReference ? -2.0 * lag : 0.0;
    EXPECT_NEAR(f.trace_retrace_shift, expected, 5e-9) << (binning == Binning::kReference ? "reference" : "measured");
  }
}

TEST(ScanImager, SamplesGoToTheirLinesPartsAndTheApproachIsLeftOut) {
  ScanLines scan;
  scan.first = 100;
  scan.end = 130;
  scan.line_first = {110, 120};
  scan.retrace_first = {115, 125};
  ImageRequest request;
  request.grid = grid(1e-6, 1e-6, 1, 1);
  ScanImager imager(request, scan);
  std::vector<Sample> samples(40);
  for (int i = 0; i < 40; ++i) {
    samples[i].index = 95 + i;
    samples[i].position = {10.5e-6, 20.5e-6};
    samples[i].aux[0] = 1.0;
  }
  imager.addSamples(samples.data(), samples.size());
  EXPECT_EQ(imager.trace().count(0, 0), 10u);   // 110-114 and 120-124
  EXPECT_EQ(imager.retrace().count(0, 0), 10u);  // 115-119 and 125-129
  EXPECT_EQ(imager.figures().samples_used, 20u);
}

TEST(ScanImager, RefusesInconsistentLines) {
  ScanLines scan;
  scan.first = 0;
  scan.end = 100;
  scan.line_first = {0, 50};
  scan.retrace_first = {60, 70};  // line 0's retrace after line 1's start
  EXPECT_THROW(ScanImager(ImageRequest{}, scan), std::invalid_argument);
  scan.retrace_first = {25};
  EXPECT_THROW(ScanImager(ImageRequest{}, scan), std::invalid_argument);
  ImageRequest bad;
  bad.aux_input = 4;
  scan.retrace_first = {25, 75};
  EXPECT_THROW(ScanImager(bad, scan), std::invalid_argument);
}
