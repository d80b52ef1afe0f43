#include "xystage_driver/comedi_cycle_io.h"

#include <algorithm>
#include <stdexcept>

namespace xystage_driver {

ComediIoStyle parseComediIoStyle(const std::string& name) {
  if (name == "insn_list") return ComediIoStyle::kInsnList;
  if (name == "per_channel") return ComediIoStyle::kPerChannel;
  throw std::invalid_argument("comedi I/O style must be 'insn_list' or 'per_channel', got '" + name + "'");
}

void ComediCycleIo::configure(comedi_t* device, ComediIoStyle style, const ComediChannel* inputs, int input_count,
                              const ComediChannel* outputs, int output_count, const ComediDigitalLines& digital_in,
                              const ComediDigitalLines& digital_out) {
  if (input_count < 0 || input_count > kMaxInputs || output_count < 0 || output_count > kMaxOutputs) {
    throw std::invalid_argument("comedi cycle I/O: too many channels");
  }
  device_ = device;
  style_ = style;
  std::copy(inputs, inputs + input_count, inputs_.begin());
  std::copy(outputs, outputs + output_count, outputs_.begin());
  digital_in_ = digital_in;
  digital_out_ = digital_out;
  build(reads_, inputs, input_count, INSN_READ, digital_in, false);
  build(writes_, outputs, output_count, INSN_WRITE, digital_out, true);
}

void ComediCycleIo::build(List& list, const ComediChannel* channels, int count, unsigned analog_insn,
                          const ComediDigitalLines& lines, bool write) {
  list = List{};
  list.analog = count;
  for (int i = 0; i < count; ++i) {
    comedi_insn& insn = list.insn[i];
    insn.insn = analog_insn;
    insn.n = 1;
    insn.data = &list.data[i];
    insn.subdev = channels[i].subdevice;
    insn.chanspec = CR_PACK(channels[i].channel, channels[i].range, channels[i].aref);
  }
  list.digital = lines.subdevice >= 0;
  if (list.digital) {
    // INSN_BITS: data[0] the lines to write (none for the read), data[1] their values in, the lines' state out.
    comedi_insn& insn = list.insn[count];
    insn.insn = INSN_BITS;
    insn.n = 2;
    insn.data = &list.data[count];
    insn.subdev = static_cast<unsigned>(lines.subdevice);
    insn.chanspec = CR_PACK(lines.base, 0, 0);
    list.data[count] = write ? lines.mask : 0u;
  }
  list.list.n_insns = static_cast<unsigned>(count + (list.digital ? 1 : 0));
  list.list.insns = list.insn.data();
}

int ComediCycleIo::callsPerRead() const {
  if (style_ == ComediIoStyle::kInsnList) return reads_.list.n_insns > 0 ? 1 : 0;
  return static_cast<int>(reads_.list.n_insns);
}

int ComediCycleIo::callsPerWrite() const {
  if (style_ == ComediIoStyle::kInsnList) return writes_.list.n_insns > 0 ? 1 : 0;
  return static_cast<int>(writes_.list.n_insns);
}

std::uint32_t ComediCycleIo::read(lsampl_t* codes, unsigned* digital) noexcept {
  List& l = reads_;
  std::uint32_t failed = 0;
  if (style_ == ComediIoStyle::kInsnList) {
    if (l.list.n_insns > 0 && comedi_do_insnlist(device_, &l.list) < 0) return l.allFailed();
    for (int i = 0; i < l.analog; ++i) codes[i] = l.data[i];
    if (l.digital && digital) *digital = l.data[l.analog + 1];
    return 0;
  }
  for (int i = 0; i < l.analog; ++i) {
    const ComediChannel& c = inputs_[i];
    if (comedi_data_read(device_, c.subdevice, c.channel, c.range, c.aref, &codes[i]) < 0) failed |= 1u << i;
  }
  if (l.digital) {
    unsigned bits = 0;
    if (comedi_dio_bitfield2(device_, static_cast<unsigned>(digital_in_.subdevice), 0u, &bits, digital_in_.base) < 0) {
      failed |= kDigitalFailed;
    } else if (digital) {
      *digital = bits;
    }
  }
  return failed;
}

std::uint32_t ComediCycleIo::write(const lsampl_t* codes, unsigned digital_bits) noexcept {
  List& l = writes_;
  std::uint32_t failed = 0;
  if (style_ == ComediIoStyle::kInsnList) {
    for (int i = 0; i < l.analog; ++i) l.data[i] = codes[i];
    if (l.digital) l.data[l.analog + 1] = digital_bits & digital_out_.mask;
    if (l.list.n_insns > 0 && comedi_do_insnlist(device_, &l.list) < 0) return l.allFailed();
    return 0;
  }
  for (int i = 0; i < l.analog; ++i) {
    const ComediChannel& c = outputs_[i];
    if (comedi_data_write(device_, c.subdevice, c.channel, c.range, c.aref, codes[i]) < 0) failed |= 1u << i;
  }
  if (l.digital) {
    unsigned bits = digital_bits & digital_out_.mask;
    if (comedi_dio_bitfield2(device_, static_cast<unsigned>(digital_out_.subdevice), digital_out_.mask, &bits,
                             digital_out_.base) < 0) {
      failed |= kDigitalFailed;
    }
  }
  return failed;
}

std::string ComediCycleIo::describeReadFailure(int bit) const { return describe(reads_, bit, false); }
std::string ComediCycleIo::describeWriteFailure(int bit) const { return describe(writes_, bit, true); }

std::string ComediCycleIo::describe(const List& list, int bit, bool write) const {
  const char* kind = write ? "analog-output" : "analog-input";
  const ComediChannel* channels = write ? outputs_.data() : inputs_.data();
  if (style_ == ComediIoStyle::kInsnList) {
    std::string what = std::string("comedi_do_insnlist of the cycle's ") + (write ? "writes (" : "reads (") + kind;
    for (int i = 0; i < list.analog; ++i) {
      what += (i == 0 ? " subdevice " + std::to_string(channels[0].subdevice) + " channels " : ",") +
              std::to_string(channels[i].channel);
    }
    if (list.digital) {
      what += "; digital subdevice " + std::to_string((write ? digital_out_ : digital_in_).subdevice);
    }
    return what + ")";
  }
  if (bit == 31) {
    return std::string("comedi_dio_bitfield2 of digital subdevice ") +
           std::to_string((write ? digital_out_ : digital_in_).subdevice);
  }
  const ComediChannel& c = channels[std::clamp(bit, 0, list.analog > 0 ? list.analog - 1 : 0)];
  return std::string(write ? "comedi_data_write of " : "comedi_data_read of ") + kind + " subdevice " +
         std::to_string(c.subdevice) + " channel " + std::to_string(c.channel);
}

}  // namespace xystage_driver
