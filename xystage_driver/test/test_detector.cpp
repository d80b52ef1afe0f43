// Tier-1 tests of the simulator's specimen and detector: the shapes' levels against their definitions, the
// detector's gain/offset, its first-order response against the closed form 1 - exp(-2 pi f t), its noise, its
// seeded repeatability, and every refusal naming its field.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include "xystage_driver/aux_inputs.h"
#include "xystage_driver/comedi_config.h"
#include "xystage_driver/detector.h"
#include "xystage_driver/driver_config.h"
#include "xystage_driver/specimen.h"
#include "xystage_params/config_error.h"

using namespace xystage_driver;

namespace {
constexpr double kTs = 5e-5;
constexpr double kLevelTol = 1e-12;

DetectorConfig gratingDetector() {
  DetectorConfig c;
  c.enabled = true;
  c.gain = 2.0;
  c.offset = 0.5;
  c.specimen.kind = "grating";
  c.specimen.contrast = 0.6;
  c.specimen.grating.pitch = 1.0e-6;
  c.specimen.grating.duty = 0.3;
  return c;
}

template <class F>
std::vector<std::string> refusedFields(F&& f) {
  try {
    f();
  } catch (const xystage_params::ConfigError& e) {
    return e.fields();
  }
  return {};
}
}  // namespace

TEST(Specimen, GratingMeanAndContrastThroughTheDetectorMatchTheDefinition) {
  // Given a 1 um grating (duty 0.3, contrast 0.6) read with gain 2 V and offset 0.5 V, no filter, no noise,
  Detector detector(gratingDetector(), kTs, 1);
  // When it is read across one period at 10000 evenly spaced positions,
  const int n = 10000;
  double sum = 0.0, high = -1e9, low = 1e9;
  for (int i = 0; i < n; ++i) {
    const double v = detector.read({(i + 0.5) * 1.0e-6 / n + 7.0e-6, 3.0e-6});
    sum += v;
    high = std::max(high, v), low = std::min(low, v);
  }
  // Then the levels are 2 (1 +- 0.6)/2 + 0.5, the mean the duty-weighted one, the Michelson contrast 0.6.
  EXPECT_NEAR(high, 2.0 * 0.8 + 0.5, kLevelTol);
  EXPECT_NEAR(low, 2.0 * 0.2 + 0.5, kLevelTol);
  EXPECT_NEAR(sum / n, 0.5 + 2.0 * (0.3 * 0.8 + 0.7 * 0.2), 1e-9);
  EXPECT_NEAR(((high - 0.5) - (low - 0.5)) / ((high - 0.5) + (low - 0.5)), 0.6, 1e-12);
  // At a known position: x = 7.1 um is 0.1 of a period into a line (bright), 7.5 um in a gap (dark).
  EXPECT_NEAR(detector.read({7.1e-6, 0.0}), 2.1, kLevelTol);
  EXPECT_NEAR(detector.read({7.5e-6, 0.0}), 0.9, kLevelTol);
}

TEST(Specimen, GratingAngleAndOriginMoveThePattern) {
  SpecimenConfig c;
  c.contrast = 1.0;
  c.grating.pitch = 2.0e-6;
  c.grating.angle = M_PI / 2.0;  // the grating vector along y: the field varies along y only
  c.origin = {0.0, 0.5e-6};
  const auto s = makeSpecimen(c);
  EXPECT_NEAR(s->at(0.0, 0.6e-6), 1.0, kLevelTol);    // 0.05 of a period past the origin: bright
  EXPECT_NEAR(s->at(33e-6, 0.6e-6), 1.0, kLevelTol);  // x does not matter
  EXPECT_NEAR(s->at(0.0, 0.4e-6), 0.0, kLevelTol);    // just before the origin: the previous period's gap
  EXPECT_NEAR(s->at(0.0, 1.6e-6), 0.0, kLevelTol);    // 0.55 of a period: gap
}

TEST(Specimen, CheckerboardAlternatesAlongBothAxes) {
  SpecimenConfig c;
  c.kind = "checkerboard";
  c.contrast = 0.5;
  c.checkerboard.square = 1.0e-6;
  const auto s = makeSpecimen(c);
  EXPECT_NEAR(s->at(0.5e-6, 0.5e-6), 0.75, kLevelTol);  // the square at the origin is bright
  EXPECT_NEAR(s->at(1.5e-6, 0.5e-6), 0.25, kLevelTol);
  EXPECT_NEAR(s->at(0.5e-6, 1.5e-6), 0.25, kLevelTol);
  EXPECT_NEAR(s->at(1.5e-6, 1.5e-6), 0.75, kLevelTol);
  EXPECT_NEAR(s->at(-0.5e-6, 0.5e-6), 0.25, kLevelTol);  // negative coordinates continue the pattern
}

