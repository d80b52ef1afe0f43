#include "xystage_control/control/path_inversion.h"

#include <algorithm>
#include <cmath>
#include <complex>

#include <unsupported/Eigen/FFT>

namespace xystage_control {

std::size_t fastFftLength(std::size_t n) {
  for (std::size_t m = std::max<std::size_t>(n, 1);; ++m) {
    std::size_t r = m;
    for (std::size_t f : {2, 3, 5}) {
      while (r % f == 0) r /= f;
    }
    if (r == 1) return m;
  }
}

std::vector<double> invertPath(const InverseModel& model, const std::vector<double>& path, double ts,
                               const PathInversionSettings& s) {
  if (path.empty()) return {};
  const std::size_t n = path.size();
  const double first = path.front(), last = path.back();
  const std::size_t guard = static_cast<std::size_t>(std::ceil(s.guard / ts));
  const double return_time = std::max(0.05, std::abs(last - first) / s.return_speed);
  const std::size_t minimum_return = static_cast<std::size_t>(std::ceil(return_time / ts));
  const std::size_t m = fastFftLength(n + 2 * guard + minimum_return);
  const std::size_t ret = m - n - 2 * guard;
  // One period: path, rest at its end, quintic return, rest at its start (wrapping to before sample 0).
  std::vector<double> period(m);
  std::copy(path.begin(), path.end(), period.begin());
  for (std::size_t k = 0; k < guard; ++k) period[n + k] = last;
  for (std::size_t k = 0; k < ret; ++k) {
    const double u = static_cast<double>(k + 1) / (ret + 1);
    period[n + guard + k] = last + (first - last) * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
  }
  for (std::size_t k = 0; k < guard; ++k) period[n + guard + ret + k] = first;

  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, period);
  const double df = 1.0 / (m * ts);
  const double f_full = 0.8 * s.max_harmonic_frequency, f_max = s.max_harmonic_frequency;
  spectrum[0] /= model.dcGain();
  for (std::size_t k = 1; k <= m / 2; ++k) {
    const double f = k * df;
    double w = 0.0;
    if (f <= f_full) {
      w = 1.0;
    } else if (f < f_max) {
      w = 0.5 * (1.0 + std::cos(M_PI * (f - f_full) / (f_max - f_full)));
    }
    const std::complex<double> value = w > 0.0 ? spectrum[k] * (w / model.response(f)) : 0.0;
    spectrum[k] = value;
    if (m - k != k) spectrum[m - k] = std::conj(value);  // real input: Hermitian spectrum
  }
  std::vector<double> input;
  fft.inv(input, spectrum);
  input.resize(n);
  return input;
}

}  // namespace xystage_control
