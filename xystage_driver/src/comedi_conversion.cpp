// Raw codes <-> volts (ComediChannelConverter), the axes' scaling and the range choice of the comedi backend.
#include <algorithm>
#include <cmath>

#include "xystage_driver/comedi_device.h"

namespace xystage_driver {

int chooseComediRange(const std::vector<comedi_range>& ranges, double low, double high) {
  int best = -1;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const comedi_range& r = ranges[i];
    if (r.unit != UNIT_volt || r.min > low || r.max < high) continue;
    if (best < 0 || (r.max - r.min) < (ranges[best].max - ranges[best].min)) best = static_cast<int>(i);
  }
  return best;
}

ComediChannelConverter::ComediChannelConverter(const comedi_range& range, lsampl_t maxdata)
    : range_(range), maxdata_(maxdata) {}

ComediChannelConverter::ComediChannelConverter(const comedi_range& range, lsampl_t maxdata,
                                               const comedi_polynomial_t& to_physical,
                                               const comedi_polynomial_t& from_physical)
    : range_(range),
      maxdata_(maxdata),
      calibrated_to_(true),
      calibrated_from_(true),
      to_physical_(to_physical),
      from_physical_(from_physical) {}

ComediChannelConverter ComediChannelConverter::input(const comedi_range& range, lsampl_t maxdata,
                                                     const comedi_polynomial_t& to) {
  ComediChannelConverter c(range, maxdata);
  c.calibrated_to_ = true;
  c.to_physical_ = to;
  return c;
}

ComediChannelConverter ComediChannelConverter::output(const comedi_range& range, lsampl_t maxdata,
                                                      const comedi_polynomial_t& from) {
  ComediChannelConverter c(range, maxdata);
  c.calibrated_from_ = true;
  c.from_physical_ = from;
  return c;
}

double ComediChannelConverter::toVolts(lsampl_t raw) const noexcept {
  if (calibrated_to_) return comedi_to_physical(raw, &to_physical_);
  comedi_range range = range_;  // comedi_to_phys takes a non-const pointer
  return comedi_to_phys(raw, &range, maxdata_);
}

lsampl_t ComediChannelConverter::fromVolts(double volts) const noexcept {
  if (!std::isfinite(volts)) volts = range_.min;
  volts = std::clamp(volts, range_.min, range_.max);
  if (calibrated_from_) {
    // The calibration polynomial may map the range edges slightly beyond the codes: clamp the code.
    const double code = std::round([&] {
      double x = volts - from_physical_.expansion_origin, term = 1.0, sum = 0.0;
      for (unsigned i = 0; i <= from_physical_.order; ++i) sum += from_physical_.coefficients[i] * term, term *= x;
      return sum;
    }());
    if (code <= 0.0) return 0;
    if (code >= static_cast<double>(maxdata_)) return maxdata_;
    return std::min(comedi_from_physical(volts, &from_physical_), maxdata_);
  }
  comedi_range range = range_;
  return comedi_from_phys(volts, &range, maxdata_);
}

double ComediAxisScaling::outputVolts(double command) const noexcept {
  const double v = calibration_.output_gain * command + calibration_.output_offset;
  if (!std::isfinite(v)) return voltage_min_;
  return std::clamp(v, voltage_min_, voltage_max_);
}

}  // namespace xystage_driver
