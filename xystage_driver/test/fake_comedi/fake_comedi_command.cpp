// The fake NI-6221's analog-input commands (test tree only): comedi_command_test / comedi_command /
// comedi_cancel, comedi_fileno and the buffer queries. A command (TRIG_NOW start, TRIG_TIMER scan clock,
// TRIG_TIMER or TRIG_NOW conversions, TRIG_COUNT scan end, TRIG_COUNT or TRIG_NONE stop) starts a scan thread
// that produces scan k at start + k Ts of CLOCK_MONOTONIC: it advances the plant to exactly one step per scan
// (the scan's sampling instant is k Ts in plant time whatever the thread's own wake-up jitter), converts the
// chanlist and writes the samples (sampl_t, 16 bit) into a pipe whose read end is comedi_fileno(): the reader's
// read() and poll() are the kernel's own. When the buffered data would exceed the buffer (FAKE_COMEDI_BUFFER_SIZE
// bytes, default 65536, comedi's default) the acquisition stops in overflow: comedi_get_buffer_contents then fails
// with EPIPE, as a board's read() does once the buffer is drained. Every scan's plant step and codes are kept (a
// ring of the last 2^16) for the tests: fake_comedi_scan().
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "fake_board.h"
#include "fake_device.h"

using namespace fake_comedi;

namespace fake_comedi {

class ScanAcquisition {
 public:
  static constexpr std::size_t kRing = 1u << 16;
  static constexpr int kMaxChannels = 16;

  ScanAcquisition(comedi_t* it, const comedi_cmd& cmd) : it_(it) {
    period_ns_ = cmd.scan_begin_arg;
    for (unsigned i = 0; i < cmd.chanlist_len; ++i) chanlist_.push_back(cmd.chanlist[i]);
    scan_bytes_ = chanlist_.size() * sizeof(sampl_t);
    stop_after_ = cmd.stop_src == TRIG_COUNT ? cmd.stop_arg : 0;
    ring_steps_.assign(kRing, 0);
    ring_codes_.assign(kRing * chanlist_.size(), 0);
  }
  ~ScanAcquisition() { stop(); }
  bool start() {
    if (::pipe2(pipe_, O_CLOEXEC) != 0) return false;
    ::fcntl(pipe_[1], F_SETPIPE_SZ, static_cast<int>(std::max<std::size_t>(it_->buffer_bytes * 2, 65536)));
    first_step_ = it_->plant->steps() + 1;
    start_ns_ = monotonicNs();
    thread_ = std::thread([this] { run(); });
    return true;
  }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    for (int& fd : pipe_) {
      if (fd >= 0) ::close(fd);
      fd = -1;
    }
  }
  int fd() const { return pipe_[0]; }
  /// The newest scan the reader has read, -1 before the first.
  std::int64_t newestTaken() const {
    std::lock_guard<std::mutex> lock(count_mutex_);
    const int bytes = buffered();
    return static_cast<std::int64_t>(produced_.load()) - (bytes > 0 ? bytes / static_cast<int>(scan_bytes_) : 0) - 1;
  }
  bool overflowed() const { return overflow_.load(); }
  /// Bytes of complete and partial scans in the pipe.
  int buffered() const {
    int bytes = 0;
    return ::ioctl(pipe_[0], FIONREAD, &bytes) == 0 ? bytes : -1;
  }
  std::uint64_t produced() const { return produced_.load(); }
  bool scan(std::uint64_t k, std::uint64_t* step, lsampl_t* codes, int n) const {
    if (k >= produced_.load() || k + kRing <= produced_.load() || n != static_cast<int>(chanlist_.size())) return false;
    *step = ring_steps_[k % kRing];
    for (int c = 0; c < n; ++c) codes[c] = ring_codes_[(k % kRing) * n + c];
    return true;
  }

