#include "fake_board.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace fake_comedi {
namespace {

// AI error of the board (per range, all channels): v = offset + gain * lsb * x + cubic * x^3, x = code - mid.
struct AiError {
  double gain, offset, cubic;
};
constexpr AiError kAiError{1.0012, 3.5e-3, 1.4e-17};  // 0.12 % gain, 3.5 mV offset, 0.5 mV bow at full scale
// AO error per channel: v = offset + gain * lsb * (code - mid).
struct AoError {
  double gain, offset;
};
constexpr AoError kAoError[2] = {{0.9991, -2.1e-3}, {1.0006, 1.4e-3}};

double lsb(const comedi_range& r) {
  return (r.max - r.min) / kMaxdata16;
}

// The AI transfer of one range in "code offset from mid-scale" x: volts(x).
double aiVoltsOfX(const comedi_range& r, double x) {
  const double scale = (r.max - r.min) / 20.0;  // the error scales with the range
  return kAiError.offset * scale + kAiError.gain * lsb(r) * x + kAiError.cubic * scale * x * x * x;
}

comedi_polynomial_t* newPolynomial(unsigned order, double origin, std::initializer_list<double> coefficients) {
  auto* p = static_cast<comedi_polynomial_t*>(std::calloc(1, sizeof(comedi_polynomial_t)));
  p->order = order;
  p->expansion_origin = origin;
  unsigned i = 0;
  for (double c : coefficients) p->coefficients[i++] = c;
  return p;
}

unsigned* newList(std::initializer_list<unsigned> values) {
  auto* list = static_cast<unsigned*>(std::calloc(values.size(), sizeof(unsigned)));
  std::copy(values.begin(), values.end(), list);
  return list;
}

}  // namespace

int subdeviceType(unsigned s) {
  switch (s) {
    case kAi: return COMEDI_SUBD_AI;
    case kAo: return COMEDI_SUBD_AO;
    case kDio: return COMEDI_SUBD_DIO;
    case kCalib: return COMEDI_SUBD_CALIB;
    case kMemory: return COMEDI_SUBD_MEMORY;
    case kPfi: return COMEDI_SUBD_DIO;
    case kCounter0:
    case kCounter1: return COMEDI_SUBD_COUNTER;
    case kUnused3: return COMEDI_SUBD_UNUSED;
    default: return -1;
  }
}

int subdeviceFlags(unsigned s) {
  switch (s) {
    case kAi: return SDF_READABLE | SDF_DIFF | SDF_GROUND | SDF_COMMON | SDF_OTHER | SDF_SOFT_CALIBRATED | SDF_CMD | SDF_CMD_READ;
    case kAo: return SDF_WRITABLE | SDF_GROUND | SDF_SOFT_CALIBRATED | SDF_CMD;
    case kDio:
    case kPfi: return SDF_READABLE | SDF_WRITABLE;
    case kCalib:
    case kMemory: return SDF_READABLE | SDF_WRITABLE | SDF_INTERNAL;
    case kCounter0:
    case kCounter1: return SDF_READABLE | SDF_WRITABLE;
    default: return 0;
  }
}

int channelCount(unsigned s) {
  switch (s) {
    case kAi: return 16;
    case kAo: return 2;
    case kDio: return 24;
    case kPfi: return 16;
    case kCalib: return 16;
    case kMemory: return 1024;
    case kCounter0:
    case kCounter1: return 3;
    case kUnused3: return 0;
    default: return -1;
  }
}

lsampl_t maxdata(unsigned s) {
  switch (s) {
    case kAi:
    case kAo: return kMaxdata16;
    case kDio:
    case kPfi: return 1;
    case kCalib:
    case kMemory: return 255;
    case kCounter0:
    case kCounter1: return 0xffffffffu;
    default: return 0;
  }
}

const std::vector<comedi_range>& rangeTable(unsigned s, bool wrong_ai_table) {
  static const std::vector<comedi_range> ai{
      {-10.0, 10.0, UNIT_volt}, {-5.0, 5.0, UNIT_volt}, {-1.0, 1.0, UNIT_volt}, {-0.2, 0.2, UNIT_volt}};
  static const std::vector<comedi_range> ai_wrong{{-1.0, 1.0, UNIT_volt}, {-0.2, 0.2, UNIT_volt}};
  // ni_pcimio's 622x AO: +-10 V, and the external reference (a "range" in units of the reference, RF_EXTERNAL).
  static const std::vector<comedi_range> ao{{-10.0, 10.0, UNIT_volt}, {-1.0, 1.0, RF_EXTERNAL | UNIT_none}};
  static const std::vector<comedi_range> digital{{0.0, 5.0, UNIT_volt}};
  static const std::vector<comedi_range> none{{0.0, 1.0, UNIT_none}};
  if (s == kAi) return wrong_ai_table ? ai_wrong : ai;
  if (s == kAo) return ao;
  if (s == kDio || s == kPfi) return digital;
  return none;
}

