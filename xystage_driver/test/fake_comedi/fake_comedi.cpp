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
#include <comedilib.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>

#include "fake_board.h"
#include "fake_comedi_shared.h"
#include "xystage_driver/simulated_stage.h"

using namespace fake_comedi;

namespace {

thread_local int last_error = 0;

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

bool hasFault(const std::string& faults, const std::string& name, int* channel = nullptr) {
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

// Wall-time plant behind the converters (the process that reads the AI owns one).
class WallTimePlant {
 public:
  explicit WallTimePlant(std::uint64_t seed) {
    xystage_driver::SimulatorConfig c;  // every effect of config/simulator.yaml's defaults
    c.seed = seed;
    c.quantisation.enabled = false;  // the fake's own 16-bit converters over +-10 V quantise
    period_ns_ = static_cast<std::int64_t>(std::llround(c.sample_period * 1e9));
    stage_ = std::make_unique<xystage_driver::SimulatedStage>(c);
    stage_->open(nullptr);
  }
  // Advance to `now` with the block's DAC voltages as the amplifier inputs; sensor volts of X and Y.
  void advance(SharedBlock& shm, std::int64_t now) {
    if (start_ns_ == 0) start_ns_ = now;
    const std::uint64_t due = static_cast<std::uint64_t>((now - start_ns_) / period_ns_);
    std::uint64_t pending = due - steps_;
    constexpr std::uint64_t kMaxCatchUp = 2000;  // 0.1 s: after a longer stall, resynchronise
    if (pending > kMaxCatchUp) {
      shm.dropped_steps.fetch_add(pending - kMaxCatchUp, std::memory_order_relaxed);
      steps_ += pending - kMaxCatchUp;
      pending = kMaxCatchUp;
    }
    const xystage_driver::AxisArray u{shm.ao_volts[0].load(std::memory_order_relaxed),
                                      shm.ao_volts[1].load(std::memory_order_relaxed)};
    for (std::uint64_t i = 0; i < pending; ++i) stage_->write(u);
    steps_ += pending;
    if (pending > 0) {
      xystage_driver::DeviceReading reading;
      stage_->read(reading);
      const xystage_driver::AxisArray truth = stage_->truePosition();
      for (int a = 0; a < 2; ++a) {
        const xystage_driver::AxisCalibration& cal = stage_->calibration(a);
        sensor_volts_[a] = (reading.position[a] - cal.sensor_offset) / cal.sensor_gain;
        shm.true_position[a].store(truth[a], std::memory_order_relaxed);
      }
      shm.plant_steps.store(steps_, std::memory_order_relaxed);
    }
  }
  double sensorVolts(int axis) const { return sensor_volts_[axis]; }

 private:
  std::unique_ptr<xystage_driver::SimulatedStage> stage_;
  std::int64_t period_ns_ = 50000, start_ns_ = 0;
  std::uint64_t steps_ = 0;
  double sensor_volts_[2] = {1.0, 1.0};  // 0 m reads 1 V
};

}  // namespace

struct comedi_t_struct {
  std::string file;
  std::string calibration_path;
  SharedBlock* shm = nullptr;
  bool wrong_ranges = false;
  bool no_calibration = false;
  std::uint64_t seed = 1;
  std::unique_ptr<WallTimePlant> plant;
};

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
  // Every open sets the run-time faults from the environment (none unless listed): a block left by an earlier
  // run carries none over.
  int channel = 0;
  dev->shm->faults.read_error_channel_plus_one.store(hasFault(faults, "read_error", &channel) ? channel + 1 : 0);
  dev->shm->faults.stuck_channel_plus_one.store(hasFault(faults, "stuck", &channel) ? channel + 1 : 0);
  dev->shm->faults.write_error_channel_plus_one.store(hasFault(faults, "write_error", &channel) ? channel + 1 : 0);
  return dev.release();
}

int comedi_close(comedi_t* it) {
  if (it == nullptr) return failWith(EINVAL);
  if (it->shm) munmap(it->shm, sizeof(SharedBlock));
  delete it;
  return 0;
}

int comedi_errno(void) { return last_error; }
const char* comedi_strerror(int errnum) { return std::strerror(errnum); }
void comedi_perror(const char* s) { std::fprintf(stderr, "%s: %s\n", s ? s : "comedi", std::strerror(last_error)); }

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
  return subdeviceFlags(subdevice);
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

int comedi_data_read(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int range, unsigned int aref,
                     lsampl_t* data) {
  if (it == nullptr || data == nullptr) return failWith(EINVAL);
  if (subd != kAi || static_cast<int>(chan) >= channelCount(kAi) || aref > AREF_OTHER) return failWith(EINVAL);
  if (range >= rangeTable(kAi, it->wrong_ranges).size()) return failWith(EINVAL);
  SharedBlock& shm = *it->shm;
  if (shm.faults.read_error_channel_plus_one.load(std::memory_order_relaxed) == static_cast<int>(chan) + 1) return failWith(EIO);
  it->plant->advance(shm, monotonicNs());
  if (shm.faults.stuck_channel_plus_one.load(std::memory_order_relaxed) == static_cast<int>(chan) + 1) {
    *data = shm.ai_code[chan].load(std::memory_order_relaxed);
    return 1;
  }
  const double volts = chan < 2 ? it->plant->sensorVolts(static_cast<int>(chan)) : 0.0;
  *data = aiCode(volts, range, it->wrong_ranges);
  shm.ai_code[chan].store(*data, std::memory_order_relaxed);
  return 1;
}

int comedi_data_write(comedi_t* it, unsigned int subd, unsigned int chan, unsigned int range, unsigned int aref,
                      lsampl_t data) {
  if (it == nullptr) return failWith(EINVAL);
  if (subd != kAo || static_cast<int>(chan) >= channelCount(kAo) || aref > AREF_OTHER) return failWith(EINVAL);
  if (range >= rangeTable(kAo, false).size() || data > kMaxdata16) return failWith(EINVAL);
  SharedBlock& shm = *it->shm;
  if (shm.faults.write_error_channel_plus_one.load(std::memory_order_relaxed) == static_cast<int>(chan) + 1) return failWith(EIO);
  shm.ao_volts[chan].store(aoVolts(data, chan, range), std::memory_order_relaxed);
  shm.ao_code[chan].store(data, std::memory_order_relaxed);
  shm.ao_write_ns[chan].store(monotonicNs(), std::memory_order_relaxed);
  shm.ao_writes[chan].fetch_add(1, std::memory_order_relaxed);
  return 1;
}

}  // extern "C"
