// Image quality against the truth: the pitch of a grating of known period, a known shift recovered, empty pixels,
// the rendering of the driver's specimen on a grid, and bad input refused by name.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "xystage_control/imaging/image_quality.h"

using xystage_control::GridImage;
using xystage_control::PixelGrid;
using xystage_control::ScanImage;
using xystage_driver::LineGrating;
using xystage_driver::LineGratingConfig;

namespace {
constexpr double kPitchTolerance = 1e-4;    // relative
constexpr double kShiftTolerance = 1.0e-9;  // m
constexpr double kContrast = 0.8;

// The acceptance image's grid: 10 x 10 um from (13, 13) um, 256 x 256 pixels (39.06 nm).
PixelGrid acceptanceGrid() {
  PixelGrid g;
  g.origin = {13e-6, 13e-6};
  g.size = {10e-6, 10e-6};
  g.pixels = {256, 256};
  return g;
}

// A 1 um grating varying along `axis` (its lines across it), its pattern's origin `offset` m along that axis.
LineGrating grating(int axis, double offset, double pitch = 1e-6) {
  LineGratingConfig c;
  c.pitch = pitch;
  c.angle = axis == 0 ? 0.0 : M_PI / 2;
  std::array<double, 2> origin{0.0, 0.0};
  origin[axis] = offset;
  return LineGrating(c, origin, kContrast);
}

// A sinusoidal grating of period `pitch` along `axis`, sampled at the pixel centres.
GridImage sineGrating(const PixelGrid& g, int axis, double pitch) {
  GridImage image;
  image.grid = g;
  for (int iy = 0; iy < g.pixels[1]; ++iy) {
    for (int ix = 0; ix < g.pixels[0]; ++ix) {
      const double u = g.origin[axis] + ((axis == 0 ? ix : iy) + 0.5) * g.pixelSize()[axis];
      image.values.push_back(2.0 + std::sin(2 * M_PI * u / pitch + 0.3));
    }
  }
  return image;
}

// Runs `f`, expects std::invalid_argument whose message contains `field`.
template <typename F>
void expectRefusal(F f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(GratingPitch, ASineGratingOfKnownPeriodIsMeasuredWithin1e4) {
  // Given sinusoidal gratings of periods that are no whole fraction of the field, along x and along y
  for (int axis : {0, 1}) {
    for (double pitch : {0.987e-6, 1.3e-6, 0.42e-6}) {
      // When the pitch is measured
      const double measured = xystage_control::gratingPitch(sineGrating(acceptanceGrid(), axis, pitch), axis);
      // Then it is the period within 1e-4
      EXPECT_NEAR(measured / pitch, 1.0, kPitchTolerance) << "axis " << axis << ", pitch " << pitch;
    }
  }
}

TEST(GratingPitch, TheRenderedSpecimenGratingReadsItsPitch) {
  // Given the driver's sharp-edged 1 um grating rendered on the 256-pixel grid (an exact 10 periods)
  for (int axis : {0, 1}) {
    const GridImage truth = xystage_control::renderSpecimen(grating(axis, 2.5e-7), acceptanceGrid());
    // Then its pitch reads 1 um within 1e-4 (the harmonics do not pull the fundamental's peak)
    EXPECT_NEAR(xystage_control::gratingPitch(truth, axis) / 1e-6, 1.0, kPitchTolerance) << "axis " << axis;
  }
}

TEST(Registration, AKnownShiftOf37nmIsRecoveredWithin1nm) {
  const PixelGrid g = acceptanceGrid();
  for (int axis : {0, 1}) {
    // Given the grating rendered on the grid as the reference, and again with its pattern 37 nm further along the axis
    // (in other units: gain 3, offset 2)
    const GridImage reference = xystage_control::renderSpecimen(grating(axis, 2.5e-7), g);
    for (double shift : {37e-9, -37e-9, 5e-9, 0.0, 120e-9}) {
      GridImage image = xystage_control::renderSpecimen(grating(axis, 2.5e-7 + shift), g);
      for (double& v : image.values) v = 3.0 * v + 2.0;
      // When the image is registered against the reference
      const double measured = xystage_control::registrationShift(image, reference, axis);
      // Then the shift is recovered within 1 nm
      EXPECT_NEAR(measured, shift, kShiftTolerance) << "axis " << axis << ", shift " << shift;
    }
  }
}

TEST(Registration, APeriodicSpecimenIsRegisteredByTheShiftNearestZero) {
  // Given an image of the grating shifted by one pitch and 37 nm: indistinguishable from 37 nm
  const PixelGrid g = acceptanceGrid();
  const GridImage reference = xystage_control::renderSpecimen(grating(1, 2.5e-7), g);
  const GridImage image = xystage_control::renderSpecimen(grating(1, 2.5e-7 + 1e-6 + 37e-9), g);
  // Then the registration is the smallest displacement
  EXPECT_NEAR(xystage_control::registrationShift(image, reference, 1), 37e-9, kShiftTolerance);
  // And a shift of 300 nm sought within 100 nm finds no peak
  const GridImage far = xystage_control::renderSpecimen(grating(1, 2.5e-7 + 300e-9), g);
  EXPECT_TRUE(std::isnan(xystage_control::registrationShift(far, reference, 1, 100e-9)));
  EXPECT_NEAR(xystage_control::registrationShift(far, reference, 1), 300e-9, kShiftTolerance);
}

TEST(ImageQuality, EmptyPixelsAreLeftOutOfTheProfiles) {
  // Given the shifted grating with 20 % of its pixels empty (seeded), a whole row of the profile's axis empty too
  const PixelGrid g = acceptanceGrid();
  const GridImage reference = xystage_control::renderSpecimen(grating(1, 2.5e-7), g);
  GridImage image = xystage_control::renderSpecimen(grating(1, 2.5e-7 + 37e-9), g);
  std::mt19937_64 random(7);
  std::bernoulli_distribution empty(0.2);
  for (double& v : image.values) {
    if (empty(random)) v = std::nan("");
  }
  for (int ix = 0; ix < g.pixels[0]; ++ix) image.values[100 * g.pixels[0] + ix] = std::nan("");
  // Then the profile has NaN only in the empty row
  const std::vector<double> profile = xystage_control::profileAlong(image, 1);
  EXPECT_TRUE(std::isnan(profile[100]));
  EXPECT_TRUE(std::isfinite(profile[99]) && std::isfinite(profile[101]));
  // And the pitch and the shift come out as without them (the empty row as the mean: a small dent)
  EXPECT_NEAR(xystage_control::gratingPitch(image, 1) / 1e-6, 1.0, 1e-3);
  EXPECT_NEAR(xystage_control::registrationShift(image, reference, 1), 37e-9, kShiftTolerance);
}

TEST(ImageQuality, AScanImageIsReadWithItsEmptyPixelsNaN) {
  PixelGrid g;
  g.origin = {0.0, 0.0};
  g.size = {4e-6, 2e-6};
  g.pixels = {4, 2};
  ScanImage scan(g);
  scan.add(0.5e-6, 0.5e-6, 1.0);
  scan.add(0.6e-6, 0.4e-6, 3.0);
  scan.add(3.5e-6, 1.5e-6, 5.0);
  const GridImage image = GridImage::of(scan);
  EXPECT_NEAR(image.at(0, 0), 2.0, 1e-12);
  EXPECT_NEAR(image.at(3, 1), 5.0, 1e-12);
  EXPECT_TRUE(std::isnan(image.at(1, 0)));
}

TEST(RenderSpecimen, APixelIsTheMeanOfTheFieldOverIt) {
  // Given a grating along x whose edge (bright to its right, from the pattern's origin) cuts pixel 0 at a quarter
  PixelGrid g;
  g.origin = {0.0, 0.0};
  g.size = {4e-6, 1e-6};
  g.pixels = {4, 1};
  const GridImage image = xystage_control::renderSpecimen(grating(0, 0.25e-6, 4e-6), g);
  const double bright = 0.5 * (1 + kContrast), dark = 0.5 * (1 - kContrast);
  // Then that pixel is a quarter dark, three quarters bright; pixel 1 bright; pixel 2 (its edge at 2.25 um) a quarter
  EXPECT_NEAR(image.at(0, 0), 0.25 * dark + 0.75 * bright, 1e-12);
  EXPECT_NEAR(image.at(1, 0), bright, 1e-12);
  EXPECT_NEAR(image.at(2, 0), 0.25 * bright + 0.75 * dark, 1e-12);
  EXPECT_NEAR(image.at(3, 0), dark, 1e-12);
}

TEST(ImageQuality, BadInputIsRefusedNamingWhat) {
  const PixelGrid g = acceptanceGrid();
  const GridImage reference = xystage_control::renderSpecimen(grating(1, 2.5e-7), g);
  expectRefusal([&] { xystage_control::gratingPitch(reference, 2); }, "axis");
  expectRefusal([&] { xystage_control::registrationShift(reference, reference, -1); }, "axis");
  GridImage short_values = reference;
  short_values.values.pop_back();
  expectRefusal([&] { xystage_control::gratingPitch(short_values, 1); }, "values");
  PixelGrid other = g;
  other.origin[0] += 1e-7;
  GridImage moved = reference;
  moved.grid = other;
  expectRefusal([&] { xystage_control::registrationShift(moved, reference, 1); }, "one grid");
  GridImage uniform = reference;
  for (double& v : uniform.values) v = 0.4;
  expectRefusal([&] { xystage_control::registrationShift(reference, uniform, 1); }, "reference: no variation along y");
  expectRefusal([&] { xystage_control::gratingPitch(uniform, 1); }, "image: no variation along y");
  // A grating varying along y has no variation along x: no pitch there
  expectRefusal([&] { xystage_control::gratingPitch(reference, 0); }, "no variation along x");
  GridImage sparse = reference;
  for (std::size_t i = 0; i < sparse.values.size(); ++i) {
    if ((i / g.pixels[0]) > 2) sparse.values[i] = std::nan("");  // rows 0 .. 2 filled only
  }
  expectRefusal([&] { xystage_control::gratingPitch(sparse, 1); }, "3 filled rows");
  expectRefusal([&] { xystage_control::registrationShift(reference, reference, 1, -1e-9); }, "max_shift");
  expectRefusal([&] { xystage_control::renderSpecimen(grating(1, 0.0), g, 0); }, "supersample");
  PixelGrid no_pixels = g;
  no_pixels.pixels[0] = 0;
  expectRefusal([&] { xystage_control::renderSpecimen(grating(1, 0.0), no_pixels); }, "pixels[0]");
}
