// The per-cycle I/O of the comedi backend: the cycle's analog reads (sensors, then auxiliary inputs) and, after
// the law, its analog writes, each direction as one comedi_do_insnlist (one ioctl, the instruction list built once
// at configure()) or, as a fallback, one comedi_data_read / comedi_data_write per channel. A digital read (the
// e-stop line) and a digital write (the trigger lines, INSN_BITS) join the lists when configured.
#pragma once

#include <comedilib.h>

#include <array>
#include <cstdint>
#include <string>

#include "xystage_driver/sample.h"

namespace xystage_driver {

enum class ComediIoStyle { kInsnList, kPerChannel };

/// "insn_list" | "per_channel"; throws std::invalid_argument naming the value otherwise.
ComediIoStyle parseComediIoStyle(const std::string& name);

/// One analog channel of the cycle.
struct ComediChannel {
  unsigned subdevice = 0, channel = 0, range = 0, aref = 0;
};

/// The digital lines of the cycle: `mask` selects the lines (bit n = line base + n) of `subdevice`.
struct ComediDigitalLines {
  int subdevice = -1;  ///< -1: none
  unsigned base = 0;   ///< first line of the 32-line word (INSN_BITS' chanspec)
  unsigned mask = 0;
};

class ComediCycleIo {
 public:
  static constexpr int kMaxInputs = kAxisCount + kAuxInputCount + 1;  // sensors, aux inputs, an analog e-stop
  static constexpr int kMaxOutputs = kAxisCount;
  /// Failure mask bit of the digital instruction (the analog ones are bits 0 .. n-1).
  static constexpr std::uint32_t kDigitalFailed = 1u << 31;

  ComediCycleIo() = default;
  ComediCycleIo(const ComediCycleIo&) = delete;  // the lists point into this object
  ComediCycleIo& operator=(const ComediCycleIo&) = delete;

  // ---- not real-time safe ----
  /// Builds the instruction lists. `device` must stay open while this object is used.
  void configure(comedi_t* device, ComediIoStyle style, const ComediChannel* inputs, int input_count,
                 const ComediChannel* outputs, int output_count, const ComediDigitalLines& digital_in = {},
                 const ComediDigitalLines& digital_out = {});
  ComediIoStyle style() const { return style_; }
  /// Library calls (ioctls on a real board) per read() and per write().
  int callsPerRead() const;
  int callsPerWrite() const;
  /// "comedi_do_insnlist of the cycle's reads" or "comedi_data_read of analog-input subdevice 0 channel 1" for the
  /// failure bit `bit` of a read (write) mask.
  std::string describeReadFailure(int bit) const;
  std::string describeWriteFailure(int bit) const;

  // ---- real-time safe: no allocation, no locks ----
  /// Reads every input into codes[0 .. input_count) and the digital input word into *digital (when configured).
  /// Returns 0, or the mask of the inputs that failed (every bit when the list failed as a whole).
  std::uint32_t read(lsampl_t* codes, unsigned* digital) noexcept;
  /// Writes codes[0 .. output_count) and `digital_bits` on the digital output lines (when configured).
  /// Returns 0 or the mask of what failed, as read().
  std::uint32_t write(const lsampl_t* codes, unsigned digital_bits) noexcept;

 private:
  static constexpr int kMaxInstructions = kMaxInputs + 1;
  struct List {
    std::array<comedi_insn, kMaxInstructions> insn{};
    std::array<lsampl_t, kMaxInstructions * 2> data{};  // one sample per analog instruction, two for INSN_BITS
    comedi_insnlist list{};
    int analog = 0;
    bool digital = false;
    std::uint32_t allFailed() const { return ((1u << analog) - 1u) | (digital ? kDigitalFailed : 0u); }
  };
  void build(List& list, const ComediChannel* channels, int count, unsigned analog_insn,
             const ComediDigitalLines& lines, bool write);
  std::string describe(const List& list, int bit, bool write) const;

  comedi_t* device_ = nullptr;
  ComediIoStyle style_ = ComediIoStyle::kInsnList;
  std::array<ComediChannel, kMaxInputs> inputs_{};
  std::array<ComediChannel, kMaxOutputs> outputs_{};
  ComediDigitalLines digital_in_, digital_out_;
  List reads_, writes_;
};

}  // namespace xystage_driver
