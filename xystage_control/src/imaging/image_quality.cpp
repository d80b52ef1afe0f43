#include "xystage_control/imaging/image_quality.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <string>

namespace xystage_control {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kGolden = 0.6180339887498949;  // (sqrt(5) - 1) / 2
constexpr int kGoldenSteps = 60;                // brackets shrink to 1e-12 of their width
constexpr int kPitchGridPerBin = 16;            // the pitch's coarse search: 1/16 of a transform bin
constexpr double kStrongPeak = 0.8;             // registration: peaks within 80 % of the highest compete

const char* axisName(int axis) {
  return axis == 0 ? "x" : "y";
}

void checkAxis(int axis) {
  if (axis != 0 && axis != 1) throw std::invalid_argument("axis must be 0 (x) or 1 (y), got " + std::to_string(axis));
}

// The maximum of a function unimodal on [lo, hi], by golden-section search.
template <typename F>
double maximise(F f, double lo, double hi) {
  double a = hi - kGolden * (hi - lo), b = lo + kGolden * (hi - lo);
  double fa = f(a), fb = f(b);
  for (int i = 0; i < kGoldenSteps; ++i) {
    if (fa > fb) {
      hi = b, b = a, fb = fa;
      a = hi - kGolden * (hi - lo);
      fa = f(a);
    } else {
      lo = a, a = b, fa = fb;
      b = lo + kGolden * (hi - lo);
      fb = f(b);
    }
  }
  return 0.5 * (lo + hi);
}

// The profile along `axis` with its empty entries set to the mean of the filled ones, then mean removed and
// multiplied by a Hann window (numpy's hanning: zero at both ends). `what` names the image in errors.
std::vector<double> windowedProfile(const GridImage& image, int axis, const char* what) {
  std::vector<double> p = profileAlong(image, axis);
  double sum = 0.0;
  int filled = 0;
  for (double v : p) {
    if (std::isfinite(v)) sum += v, ++filled;
  }
  if (filled < 4) {
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(filled) + " filled " +
                                (axis == 0 ? "columns" : "rows") + ", at least 4 are needed");
  }
  const double mean = sum / filled;
  const std::size_t n = p.size();
  bool varies = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double hann = 0.5 - 0.5 * std::cos(2.0 * M_PI * static_cast<double>(i) / static_cast<double>(n - 1));
    p[i] = std::isfinite(p[i]) ? (p[i] - mean) * hann : 0.0;
    varies = varies || std::abs(p[i]) > 1e-12 * std::abs(mean) + std::numeric_limits<double>::min();
  }
  if (!varies) throw std::invalid_argument(std::string(what) + ": no variation along " + axisName(axis));
  return p;
}

// |sum_i q[i] exp(-2 pi i f i)|, f in cycles per sample.
double transformMagnitude(const std::vector<double>& q, double f) {
  const std::complex<double> step = std::polar(1.0, -2.0 * M_PI * f);
  std::complex<double> phasor(1.0, 0.0), sum(0.0, 0.0);
  for (double v : q) {
    sum += v * phasor;
    phasor *= step;
  }
  return std::abs(sum);
}

// The non-negative half (k = 0 .. N/2) of the N-point DFT of q zero-padded to N.
std::vector<std::complex<double>> halfSpectrum(const std::vector<double>& q, std::size_t N) {
  std::vector<std::complex<double>> out(N / 2 + 1);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const std::complex<double> step = std::polar(1.0, -2.0 * M_PI * static_cast<double>(k) / static_cast<double>(N));
    std::complex<double> phasor(1.0, 0.0), sum(0.0, 0.0);
    for (double v : q) {
      sum += v * phasor;
      phasor *= step;
    }
    out[k] = sum;
  }
  return out;
}

bool sameGrid(const PixelGrid& a, const PixelGrid& b) {
  if (a.pixels != b.pixels) return false;
  for (int i = 0; i < 2; ++i) {
    const double tolerance = 1e-9 * a.size[i] / a.pixels[i];
    if (std::abs(a.origin[i] - b.origin[i]) > tolerance || std::abs(a.size[i] - b.size[i]) > tolerance) return false;
  }
  return true;
}
}  // namespace

GridImage GridImage::of(const ScanImage& image) {
  GridImage g;
  g.grid = image.grid();
  g.values.resize(static_cast<std::size_t>(g.grid.pixels[0]) * g.grid.pixels[1]);
  for (int iy = 0; iy < g.grid.pixels[1]; ++iy) {
    for (int ix = 0; ix < g.grid.pixels[0]; ++ix) {
      g.values[static_cast<std::size_t>(iy) * g.grid.pixels[0] + ix] = image.mean(ix, iy);
    }
  }
  return g;
}

void GridImage::validate() const {
  grid.validate();
  const std::size_t expected = static_cast<std::size_t>(grid.pixels[0]) * grid.pixels[1];
  if (values.size() != expected) {
    throw std::invalid_argument("image: values has " + std::to_string(values.size()) + " entries, the grid " +
                                std::to_string(grid.pixels[0]) + " x " + std::to_string(grid.pixels[1]) + " = " +
                                std::to_string(expected));
  }
}