TEST(Specimen, EmittersAreGaussianSpotsOnTheDarkLevel) {
  SpecimenConfig c;
  c.kind = "emitters";
  c.contrast = 0.8;
  c.origin = {1.0e-6, 0.0};
  c.emitters.positions = {10e-6, 10e-6, 20e-6, 10e-6};
  c.emitters.sigma = 0.2e-6;
  const auto s = makeSpecimen(c);
  EXPECT_NEAR(s->at(11e-6, 10e-6), 0.1 + 0.8, 1e-12);                            // a centre: dark + contrast
  EXPECT_NEAR(s->at(11e-6 + 0.2e-6, 10e-6), 0.1 + 0.8 * std::exp(-0.5), 1e-12);  // one sigma away
  EXPECT_NEAR(s->at(16e-6, 10e-6), 0.1, 1e-12);                                  // between them: dark
}

namespace {
/// A 16-bit grey PNG written with libpng's simplified API; returns its path.
std::string writePng(const std::vector<png_uint_16>& values, int width, int height) {
  const std::string path = "/tmp/xystage_test_specimen_" + std::to_string(::getpid()) + ".png";
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = width, image.height = height;
  image.format = PNG_FORMAT_LINEAR_Y;
  EXPECT_TRUE(png_image_write_to_file(&image, path.c_str(), 0, values.data(), 0, nullptr)) << image.message;
  return path;
}
}  // namespace

TEST(Specimen, ImageIsUprightWithItsPixelSizeAndDarkOutside) {
  // Given a 3 x 2 image (row 0 on top) of 100 nm pixels placed at (10 um, 20 um), contrast 0.5,
  const std::vector<png_uint_16> values{0, 32768, 65535, 65535, 0, 16384};
  SpecimenConfig c;
  c.kind = "image";
  c.contrast = 0.5;
  c.origin = {10e-6, 20e-6};
  c.image.file = writePng(values, 3, 2);
  c.image.pixel_size = 100e-9;
  const auto s = makeSpecimen(c);
  const double dark = 0.25;
  // Then the top row is at the higher y, columns run along x, values pass through unchanged (16 bit),
  EXPECT_NEAR(s->at(10.05e-6, 20.15e-6), dark, 1e-6);                            // top left: 0
  EXPECT_NEAR(s->at(10.15e-6, 20.15e-6), dark + 0.5 * 32768.0 / 65535.0, 1e-6);  // top middle
  EXPECT_NEAR(s->at(10.25e-6, 20.15e-6), dark + 0.5, 1e-6);                      // top right: 1
  EXPECT_NEAR(s->at(10.05e-6, 20.05e-6), dark + 0.5, 1e-6);                      // bottom left: 1
  EXPECT_NEAR(s->at(10.25e-6, 20.05e-6), dark + 0.5 * 16384.0 / 65535.0, 1e-6);  // bottom right
  // and outside it the dark level.
  EXPECT_NEAR(s->at(10.35e-6, 20.05e-6), dark, 1e-12);
  EXPECT_NEAR(s->at(9.99e-6, 20.05e-6), dark, 1e-12);
  EXPECT_NEAR(s->at(10.05e-6, 20.21e-6), dark, 1e-12);
  std::remove(c.image.file.c_str());
  // A file that is not there is refused naming the field.
  EXPECT_EQ(refusedFields([&] { makeSpecimen(c); }), std::vector<std::string>{"image.file"});
  c.image.pixel_size = 0.0;
  EXPECT_EQ(refusedFields([&] { c.validate(); }), std::vector<std::string>{"image.pixel_size"});
}

TEST(Specimen, EightBitImageValuesPassThroughWithoutGammaConversion) {
  const std::string path = "/tmp/xystage_test_specimen8_" + std::to_string(::getpid()) + ".png";
  const std::vector<png_byte> values{0, 64, 128, 255};
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = 4, image.height = 1;
  image.format = PNG_FORMAT_GRAY;
  ASSERT_TRUE(png_image_write_to_file(&image, path.c_str(), 0, values.data(), 0, nullptr)) << image.message;
  int width = 0, height = 0;
  const std::vector<float> grey = readGreyPng(path, &width, &height);
  std::remove(path.c_str());
  ASSERT_EQ(width, 4);
  ASSERT_EQ(height, 1);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(grey[i], values[i] / 255.0, 1e-7) << i;
}

