// The fake NI-6221 as numbers (test tree only): subdevices, range tables, channel counts and the "true"
// converter transfer functions with a small, known gain/offset/nonlinearity error that the fake's soft
// calibration (the polynomials a comedi_soft_calibrate run would have written) corrects. No comedilib
// calls, no I/O: fake_comedi.cpp puts the C ABI around it.
#pragma once

#include <comedilib.h>

#include <cstdint>
#include <vector>

namespace fake_comedi {

/// Subdevices as ni_pcimio lists them for an M-series 622x (the ones the fake answers for).
enum Subdevice : unsigned {
  kAi = 0,       ///< 16 channels, 16 bit, +-10/+-5/+-1/+-0.2 V, soft-calibrated
  kAo = 1,       ///< 2 channels, 16 bit, +-10 V and external reference, soft-calibrated
  kDio = 2,      ///< 24 lines (port 0)
  kUnused3 = 3,  ///< the 8255 of E-series boards: unused on M series
  kCalib = 4,    ///< calibration DACs
  kMemory = 5,   ///< EEPROM
  kPfi = 6,      ///< 16 PFI lines
  kCounter0 = 7,
  kCounter1 = 8,
  kSubdeviceCount = 9,
};

constexpr lsampl_t kMaxdata16 = 65535;
constexpr double kMidCode = 32767.5;

int subdeviceType(unsigned subdevice);
int subdeviceFlags(unsigned subdevice);
int channelCount(unsigned subdevice);
lsampl_t maxdata(unsigned subdevice);

/// The board's range table of a subdevice; `wrong_ai_table` replaces the AI table by {+-1 V, +-0.2 V} (the
/// "wrong range table" fault: as if another board's table were reported).
const std::vector<comedi_range>& rangeTable(unsigned subdevice, bool wrong_ai_table);

/// "True" converters. AI: volts at the input -> code (with the board's gain/offset/cubic error, clamped);
/// AO: code -> volts at the output (gain/offset error per channel).
lsampl_t aiCode(double volts, unsigned range, bool wrong_ai_table);
double aoVolts(lsampl_t code, unsigned channel, unsigned range);

/// The soft calibration a comedi_soft_calibrate run would have stored: per AI range a cubic to_phys
/// polynomial (all channels), per AO channel a linear from_phys one. Like comedilib's parser, the inverse
/// of a linear polynomial is filled in (AO to_phys), a cubic one's is not (no AI from_phys).
/// Owned by the caller; free with freeCalibration().
comedi_calibration_t* makeCalibration();
void freeCalibration(comedi_calibration_t* calibration);

}  // namespace fake_comedi