GridImage renderSpecimen(const xystage_driver::Specimen& specimen, const PixelGrid& grid, int supersample) {
  grid.validate();
  if (supersample < 1 || supersample > 64) {
    throw std::invalid_argument("supersample must be 1 .. 64, got " + std::to_string(supersample));
  }
  GridImage out;
  out.grid = grid;
  out.values.resize(static_cast<std::size_t>(grid.pixels[0]) * grid.pixels[1]);
  const auto pixel = grid.pixelSize();
  const double weight = 1.0 / (static_cast<double>(supersample) * supersample);
  for (int iy = 0; iy < grid.pixels[1]; ++iy) {
    for (int ix = 0; ix < grid.pixels[0]; ++ix) {
      double sum = 0.0;
      for (int sy = 0; sy < supersample; ++sy) {
        const double y = grid.origin[1] + (iy + (sy + 0.5) / supersample) * pixel[1];
        for (int sx = 0; sx < supersample; ++sx) {
          sum += specimen.at(grid.origin[0] + (ix + (sx + 0.5) / supersample) * pixel[0], y);
        }
      }
      out.values[static_cast<std::size_t>(iy) * grid.pixels[0] + ix] = sum * weight;
    }
  }
  return out;
}

std::vector<double> profileAlong(const GridImage& image, int axis) {
  checkAxis(axis);
  image.validate();
  const int n = image.grid.pixels[axis], across = image.grid.pixels[1 - axis];
  std::vector<double> p(n, kNaN);
  for (int i = 0; i < n; ++i) {
    double sum = 0.0;
    int count = 0;
    for (int j = 0; j < across; ++j) {
      const double v = axis == 0 ? image.at(i, j) : image.at(j, i);
      if (std::isfinite(v)) sum += v, ++count;
    }
    if (count > 0) p[i] = sum / count;
  }
  return p;
}

double gratingPitch(const GridImage& image, int axis) {
  checkAxis(axis);
  const std::vector<double> q = windowedProfile(image, axis, "image");
  const double n = static_cast<double>(q.size());
  // Coarse: the magnitude on a grid of 1/16 bin from 2 periods per field to the Nyquist frequency.
  const double step = 1.0 / (kPitchGridPerBin * n), lowest = 2.0 / n;
  double best_f = lowest, best = -1.0;
  for (double f = lowest; f <= 0.5; f += step) {
    const double m = transformMagnitude(q, f);
    if (m > best) best = m, best_f = f;
  }
  const double f = maximise([&](double v) { return transformMagnitude(q, v); }, std::max(lowest, best_f - step),
                            std::min(0.5, best_f + step));
  return image.grid.pixelSize()[axis] / f;
}

double registrationShift(const GridImage& image, const GridImage& reference, int axis, double max_shift) {
  checkAxis(axis);
  image.validate();
  reference.validate();
  if (!sameGrid(image.grid, reference.grid)) {
    throw std::invalid_argument("image and reference must share one grid (origin, size, pixels)");
  }
  const double pixel = image.grid.pixelSize()[axis];
  if (!(std::isfinite(max_shift) && max_shift >= 0.0)) {
    throw std::invalid_argument("max_shift must be >= 0 (m; 0: a quarter of the field), got " +
                                std::to_string(max_shift));
  }
  const std::vector<double> r = windowedProfile(reference, axis, "reference");
  const std::vector<double> a = windowedProfile(image, axis, "image");
  const int n = static_cast<int>(a.size());
  const int max_lag =
      std::max(1, std::min(n - 1, max_shift > 0.0 ? static_cast<int>(std::floor(max_shift / pixel)) : n / 4));
  // Cross-spectrum of the zero-padded profiles (a linear correlation), weighted by cos^2(pi f); its Nyquist term is
  // weighted 0, so the correlation at a continuous lag is the real trigonometric sum below.
  const std::size_t N = 2 * static_cast<std::size_t>(n);
  const auto A = halfSpectrum(a, N), R = halfSpectrum(r, N);
  std::vector<std::complex<double>> C(N / 2);
  for (std::size_t k = 0; k < C.size(); ++k) {
    const double c = std::cos(M_PI * static_cast<double>(k) / static_cast<double>(N));
    C[k] = A[k] * std::conj(R[k]) * (c * c);
  }
  // sum_i a[i + lag] r[i], band-limited to the weighted spectrum.
  const auto correlation = [&](double lag) {
    double sum = C[0].real();
    for (std::size_t k = 1; k < C.size(); ++k) {
      sum += 2.0 * (C[k] * std::polar(1.0, 2.0 * M_PI * static_cast<double>(k) * lag / static_cast<double>(N))).real();
    }
    return sum;
  };
  std::vector<double> c(2 * max_lag + 3);  // lags -max_lag - 1 .. max_lag + 1 (neighbours of the range's ends)
  for (int lag = -max_lag - 1; lag <= max_lag + 1; ++lag) c[lag + max_lag + 1] = correlation(lag);
  const double highest = *std::max_element(c.begin() + 1, c.end() - 1);
  int nearest = 0;
  bool found = false;
  for (int lag = -max_lag; lag <= max_lag; ++lag) {
    const double v = c[lag + max_lag + 1];
    const bool peak = v >= c[lag + max_lag] && v >= c[lag + max_lag + 2] && v > 0.0 && v >= kStrongPeak * highest;
    if (peak && (!found || std::abs(lag) < std::abs(nearest))) nearest = lag, found = true;
  }
  if (!found) return kNaN;
  return maximise(correlation, nearest - 1.0, nearest + 1.0) * pixel;
}

}  // namespace xystage_control