TEST(Detector, StepOfTheFieldFollowsTheFirstOrderResponseExactlyAtTheSamplePeriod) {
  // Given a 1 kHz detector settled on a gap of the grating,
  DetectorConfig c = gratingDetector();
  c.bandwidth = 1.0e3;
  Detector detector(c, kTs, 1);
  const AxisArray dark{7.5e-6, 0.0}, bright{7.1e-6, 0.0};
  detector.reset(dark);
  const double low = 0.9, step = 1.2;
  const double a = std::exp(-2.0 * M_PI * 1.0e3 * kTs);
  EXPECT_NEAR(detector.pole(), a, 1e-15);
  // When the stage jumps onto a line, Then after one Ts the output has moved 1 - exp(-2 pi f Ts) of the step,
  EXPECT_NEAR(detector.read(bright), low + step * (1.0 - a), 1e-12);
  EXPECT_NEAR((detector.filtered() - low) / step, 1.0 - std::exp(-2.0 * M_PI * 1.0e3 * kTs), 1e-12);
  // and after n Ts 1 - exp(-2 pi f n Ts): the continuous first-order step response at the sample instants.
  for (int n = 2; n <= 40; ++n) {
    const double v = detector.read(bright);
    EXPECT_NEAR(v, low + step * (1.0 - std::exp(-2.0 * M_PI * 1.0e3 * n * kTs)), 1e-12) << n;
  }
}

TEST(Detector, NoiseHasTheConfiguredStandardDeviationAndRepeatsWithTheSeed) {
  DetectorConfig c = gratingDetector();
  c.noise_rms = 1.0e-3;
  c.bandwidth = 5.0e2;
  Detector a(c, kTs, 42), b(c, kTs, 42), other(c, kTs, 43);
  const AxisArray p{7.1e-6, 0.0};
  a.reset(p), b.reset(p), other.reset(p);
  const int n = 40000;
  double sum = 0.0, sum2 = 0.0;
  bool differs = false;
  for (int i = 0; i < n; ++i) {
    const double v = a.read(p);
    EXPECT_EQ(v, b.read(p));  // same seed: bit-identical
    differs = differs || other.read(p) != v;
    sum += v - 2.1, sum2 += (v - 2.1) * (v - 2.1);
  }
  const double mean = sum / n, std = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4.0 * 1e-3 / std::sqrt(n));  // the noise is added after the filter: white, unbiased
  EXPECT_NEAR(std, 1e-3, 0.02e-3);                    // 40000 draws: the estimate's std is 0.35 %
  EXPECT_TRUE(differs);
  // A reset repeats the sequence.
  Detector c2(c, kTs, 42);
  c2.reset(p);
  a.reset(p);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.read(p), c2.read(p));
}

TEST(Detector, OutputIsClampedToItsRange) {
  DetectorConfig c = gratingDetector();
  c.gain = 100.0;
  c.output_max = 5.0;
  Detector d(c, kTs, 1);
  EXPECT_NEAR(d.read({7.1e-6, 0.0}), 5.0, kLevelTol);
}

TEST(DetectorConfig, RefusalsNameTheField) {
  DetectorConfig c = gratingDetector();
  c.bandwidth = -1.0;
  EXPECT_EQ(refusedFields([&] { c.validate(); }), std::vector<std::string>{"bandwidth"});
  c = gratingDetector();
  c.noise_rms = NAN;
  EXPECT_EQ(refusedFields([&] { c.validate(); }), std::vector<std::string>{"noise_rms"});
  c = gratingDetector();
  c.specimen.grating.pitch = 0.0;
  EXPECT_EQ(refusedFields([&] { c.validate(); }), std::vector<std::string>{"specimen.grating.pitch"});
  c = gratingDetector();
  c.specimen.grating.duty = 1.0;
  EXPECT_EQ(refusedFields([&] { c.validate(); }), std::vector<std::string>{"specimen.grating.duty"});
  c = gratingDetector();
  c.specimen.contrast = 1.5;
  EXPECT_EQ(refusedFields([&] { c.validate(); }), std::vector<std::string>{"specimen.contrast"});
  c = gratingDetector();
  c.specimen.kind = "png";
  EXPECT_EQ(refusedFields([&] { c.validate(); }), std::vector<std::string>{"specimen.kind"});
  c = gratingDetector();
  c.specimen.kind = "emitters";
  c.specimen.emitters.positions = {1e-6, 2e-6, 3e-6};
  EXPECT_EQ(refusedFields([&] { c.validate(); }), std::vector<std::string>{"specimen.emitters.positions"});
  c.specimen.emitters.positions = {1e-6, 2e-6};
  c.specimen.emitters.sigma = 0.0;
  EXPECT_EQ(refusedFields([&] { c.validate(); }), std::vector<std::string>{"specimen.emitters.sigma"});
  c = gratingDetector();
  c.output_min = 1.0, c.output_max = 1.0;
  EXPECT_EQ(refusedFields([&] { c.validate(); }), (std::vector<std::string>{"output_max", "output_min"}));
}