 private:
  void run() {
    // A board's clock does not wait for the CPU: the scan thread asks for SCHED_FIFO (granted to root; otherwise
    // it runs at normal priority and may lag under load, each scan still exact in plant time) and no timer slack.
    sched_param param{};
    param.sched_priority = 90;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    std::vector<sampl_t> samples(chanlist_.size());
    for (std::uint64_t k = 0; !stop_.load(); ++k) {
      if (stop_after_ > 0 && k >= stop_after_) break;
      timespec at{};
      const std::int64_t due = start_ns_ + static_cast<std::int64_t>(k) * period_ns_;
      at.tv_sec = due / 1000000000LL, at.tv_nsec = due % 1000000000LL;
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
      }
      // Scan k samples the plant at step first + k: exact in plant time.
      SharedBlock& shm = *it_->shm;
      it_->plant->advanceTo(shm, first_step_ + k);
      for (std::size_t c = 0; c < chanlist_.size(); ++c) {
        const unsigned chan = CR_CHAN(chanlist_[c]), range = CR_RANGE(chanlist_[c]);
        const double volts = chan < 2 ? it_->plant->sensorVolts(static_cast<int>(chan)) : auxVolts(shm, chan);
        samples[c] = static_cast<sampl_t>(aiCode(volts, range, it_->wrong_ranges));
        ring_codes_[(k % kRing) * chanlist_.size() + c] = samples[c];
        shm.ai_code[chan].store(samples[c], std::memory_order_relaxed);
      }
      ring_steps_[k % kRing] = first_step_ + k;
      shm.ai_conversions.fetch_add(chanlist_.size(), std::memory_order_relaxed);
      const int waiting = buffered();
      if (waiting < 0 || static_cast<std::size_t>(waiting) + scan_bytes_ > it_->buffer_bytes) {
        overflow_.store(true);  // the reader fell more than a buffer behind: the board stops
        hangUp();
        return;
      }
      std::lock_guard<std::mutex> lock(count_mutex_);  // the pipe's content and the count change together
      if (::write(pipe_[1], samples.data(), scan_bytes_) != static_cast<ssize_t>(scan_bytes_)) {
        overflow_.store(true);
        hangUp();
        return;
      }
      produced_.store(k + 1);
    }
  }
  // A stopped acquisition wakes a reader blocked in poll() (POLLHUP), as the kernel's does (not running).
  void hangUp() {
    ::close(pipe_[1]);
    pipe_[1] = -1;
  }
  static double auxVolts(const SharedBlock& shm, unsigned chan) {
    return chan < static_cast<unsigned>(kAiChannels) ? shm.ai_volts[chan].load(std::memory_order_relaxed) : 0.0;
  }

  comedi_t* it_;
  std::int64_t period_ns_ = 50000, start_ns_ = 0;
  std::vector<unsigned> chanlist_;
  std::size_t scan_bytes_ = 0;
  std::uint64_t stop_after_ = 0, first_step_ = 0;
  int pipe_[2] = {-1, -1};
  std::thread thread_;
  std::atomic<bool> stop_{false}, overflow_{false};
  mutable std::mutex count_mutex_;
  std::atomic<std::uint64_t> produced_{0};
  std::vector<std::uint64_t> ring_steps_;
  std::vector<lsampl_t> ring_codes_;
};

void endAcquisition(comedi_t* it) {
  delete it->acquisition;
  it->acquisition = nullptr;
}

std::int64_t newestTakenScan(const comedi_t* it) {
  return it->acquisition == nullptr ? -1 : it->acquisition->newestTaken();
}

bool acquiring(const comedi_t* it) { return it->acquisition != nullptr && !it->acquisition->overflowed(); }

}  // namespace fake_comedi

namespace {

constexpr unsigned kMinConvertNs = 4000;  // the 6221: 250 kS/s aggregate
constexpr unsigned kTimebaseNs = 50;      // its 20 MHz timebase

// Keeps only the allowed trigger sources; true when something was removed (or nothing was left).
bool restrictSource(unsigned* src, unsigned allowed) {
  const unsigned before = *src;
  *src &= allowed;
  return *src != before || *src == 0;
}
bool oneSource(unsigned src) { return src != 0 && (src & (src - 1)) == 0; }
bool fixArg(unsigned* arg, unsigned value) {
  const bool changed = *arg != value;
  *arg = value;
  return changed;
}
bool atLeast(unsigned* arg, unsigned minimum) {
  if (*arg >= minimum) return false;
  *arg = minimum;
  return true;
}
bool roundToTimebase(unsigned* ns) {
  const unsigned rounded = (*ns + kTimebaseNs / 2) / kTimebaseNs * kTimebaseNs;
  return fixArg(ns, rounded);
}

// The driver's cmdtest, in comedi's five steps: 0 when the command is good, else the step that changed it.
int testCommand(const comedi_t* it, comedi_cmd* cmd) {
  if (cmd->subdev != kAi) return -1;
  bool changed = restrictSource(&cmd->start_src, TRIG_NOW | TRIG_INT);
  changed |= restrictSource(&cmd->scan_begin_src, TRIG_TIMER);
  changed |= restrictSource(&cmd->convert_src, TRIG_TIMER | TRIG_NOW);
  changed |= restrictSource(&cmd->scan_end_src, TRIG_COUNT);
  changed |= restrictSource(&cmd->stop_src, TRIG_COUNT | TRIG_NONE);
  if (changed) return 1;
  for (unsigned src : {cmd->start_src, cmd->scan_begin_src, cmd->convert_src, cmd->scan_end_src, cmd->stop_src}) {
    if (!oneSource(src)) return 2;
  }
  const unsigned n = cmd->chanlist_len;
  changed = fixArg(&cmd->start_arg, 0);
  if (cmd->convert_src == TRIG_TIMER) {
    changed |= atLeast(&cmd->convert_arg, kMinConvertNs);
  } else {
    changed |= fixArg(&cmd->convert_arg, 0);
  }
  changed |= atLeast(&cmd->scan_begin_arg, std::max(1u, n) * kMinConvertNs);
  changed |= fixArg(&cmd->scan_end_arg, n);
  if (cmd->stop_src == TRIG_NONE) changed |= fixArg(&cmd->stop_arg, 0);
  if (cmd->stop_src == TRIG_COUNT) changed |= atLeast(&cmd->stop_arg, 1);
  if (changed) return 3;
  changed = roundToTimebase(&cmd->scan_begin_arg);
  if (cmd->convert_src == TRIG_TIMER) changed |= roundToTimebase(&cmd->convert_arg);
  if (cmd->convert_src == TRIG_TIMER && cmd->convert_arg * std::max(1u, n) > cmd->scan_begin_arg) {
    changed |= fixArg(&cmd->convert_arg, cmd->scan_begin_arg / std::max(1u, n) / kTimebaseNs * kTimebaseNs);
  }
  if (changed) return 4;
  if (n == 0 || n > static_cast<unsigned>(kAiChannels) || cmd->chanlist == nullptr) return 5;
  for (unsigned i = 0; i < n; ++i) {
    const unsigned chan = CR_CHAN(cmd->chanlist[i]), range = CR_RANGE(cmd->chanlist[i]);
    if (static_cast<int>(chan) >= channelCount(kAi) || range >= rangeTable(kAi, it->wrong_ranges).size()) return 5;
  }
  return 0;
}

}  // namespace

