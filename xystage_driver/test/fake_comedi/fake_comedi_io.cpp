// The fake NI-6221's per-cycle I/O (test tree only): comedi_data_read/write, comedi_do_insnlist and
// comedi_do_insn (INSN_READ, INSN_WRITE, INSN_BITS as comedi.h defines them, executed in order; the first
// failing instruction ends the list and the call returns -1, like the kernel's COMEDI_INSNLIST ioctl), and the
// digital lines (comedi_dio_config, comedi_dio_bitfield2). Every entry point here is one ioctl on a board: it
// counts in the block's io_calls and keeps the caller FAKE_COMEDI_CALL_LATENCY busy, each analog-input
// conversion FAKE_COMEDI_CONVERSION_LATENCY more.
#include <cerrno>
#include <cstdint>

#include "fake_board.h"
#include "fake_device.h"

using namespace fake_comedi;

namespace {

// Entering one ioctl: count it and spend its latency.
void enterCall(comedi_t* it) {
  it->shm->io_calls.fetch_add(1, std::memory_order_relaxed);
  spin(it->call_latency_ns);
}

int readAi(comedi_t* it, unsigned chan, unsigned range, unsigned aref, lsampl_t* data) {
  if (acquiring(it)) return failWith(EBUSY);  // the subdevice runs a command
  if (static_cast<int>(chan) >= channelCount(kAi) || aref > AREF_OTHER) return failWith(EINVAL);
  if (range >= rangeTable(kAi, it->wrong_ranges).size()) return failWith(EINVAL);
  SharedBlock& shm = *it->shm;
  if (shm.faults.read_error_channel_plus_one.load(std::memory_order_relaxed) == static_cast<int>(chan) + 1) {
    return failWith(EIO);
  }
  it->plant->advance(shm, monotonicNs());
  spin(it->conversion_latency_ns);
  shm.ai_conversions.fetch_add(1, std::memory_order_relaxed);
  if (shm.faults.stuck_channel_plus_one.load(std::memory_order_relaxed) == static_cast<int>(chan) + 1) {
    *data = shm.ai_code[chan].load(std::memory_order_relaxed);
    return 1;
  }
  const double volts =
      chan < 2 ? it->plant->sensorVolts(static_cast<int>(chan)) : shm.ai_volts[chan].load(std::memory_order_relaxed);
  *data = aiCode(volts, range, it->wrong_ranges);
  shm.ai_code[chan].store(*data, std::memory_order_relaxed);
  return 1;
}

int writeAo(comedi_t* it, unsigned chan, unsigned range, unsigned aref, lsampl_t data) {
  if (static_cast<int>(chan) >= channelCount(kAo) || aref > AREF_OTHER) return failWith(EINVAL);
  if (range >= rangeTable(kAo, false).size() || data > kMaxdata16) return failWith(EINVAL);
  SharedBlock& shm = *it->shm;
  if (shm.faults.write_error_channel_plus_one.load(std::memory_order_relaxed) == static_cast<int>(chan) + 1) {
    return failWith(EIO);
  }
  shm.ao_volts[chan].store(aoVolts(data, chan, range), std::memory_order_relaxed);
  shm.ao_code[chan].store(data, std::memory_order_relaxed);
  shm.ao_write_ns[chan].store(monotonicNs(), std::memory_order_relaxed);
  shm.ao_writes[chan].fetch_add(1, std::memory_order_relaxed);
  return 1;
}

// The DIO subdevice's lines: `mask` of them written with `*bits` (output lines only: an input line is driven
// from outside), then *bits = the state of all lines. `base` must be 0 (24 lines, one word).
int dioBits(comedi_t* it, unsigned subd, unsigned base, unsigned mask, unsigned* bits) {
  if (subd != kDio || base != 0 || bits == nullptr) return failWith(EINVAL);
  SharedBlock& shm = *it->shm;
  const unsigned outputs = shm.dio_outputs.load(std::memory_order_relaxed);
  const unsigned written = mask & outputs & 0xffffffu;
  unsigned state = shm.dio_state.load(std::memory_order_relaxed);
  const unsigned before = state;
  state = (state & ~written) | (*bits & written);
  shm.dio_state.store(state, std::memory_order_relaxed);
  for (unsigned changed = (before ^ state) & outputs, line = 0; changed != 0; changed >>= 1, ++line) {
    if (!(changed & 1u)) continue;
    const std::uint64_t n = shm.edge_count.load(std::memory_order_relaxed);
    if (n < static_cast<std::uint64_t>(kEdges)) {
      const std::uint64_t writes = shm.ao_writes[0].load(std::memory_order_relaxed);
      shm.edges[n] = DioEdge{line, (state >> line) & 1u, writes > 0 ? writes - 1 : 0, newestTakenScan(it),
                             shm.plant_steps.load(std::memory_order_relaxed)};
    }
    shm.edge_count.store(n + 1, std::memory_order_release);
  }
  *bits = state;
  return 1;
}

// One instruction of a list or of comedi_do_insn: the number of samples done, or -1.
int execute(comedi_t* it, comedi_insn& insn) {
  const unsigned chan = CR_CHAN(insn.chanspec), range = CR_RANGE(insn.chanspec), aref = CR_AREF(insn.chanspec);
  if (insn.n > 0 && insn.data == nullptr) return failWith(EFAULT);
  switch (insn.insn) {
    case INSN_READ:
      if (insn.subdev == kAi) {
        for (unsigned i = 0; i < insn.n; ++i) {
          if (readAi(it, chan, range, aref, &insn.data[i]) < 0) return -1;
        }
        return static_cast<int>(insn.n);
      }
      if (insn.subdev == kDio && static_cast<int>(chan) < channelCount(kDio)) {
        unsigned bits = 0;
        dioBits(it, kDio, 0, 0, &bits);
        for (unsigned i = 0; i < insn.n; ++i) insn.data[i] = (bits >> chan) & 1u;
        return static_cast<int>(insn.n);
      }
      return failWith(EINVAL);
    case INSN_WRITE:
      if (insn.subdev == kAo) {
        for (unsigned i = 0; i < insn.n; ++i) {
          if (writeAo(it, chan, range, aref, insn.data[i]) < 0) return -1;
        }
        return static_cast<int>(insn.n);
      }
      if (insn.subdev == kDio && static_cast<int>(chan) < channelCount(kDio)) {
        for (unsigned i = 0; i < insn.n; ++i) {
          unsigned bits = insn.data[i] ? (1u << chan) : 0u;
          dioBits(it, kDio, 0, 1u << chan, &bits);
        }
        return static_cast<int>(insn.n);
      }
      return failWith(EINVAL);
    case INSN_BITS:
      if (insn.n != 2) return failWith(EINVAL);
      if (dioBits(it, insn.subdev, chan, insn.data[0], &insn.data[1]) < 0) return -1;
      return 2;
    default:
      return failWith(EINVAL);
  }
}

}  // namespace