namespace {
std::vector<AuxInputConfig> twoInputs() {
  AuxInputConfig a;
  a.name = "detector", a.channel = 2;
  AuxInputConfig b;
  b.name = "photodiode", b.channel = 3, b.unit = "W", b.scale = 1e-3;
  return {a, b};
}
}  // namespace

TEST(AuxInputs, RefusalsNameTheEntryAndField) {
  EXPECT_TRUE(refusedFields([] { validateAuxInputs(twoInputs()); }).empty());
  auto inputs = twoInputs();
  inputs[1].name = "detector";
  EXPECT_EQ(refusedFields([&] { validateAuxInputs(inputs); }),
            (std::vector<std::string>{"aux_inputs[0].name", "aux_inputs[1].name"}));
  inputs = twoInputs();
  inputs[1].scale = INFINITY;
  EXPECT_EQ(refusedFields([&] { validateAuxInputs(inputs); }), std::vector<std::string>{"aux_inputs[1].scale"});
  inputs[1].scale = 0.0;
  EXPECT_EQ(refusedFields([&] { validateAuxInputs(inputs); }), std::vector<std::string>{"aux_inputs[1].scale"});
  inputs = twoInputs();
  inputs[0].channel = -1;
  EXPECT_EQ(refusedFields([&] { validateAuxInputs(inputs); }), std::vector<std::string>{"aux_inputs[0].channel"});
  inputs = twoInputs();
  inputs[1].channel = 2;
  EXPECT_EQ(refusedFields([&] { validateAuxInputs(inputs); }),
            (std::vector<std::string>{"aux_inputs[0].channel", "aux_inputs[1].channel"}));
  inputs = twoInputs();
  inputs[0].unit = "";
  EXPECT_EQ(refusedFields([&] { validateAuxInputs(inputs); }), std::vector<std::string>{"aux_inputs[0].unit"});
  inputs = twoInputs();
  for (int k = 0; k < 3; ++k) {
    AuxInputConfig extra;
    extra.name = "extra" + std::to_string(k), extra.channel = 10 + k;
    inputs.push_back(extra);
  }
  EXPECT_EQ(refusedFields([&] { validateAuxInputs(inputs); }), std::vector<std::string>{"aux_inputs"});
}

TEST(AuxInputs, SimulatorSourcesAreCheckedAgainstTheDetector) {
  std::vector<AuxInputParams> p(1);
  p[0].input.name = "detector", p[0].input.channel = 2;
  EXPECT_EQ(refusedFields([&] { validateSimulatedAuxInputs(p, false); }),
            (std::vector<std::string>{"aux_inputs[0].source", "detector.enabled"}));
  EXPECT_TRUE(refusedFields([&] { validateSimulatedAuxInputs(p, true); }).empty());
  p[0].source = "laser";
  EXPECT_EQ(refusedFields([&] { validateSimulatedAuxInputs(p, true); }),
            std::vector<std::string>{"aux_inputs[0].source"});
  p[0].source = "ground";
  EXPECT_TRUE(refusedFields([&] { validateSimulatedAuxInputs(p, false); }).empty());
}

TEST(AuxInputs, ComediRefusesASensorChannel) {
  ComediConfig c;
  c.aux_inputs = twoInputs();
  EXPECT_TRUE(refusedFields([&] { c.validate(); }).empty());
  c.aux_inputs[1].channel = 1;  // the Y sensor's
  EXPECT_EQ(refusedFields([&] { c.validate(); }), (std::vector<std::string>{"aux_inputs[1].channel", "ai_channels"}));
}

TEST(AuxInputs, DriverConfigCopiesThemToBothBackendsAndNamesItsOwnKeys) {
  DriverConfig c;
  c.aux_inputs.resize(1);
  c.aux_inputs[0].input.name = "pd", c.aux_inputs[0].input.channel = 2;
  c.derive();
  ASSERT_EQ(c.simulator.aux_inputs.size(), 1u);
  ASSERT_EQ(c.comedi.aux_inputs.size(), 1u);
  EXPECT_EQ(c.comedi.aux_inputs[0].name, "pd");
  // The simulator without its detector: the driver-level names of both fields.
  EXPECT_EQ(refusedFields([&] { c.validate(); }),
            (std::vector<std::string>{"aux_inputs[0].source", "simulator.detector.enabled"}));
  c.simulator.detector.enabled = true;
  EXPECT_TRUE(refusedFields([&] { c.validate(); }).empty());
  // On the board, a sensor's channel is refused naming both keys.
  c.backend = "comedi";
  c.loop.pacing = Pacing::kRealtime;
  c.aux_inputs[0].input.channel = 0;
  c.derive();
  EXPECT_EQ(refusedFields([&] { c.validate(); }),
            (std::vector<std::string>{"aux_inputs[0].channel", "comedi.ai_channels"}));
}
