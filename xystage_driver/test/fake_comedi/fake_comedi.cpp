// A comedilib-compatible fake of an NI-6221 (test tree only), loaded in place of libcomedi with LD_PRELOAD:
// the functions below shadow libcomedi's (same C ABI: this file includes comedilib.h and defines them with
// its prototypes); the ones it does not define (comedi_to_physical, comedi_from_physical, comedi_to_phys,
// comedi_from_phys, comedi_get_softcal_converter, comedi_loglevel, comedi_set_global_oor_behavior) stay
// the real library's, so the backend's conversions run through comedilib's own code.
//
// Behind the board: xystage_driver's SimulatedStage, advanced in WALL time (CLOCK_MONOTONIC / Ts samples
// since the first analog-input read) with the DAC outputs as its amplifier inputs; AO0/AO1 drive X/Y,
// AI0/AI1 read the X/Y sensor voltages (E-509: 5 um/V, -5 um at 0 V), like the rig of the driver README.
//
// Environment (read at comedi_open):
//   FAKE_COMEDI_DEVICE  the device file it answers to (default /dev/comedi0); any other path: ENOENT
//   FAKE_COMEDI_SHM     its shared-memory block (default /dev/shm/fake_comedi_<basename of the device>)
//   FAKE_COMEDI_FAULT   comma-separated: missing (open fails, ENODEV), wrong_ranges (AI range table
//                       {+-1, +-0.2} V), no_calibration (no soft-calibration file), read_error:<ai channel>,
//                       stuck:<ai channel>, write_error:<ao channel>
//   FAKE_COMEDI_SEED    simulator seed (default 1)
//   FAKE_COMEDI_CALL_LATENCY, FAKE_COMEDI_CONVERSION_LATENCY  s each I/O call (an ioctl on a board) and each
//                       analog-input conversion keeps the caller busy (default 0)
// The per-cycle I/O (data_read/write, insn lists, digital I/O) is in fake_comedi_io.cpp.
#include <comedilib.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>

#include "fake_board.h"
#include "fake_device.h"

using namespace fake_comedi;


namespace fake_comedi {

namespace {
thread_local int last_error = 0;
}  // namespace

int failWith(int error) {
  last_error = error;
  errno = error;
  return -1;
}

std::int64_t monotonicNs() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000LL + t.tv_nsec;
}

std::string env(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return (v && *v) ? std::string(v) : fallback;
}

bool hasFault(const std::string& faults, const std::string& name, int* channel) {
  std::size_t pos = 0;
  while (pos <= faults.size()) {
    const std::size_t end = std::min(faults.find(',', pos), faults.size());
    const std::string item = faults.substr(pos, end - pos);
    const std::size_t colon = item.find(':');
    if (item.substr(0, colon) == name) {
      if (channel) *channel = colon == std::string::npos ? 0 : std::atoi(item.c_str() + colon + 1);
      return true;
    }
    pos = end + 1;
  }
  return false;
}

void spin(std::int64_t ns) {
  if (ns <= 0) return;
  const std::int64_t until = monotonicNs() + ns;
  while (monotonicNs() < until) {
  }
}

int lastError() { return last_error; }

namespace {
std::atomic<const SharedBlock*> last_opened{nullptr};
std::atomic<comedi_t*> last_opened_device{nullptr};
}  // namespace

const SharedBlock* lastOpenedBlock() { return last_opened.load(); }
comedi_t* lastOpenedDevice() { return last_opened_device.load(); }

}  // namespace fake_comedi