lsampl_t aiCode(double volts, unsigned range, bool wrong_ai_table) {
  const auto& table = rangeTable(kAi, wrong_ai_table);
  if (range >= table.size() || !std::isfinite(volts)) return 0;
  const comedi_range& r = table[range];
  // Invert volts(x) with Newton steps from the linear guess (the cubic term is tiny and monotonic).
  double x = (volts - aiVoltsOfX(r, 0.0)) / (kAiError.gain * lsb(r));
  const double scale = (r.max - r.min) / 20.0;
  for (int i = 0; i < 3; ++i) {
    const double slope = kAiError.gain * lsb(r) + 3.0 * kAiError.cubic * scale * x * x;
    x -= (aiVoltsOfX(r, x) - volts) / slope;
  }
  const double code = std::round(x + kMidCode);
  return static_cast<lsampl_t>(std::clamp(code, 0.0, static_cast<double>(kMaxdata16)));
}

double aoVolts(lsampl_t code, unsigned channel, unsigned range) {
  const comedi_range& r = rangeTable(kAo, false)[std::min<unsigned>(range, 1)];
  const AoError& e = kAoError[std::min<unsigned>(channel, 1)];
  const double reference = (r.unit & RF_EXTERNAL) ? 0.0 : 1.0;  // nothing wired to the external reference
  return reference * (e.offset + e.gain * lsb(r) * (static_cast<double>(code) - kMidCode));
}

comedi_calibration_t* makeCalibration() {
  auto* cal = static_cast<comedi_calibration_t*>(std::calloc(1, sizeof(comedi_calibration_t)));
  cal->driver_name = strdup("ni_pcimio");
  cal->board_name = strdup("pci-6221");
  const auto& ai = rangeTable(kAi, false);
  cal->num_settings = static_cast<unsigned>(ai.size()) + 2;
  cal->settings = static_cast<comedi_calibration_setting_t*>(
      std::calloc(cal->num_settings, sizeof(comedi_calibration_setting_t)));
  unsigned n = 0;
  for (unsigned range = 0; range < ai.size(); ++range, ++n) {
    comedi_calibration_setting_t& s = cal->settings[n];
    const comedi_range& r = ai[range];
    const double scale = (r.max - r.min) / 20.0;
    s.subdevice = kAi;
    s.channels = newList({0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15});
    s.num_channels = 16;
    s.ranges = newList({range});
    s.num_ranges = 1;
    s.soft_calibration.to_phys = newPolynomial(
        3, kMidCode, {kAiError.offset * scale, kAiError.gain * lsb(r), 0.0, kAiError.cubic * scale});
  }
  for (unsigned channel = 0; channel < 2; ++channel, ++n) {
    comedi_calibration_setting_t& s = cal->settings[n];
    const comedi_range& r = rangeTable(kAo, false)[0];
    const AoError& e = kAoError[channel];
    const double slope = e.gain * lsb(r);  // V per code
    s.subdevice = kAo;
    s.channels = newList({channel});
    s.num_channels = 1;
    s.ranges = newList({0});
    s.num_ranges = 1;
    s.soft_calibration.from_phys = newPolynomial(1, 0.0, {kMidCode - e.offset / slope, 1.0 / slope});
    s.soft_calibration.to_phys = newPolynomial(1, kMidCode, {e.offset, slope});
  }
  return cal;
}

void freeCalibration(comedi_calibration_t* cal) {
  if (cal == nullptr) return;
  for (unsigned i = 0; i < cal->num_settings; ++i) {
    comedi_calibration_setting_t& s = cal->settings[i];
    std::free(s.channels);
    std::free(s.ranges);
    std::free(s.caldacs);
    std::free(s.soft_calibration.to_phys);
    std::free(s.soft_calibration.from_phys);
  }
  std::free(cal->settings);
  std::free(cal->driver_name);
  std::free(cal->board_name);
  std::free(cal);
}

}  // namespace fake_comedi
