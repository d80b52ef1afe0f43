#include "xystage_control/imaging/scan_image.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace xystage_control {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void refuse(const std::string& field, const std::string& rule, double got) {
  std::ostringstream m;
  m << "image grid: " << field << " must be " << rule << ", got " << got;
  throw std::invalid_argument(m.str());
}
}  // namespace

void PixelGrid::validate() const {
  for (int a = 0; a < 2; ++a) {
    const std::string i = "[" + std::to_string(a) + "]";
    if (!std::isfinite(origin[a])) refuse("origin" + i, "finite (m)", origin[a]);
    if (!(std::isfinite(size[a]) && size[a] > 0.0)) refuse("size" + i, "positive (m)", size[a]);
    if (pixels[a] < 1 || pixels[a] > kMaxPixels) refuse("pixels" + i, "1 .. " + std::to_string(kMaxPixels), pixels[a]);
  }
}

bool PixelGrid::pixelOf(double x, double y, int* ix, int* iy) const noexcept {
  const double fx = std::floor((x - origin[0]) / size[0] * pixels[0]);
  const double fy = std::floor((y - origin[1]) / size[1] * pixels[1]);
  if (!(fx >= 0.0 && fx < pixels[0] && fy >= 0.0 && fy < pixels[1])) return false;  // NaN fails too
  *ix = static_cast<int>(fx);
  *iy = static_cast<int>(fy);
  return true;
}

ScanImage::ScanImage(const PixelGrid& grid) : grid_((grid.validate(), grid)) {
  const std::size_t n = static_cast<std::size_t>(grid_.pixels[0]) * grid_.pixels[1];
  sums_.assign(n, 0.0);
  counts_.assign(n, 0u);
}

bool ScanImage::add(double x, double y, double value) noexcept {
  int ix = 0, iy = 0;
  if (!std::isfinite(value) || !grid_.pixelOf(x, y, &ix, &iy)) return false;
  sums_[index(ix, iy)] += value;
  ++counts_[index(ix, iy)];
  changed_first_ = changed_first_ < 0 ? iy : std::min(changed_first_, iy);
  changed_last_ = std::max(changed_last_, iy);
  return true;
}

double ScanImage::mean(int ix, int iy) const {
  const std::size_t i = index(ix, iy);
  return counts_[i] > 0 ? sums_[i] / counts_[i] : kNaN;
}

double ScanImage::filledFraction() const noexcept {
  const auto filled = std::count_if(counts_.begin(), counts_.end(), [](std::uint32_t c) { return c > 0; });
  return static_cast<double>(filled) / static_cast<double>(counts_.size());
}

std::pair<double, double> ScanImage::valueRange() const {
  double lo = kNaN, hi = kNaN;
  for (std::size_t i = 0; i < counts_.size(); ++i) {
    if (counts_[i] == 0) continue;
    const double m = sums_[i] / counts_[i];
    lo = std::isnan(lo) ? m : std::min(lo, m);
    hi = std::isnan(hi) ? m : std::max(hi, m);
  }
  return {lo, hi};
}

std::vector<float> ScanImage::rows() const {
  std::vector<float> out(counts_.size());
  for (std::size_t i = 0; i < counts_.size(); ++i) {
    out[i] = counts_[i] > 0 ? static_cast<float>(sums_[i] / counts_[i]) : std::numeric_limits<float>::quiet_NaN();
  }
  return out;
}

bool ScanImage::takeChangedRows(int* first, int* last) noexcept {
  if (changed_first_ < 0) return false;
  *first = changed_first_;
  *last = changed_last_;
  changed_first_ = changed_last_ = -1;
  return true;
}

namespace {
// The profile of line `line` across which the fast axis runs: along x (a row) or along y (a column).
std::vector<double> profile(const ScanImage& image, int fast_axis, int line) {
  const int n = image.grid().pixels[fast_axis];
  std::vector<double> p(n);
  for (int k = 0; k < n; ++k) p[k] = fast_axis == 0 ? image.mean(k, line) : image.mean(line, k);
  return p;
}

// Sub-pixel lag (pixels) of b against a at the correlation peak, NaN without one.
double peakLag(const std::vector<double>& a, const std::vector<double>& b, int max_lag) {
  const int n = static_cast<int>(a.size());
  auto centred = [&](const std::vector<double>& v, std::vector<double>* out) {
    double sum = 0.0;
    int count = 0;
    for (double x : v) {
      if (std::isfinite(x)) sum += x, ++count;
    }
    if (count < n / 2) return false;
    const double mean = sum / count;
    out->resize(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) (*out)[i] = std::isfinite(v[i]) ? v[i] - mean : 0.0;
    return true;
  };
  std::vector<double> ca, cb;
  if (!centred(a, &ca) || !centred(b, &cb)) return kNaN;
  std::vector<double> c(2 * max_lag + 1, 0.0);
  for (int lag = -max_lag; lag <= max_lag; ++lag) {
    double s = 0.0;
    for (int i = std::max(0, -lag); i < std::min(n, n - lag); ++i) s += ca[i] * cb[i + lag];
    c[lag + max_lag] = s;
  }
  const int k = static_cast<int>(std::max_element(c.begin(), c.end()) - c.begin());
  if (k == 0 || k == 2 * max_lag || c[k] <= 0.0) return kNaN;  // no interior peak
  const double denominator = c[k - 1] - 2.0 * c[k] + c[k + 1];
  const double offset = denominator < 0.0 ? 0.5 * (c[k - 1] - c[k + 1]) / denominator : 0.0;
  return (k - max_lag) + offset;
}
}  // namespace

double traceRetraceShift(const ScanImage& trace, const ScanImage& retrace, int fast_axis, int max_shift_pixels) {
  if (fast_axis != 0 && fast_axis != 1) throw std::invalid_argument("fast_axis must be 0 (x) or 1 (y)");
  const PixelGrid& g = trace.grid();
  if (g.pixels != retrace.grid().pixels) throw std::invalid_argument("trace and retrace must share one grid");
  const int lines = g.pixels[1 - fast_axis];
  const int max_lag = std::max(1, std::min(max_shift_pixels, g.pixels[fast_axis] / 4));
  std::vector<double> lags;
  for (int line = 0; line < lines; ++line) {
    const double lag = peakLag(profile(trace, fast_axis, line), profile(retrace, fast_axis, line), max_lag);
    if (std::isfinite(lag)) lags.push_back(lag);
  }
  if (lags.empty()) return kNaN;
  std::nth_element(lags.begin(), lags.begin() + lags.size() / 2, lags.end());
  // A feature at pixel i of the trace sits at pixel i + lag of the retrace.
  return lags[lags.size() / 2] * g.pixelSize()[fast_axis];
}

}  // namespace xystage_control