namespace {
SharedBlock* mapBlock(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT, 0666);
  if (fd < 0) return nullptr;
  struct stat st {};
  if (fstat(fd, &st) != 0 || (static_cast<std::size_t>(st.st_size) < sizeof(SharedBlock) &&
                              ftruncate(fd, sizeof(SharedBlock)) != 0)) {
    ::close(fd);
    return nullptr;
  }
  void* p = mmap(nullptr, sizeof(SharedBlock), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ::close(fd);
  if (p == MAP_FAILED) return nullptr;
  auto* block = static_cast<SharedBlock*>(p);
  if (block->magic != kMagic) {  // a new block: the DACs power up at mid-scale code (0 V), no faults
    for (int c = 0; c < kAoChannels; ++c) {
      block->ao_code[c].store(32768), block->ao_volts[c].store(0.0);
    }
    block->faults.read_error_channel_plus_one.store(0), block->faults.stuck_channel_plus_one.store(0);
    block->faults.write_error_channel_plus_one.store(0);
    block->version = 1;
    block->magic = kMagic;
  }
  return block;
}
}  // namespace

extern "C" {

comedi_t* comedi_open(const char* fn) {
  const std::string file = fn ? fn : "";
  const std::string answers_to = env("FAKE_COMEDI_DEVICE", "/dev/comedi0");
  const std::string faults = env("FAKE_COMEDI_FAULT", "");
  if (file != answers_to) return failWith(ENOENT), nullptr;
  if (hasFault(faults, "missing")) return failWith(ENODEV), nullptr;  // the file is there, the board is not
  const std::string base = file.substr(file.find_last_of('/') + 1);
  auto dev = std::make_unique<comedi_t_struct>();
  dev->file = file;
  dev->shm = mapBlock(env("FAKE_COMEDI_SHM", "/dev/shm/fake_comedi_" + base));
  if (dev->shm == nullptr) return failWith(EACCES), nullptr;
  dev->wrong_ranges = hasFault(faults, "wrong_ranges");
  dev->no_calibration = hasFault(faults, "no_calibration");
  dev->seed = std::strtoull(env("FAKE_COMEDI_SEED", "1").c_str(), nullptr, 10);
  dev->calibration_path = "/var/lib/comedi/calibrations/ni_pcimio_pci-6221_" + base;
  dev->plant = std::make_unique<WallTimePlant>(dev->seed);  // here: data_read must not allocate
  dev->call_latency_ns = std::llround(1e9 * std::strtod(env("FAKE_COMEDI_CALL_LATENCY", "0").c_str(), nullptr));
  dev->buffer_bytes = std::strtoull(env("FAKE_COMEDI_BUFFER_SIZE", "65536").c_str(), nullptr, 10);
  dev->conversion_latency_ns =
      std::llround(1e9 * std::strtod(env("FAKE_COMEDI_CONVERSION_LATENCY", "0").c_str(), nullptr));
  // Every open sets the run-time faults from the environment (none unless listed): a block left by an earlier
  // run carries none over.
  int channel = 0;
  dev->shm->faults.read_error_channel_plus_one.store(hasFault(faults, "read_error", &channel) ? channel + 1 : 0);
  dev->shm->faults.stuck_channel_plus_one.store(hasFault(faults, "stuck", &channel) ? channel + 1 : 0);
  dev->shm->faults.write_error_channel_plus_one.store(hasFault(faults, "write_error", &channel) ? channel + 1 : 0);
  last_opened.store(dev->shm);
  last_opened_device.store(dev.get());
  return dev.release();
}

int comedi_close(comedi_t* it) {
  if (it == nullptr) return failWith(EINVAL);
  endAcquisition(it);
  const SharedBlock* closing = it->shm;
  last_opened.compare_exchange_strong(closing, nullptr);
  comedi_t* closing_device = it;
  last_opened_device.compare_exchange_strong(closing_device, nullptr);
  if (it->shm) munmap(it->shm, sizeof(SharedBlock));
  delete it;
  return 0;
}

int comedi_errno(void) { return lastError(); }
const char* comedi_strerror(int errnum) { return std::strerror(errnum); }
void comedi_perror(const char* s) { std::fprintf(stderr, "%s: %s\n", s ? s : "comedi", std::strerror(lastError())); }

int comedi_get_n_subdevices(comedi_t* it) { return it ? static_cast<int>(kSubdeviceCount) : failWith(EINVAL); }
const char* comedi_get_driver_name(comedi_t* it) { return it ? "ni_pcimio" : nullptr; }
const char* comedi_get_board_name(comedi_t* it) { return it ? "pci-6221" : nullptr; }

int comedi_get_subdevice_type(comedi_t* it, unsigned int subdevice) {
  if (it == nullptr || subdevice >= kSubdeviceCount) return failWith(EINVAL);
  return subdeviceType(subdevice);
}

int comedi_find_subdevice_by_type(comedi_t* it, int type, unsigned int start) {
  if (it == nullptr) return failWith(EINVAL);
  for (unsigned s = start; s < kSubdeviceCount; ++s) {
    if (subdeviceType(s) == type) return static_cast<int>(s);
  }
  return failWith(ENODEV);
}

int comedi_get_subdevice_flags(comedi_t* it, unsigned int subdevice) {
  if (it == nullptr || subdevice >= kSubdeviceCount) return failWith(EINVAL);
  return subdeviceFlags(subdevice) | (subdevice == kAi && acquiring(it) ? SDF_RUNNING : 0);
}

int comedi_get_n_channels(comedi_t* it, unsigned int subdevice) {
  if (it == nullptr || subdevice >= kSubdeviceCount) return failWith(EINVAL);
  return channelCount(subdevice);
}

lsampl_t comedi_get_maxdata(comedi_t* it, unsigned int subdevice, unsigned int chan) {
  if (it == nullptr || subdevice >= kSubdeviceCount || static_cast<int>(chan) >= channelCount(subdevice)) {
    failWith(EINVAL);
    return 0;
  }
  return maxdata(subdevice);
}

int comedi_get_n_ranges(comedi_t* it, unsigned int subdevice, unsigned int chan) {
  if (it == nullptr || subdevice >= kSubdeviceCount || static_cast<int>(chan) >= channelCount(subdevice))
    return failWith(EINVAL);
  return static_cast<int>(rangeTable(subdevice, it->wrong_ranges).size());
}

comedi_range* comedi_get_range(comedi_t* it, unsigned int subdevice, unsigned int chan, unsigned int range) {
  if (it == nullptr || subdevice >= kSubdeviceCount || static_cast<int>(chan) >= channelCount(subdevice)) {
    failWith(EINVAL);
    return nullptr;
  }
  const auto& table = rangeTable(subdevice, it->wrong_ranges);
  if (range >= table.size()) return failWith(EINVAL), nullptr;
  return const_cast<comedi_range*>(&table[range]);  // comedilib also hands out pointers into its tables
}

char* comedi_get_default_calibration_path(comedi_t* it) {
  if (it == nullptr) return failWith(EINVAL), nullptr;
  return strdup(it->calibration_path.c_str());
}

// Only the fake's own default file exists (it holds the board's soft calibration); a missing-calibration
// fault makes it absent, as before the first comedi_soft_calibrate run.
comedi_calibration_t* comedi_parse_calibration_file(const char* path) {
  const std::string wanted = path ? path : "";
  const std::string device = env("FAKE_COMEDI_DEVICE", "/dev/comedi0");
  const std::string expected =
      "/var/lib/comedi/calibrations/ni_pcimio_pci-6221_" + device.substr(device.find_last_of('/') + 1);
  if (wanted != expected || hasFault(env("FAKE_COMEDI_FAULT", ""), "no_calibration")) return failWith(ENOENT), nullptr;
  return makeCalibration();
}

void comedi_cleanup_calibration(comedi_calibration_t* calibration) { freeCalibration(calibration); }

int comedi_get_hardcal_converter(comedi_t* it, unsigned, unsigned, unsigned, enum comedi_conversion_direction,
                                 comedi_polynomial_t*) {
  // M-series boards are soft-calibrated: there is no hardware-calibrated converter.
  return failWith(it ? EINVAL : ENODEV);
}

}  // extern "C"
