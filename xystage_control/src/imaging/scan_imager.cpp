#include "xystage_control/imaging/scan_imager.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

namespace xystage_control {

void ImageRequest::validate() const {
  grid.validate();
  if (aux_input < 0 || aux_input >= xystage_driver::kAuxInputCount) {
    throw std::invalid_argument("image: aux_input must be 0 .. " + std::to_string(xystage_driver::kAuxInputCount - 1) +
                                ", got " + std::to_string(aux_input));
  }
  if (fast_axis != 0 && fast_axis != 1) {
    throw std::invalid_argument("image: fast_axis must be 0 (x) or 1 (y), got " + std::to_string(fast_axis));
  }
}

namespace {
const ScanLines& checked(const ScanLines& lines) {
  if (lines.end <= lines.first) throw std::invalid_argument("image: the scan has no sample (end <= first)");
  if (lines.line_first.size() != lines.retrace_first.size()) {
    throw std::invalid_argument("image: one retrace start per line start is needed");
  }
  for (std::size_t k = 0; k < lines.line_first.size(); ++k) {
    const bool ordered = lines.line_first[k] <= lines.retrace_first[k] &&
                         (k + 1 == lines.line_first.size() || lines.retrace_first[k] <= lines.line_first[k + 1]);
    if (!ordered) throw std::invalid_argument("image: line " + std::to_string(k) + "'s starts are out of order");
  }
  return lines;
}
}  // namespace

ScanImager::ScanImager(const ImageRequest& request, const ScanLines& lines)
    : request_((request.validate(), request)),
      lines_(checked(lines)),
      trace_(request.grid),
      retrace_(request.grid),
      next_index_(lines.first) {}

bool ScanImager::inRetrace(std::uint64_t index) noexcept {
  const auto& starts = lines_.line_first;
  if (starts.empty()) return false;
  while (line_ + 1 < starts.size() && index >= starts[line_ + 1]) ++line_;
  return index >= lines_.retrace_first[line_];
}

void ScanImager::addSamples(const xystage_driver::Sample* samples, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) add(samples[i].index, samples[i]);
}

void ScanImager::add(std::uint64_t index, const xystage_driver::Sample& s) {
  if (index < lines_.first || index >= lines_.end) return;
  if (!lines_.line_first.empty() && index < lines_.line_first.front()) return;  // the approach to line 0
  const auto& at = request_.binning == Binning::kMeasured ? s.position : s.reference;
  ScanImage& image = inRetrace(index) ? retrace_ : trace_;
  used_ += image.add(at[0], at[1], s.aux[request_.aux_input]);
  next_index_ = std::max(next_index_, index + 1);
}

ImageFigures ScanImager::figures() const {
  ImageFigures f;
  f.trace_filled = trace_.filledFraction();
  f.retrace_filled = retrace_.filledFraction();
  std::tie(f.value_min, f.value_max) = trace_.valueRange();
  f.trace_retrace_shift = f.retrace_filled > 0.0 ? traceRetraceShift(trace_, retrace_, request_.fast_axis)
                                                 : std::nan("");
  f.samples_used = used_;
  return f;
}

}  // namespace xystage_control