extern "C" {

int comedi_data_read(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int range, unsigned int aref,
                     lsampl_t* data) {
  if (it == nullptr || data == nullptr) return failWith(EINVAL);
  enterCall(it);
  if (subd != kAi) return failWith(EINVAL);
  return readAi(it, chan, range, aref, data);
}

int comedi_data_write(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int range, unsigned int aref,
                      lsampl_t data) {
  if (it == nullptr) return failWith(EINVAL);
  enterCall(it);
  if (subd != kAo) return failWith(EINVAL);
  return writeAo(it, chan, range, aref, data);
}

int comedi_do_insn(comedi_t* it, comedi_insn* insn) {
  if (it == nullptr || insn == nullptr) return failWith(EINVAL);
  enterCall(it);
  return execute(it, *insn);
}

int comedi_do_insnlist(comedi_t* it, comedi_insnlist* list) {
  if (it == nullptr || list == nullptr || (list->n_insns > 0 && list->insns == nullptr)) return failWith(EINVAL);
  enterCall(it);
  for (unsigned i = 0; i < list->n_insns; ++i) {
    if (execute(it, list->insns[i]) < 0) return -1;  // the ones before it have run, as in the kernel
  }
  return static_cast<int>(list->n_insns);
}

int comedi_dio_config(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int dir) {
  if (it == nullptr) return failWith(EINVAL);
  enterCall(it);
  if (subd != kDio || static_cast<int>(chan) >= channelCount(kDio)) return failWith(EINVAL);
  if (dir != COMEDI_INPUT && dir != COMEDI_OUTPUT) return failWith(EINVAL);
  if (dir == COMEDI_OUTPUT) {
    it->shm->dio_outputs.fetch_or(1u << chan, std::memory_order_relaxed);
  } else {
    it->shm->dio_outputs.fetch_and(~(1u << chan), std::memory_order_relaxed);
  }
  return 1;
}

int comedi_dio_bitfield2(comedi_t* it, unsigned int subd, unsigned int write_mask, unsigned int* bits,
                         unsigned int base_channel) {
  if (it == nullptr) return failWith(EINVAL);
  enterCall(it);
  return dioBits(it, subd, base_channel, write_mask, bits) < 0 ? -1 : 1;
}

/// Not comedilib's: the fake's counters, for loop_bench (found with dlsym, so the bench runs on a board too).
/// The last opened device's block; 0 when none is open.
int fake_comedi_counters(std::uint64_t* io_calls, std::uint64_t* plant_ns, std::uint64_t* ai_conversions) {
  const SharedBlock* shm = lastOpenedBlock();
  if (shm == nullptr) return 0;
  *io_calls = shm->io_calls.load(std::memory_order_relaxed);
  *plant_ns = shm->plant_ns.load(std::memory_order_relaxed);
  *ai_conversions = shm->ai_conversions.load(std::memory_order_relaxed);
  return 1;
}

}  // extern "C"