extern "C" {

int comedi_fileno(comedi_t* it) {
  if (it == nullptr) return failWith(EINVAL);
  return it->acquisition ? it->acquisition->fd() : failWith(EINVAL);  // the fake opens the pipe with the command
}

int comedi_command_test(comedi_t* it, comedi_cmd* cmd) {
  if (it == nullptr || cmd == nullptr) return failWith(EINVAL);
  it->shm->io_calls.fetch_add(1, std::memory_order_relaxed);
  const int step = testCommand(it, cmd);
  return step < 0 ? failWith(EINVAL) : step;
}

int comedi_command(comedi_t* it, comedi_cmd* cmd) {
  if (it == nullptr || cmd == nullptr) return failWith(EINVAL);
  it->shm->io_calls.fetch_add(1, std::memory_order_relaxed);
  if (it->acquisition != nullptr) return failWith(EBUSY);
  comedi_cmd tested = *cmd;
  const int step = testCommand(it, &tested);
  if (step != 0) return failWith(step < 0 ? EINVAL : EAGAIN);
  it->acquisition = new ScanAcquisition(it, *cmd);
  if (!it->acquisition->start()) {
    endAcquisition(it);
    return failWith(EMFILE);
  }
  return 0;
}

int comedi_cancel(comedi_t* it, unsigned int subdevice) {
  if (it == nullptr || subdevice >= kSubdeviceCount) return failWith(EINVAL);
  it->shm->io_calls.fetch_add(1, std::memory_order_relaxed);
  endAcquisition(it);
  return 0;
}

int comedi_get_buffer_size(comedi_t* it, unsigned int subdevice) {
  if (it == nullptr || subdevice != kAi) return failWith(EINVAL);
  return static_cast<int>(it->buffer_bytes);
}

int comedi_get_buffer_contents(comedi_t* it, unsigned int subdevice) {
  if (it == nullptr || subdevice != kAi) return failWith(EINVAL);
  it->shm->io_calls.fetch_add(1, std::memory_order_relaxed);
  if (it->acquisition == nullptr) return 0;
  if (it->acquisition->overflowed()) return failWith(EPIPE);
  const int bytes = it->acquisition->buffered();
  return bytes < 0 ? failWith(EIO) : bytes;
}

/// Not comedilib's: scan `k` of the device opened last (its plant step and its codes, `n` = the chanlist length);
/// 0 when it is not (or no longer) kept.
int fake_comedi_scan(std::uint64_t k, std::uint64_t* step, lsampl_t* codes, int n) {
  comedi_t* it = lastOpenedDevice();
  if (it == nullptr || it->acquisition == nullptr) return 0;
  return it->acquisition->scan(k, step, codes, n) ? 1 : 0;
}

/// Not comedilib's: scans produced by the device opened last (-1: no acquisition).
long long fake_comedi_scans_produced() {
  comedi_t* it = lastOpenedDevice();
  if (it == nullptr || it->acquisition == nullptr) return -1;
  return static_cast<long long>(it->acquisition->produced());
}

}  // extern "C"
