#include "xystage_driver/comedi_scan_reader.h"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

namespace xystage_driver {

bool ComediScanReader::configure(comedi_t* device, unsigned subdevice, const ComediChannel* channels, int count,
                                 double period, std::string* what) {
  device_ = device;
  subdevice_ = subdevice;
  count_ = count;
  if ((comedi_get_subdevice_flags(device, subdevice) & SDF_CMD_READ) == 0) {
    *what = "analog-input subdevice " + std::to_string(subdevice) + " cannot run commands (comedi/timing: hardware)";
    return false;
  }
  for (int i = 0; i < count; ++i) chanlist_[i] = CR_PACK(channels[i].channel, channels[i].range, channels[i].aref);
  const unsigned period_ns = static_cast<unsigned>(std::llround(period * 1e9));
  command_ = comedi_cmd{};
  command_.subdev = subdevice;
  command_.flags = CMDF_WAKE_EOS;
  command_.start_src = TRIG_NOW;
  command_.scan_begin_src = TRIG_TIMER;
  command_.scan_begin_arg = period_ns;
  command_.convert_src = TRIG_TIMER;
  command_.convert_arg = 0;  // as fast as the board converts: the board's step 3 raises it to its minimum
  command_.scan_end_src = TRIG_COUNT;
  command_.scan_end_arg = static_cast<unsigned>(count);
  command_.stop_src = TRIG_NONE;
  command_.stop_arg = 0;
  command_.chanlist = chanlist_.data();
  command_.chanlist_len = static_cast<unsigned>(count);
  int step = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    step = comedi_command_test(device, &command_);
    if (step <= 0) break;
  }
  if (step != 0) {
    *what = "the analog-input command is refused by the board (comedi_command_test step " + std::to_string(step) +
            (step < 0 ? std::string(": ") + comedi_strerror(comedi_errno()) : std::string()) + ")";
    return false;
  }
  if (command_.scan_begin_arg != period_ns || command_.stop_src != TRIG_NONE) {
    *what = "the board's scan clock cannot make " + std::to_string(period_ns) + " ns (nearest " +
            std::to_string(command_.scan_begin_arg) + " ns): choose a sample_period it can";
    return false;
  }
  sample_bytes_ = (comedi_get_subdevice_flags(device, subdevice) & SDF_LSAMPL) ? sizeof(lsampl_t) : sizeof(sampl_t);
  scan_bytes_ = sample_bytes_ * static_cast<std::size_t>(count);
  const int buffer = comedi_get_buffer_size(device, subdevice);
  if (buffer <= 0) {
    *what = "cannot query the analog-input buffer size (" + std::string(comedi_strerror(comedi_errno())) + ")";
    return false;
  }
  buffer_scans_ = static_cast<std::size_t>(buffer) / scan_bytes_;
  buffer_.assign(static_cast<std::size_t>(buffer), 0);
  poll_timeout_ms_ = std::max(100, static_cast<int>(std::ceil(period * 1e3 * 100)));
  return true;
}

bool ComediScanReader::start(std::string* why_not) {
  cancel();
  failure_.store(0);
  error_.store(0);
  pending_bytes_ = 0;
  carried_bytes_ = 0;
  comedi_cmd command = command_;  // comedi_command may write into it
  command.chanlist = chanlist_.data();
  if (comedi_command(device_, &command) < 0) {
    if (why_not) *why_not = std::string("comedi_command of the analog-input scans failed (") +
                            comedi_strerror(comedi_errno()) + ")";
    failure_.store(static_cast<int>(Failure::kNotStarted));
    return false;
  }
  // Non-blocking reads: waitForScans() takes what poll says is there without asking the buffer's contents.
  const int fd = comedi_fileno(device_);
  if (fd < 0 || ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK) < 0) {
    if (why_not) *why_not = std::string("cannot make the analog-input stream non-blocking (") + std::strerror(errno) + ")";
    comedi_cancel(device_, subdevice_);
    failure_.store(static_cast<int>(Failure::kNotStarted));
    return false;
  }
  running_ = true;
  return true;
}

void ComediScanReader::cancel() noexcept {
  if (running_ && device_ != nullptr) comedi_cancel(device_, subdevice_);
  running_ = false;
}

void ComediScanReader::fail(Failure failure, int error) noexcept {
  int none = 0;
  if (failure_.compare_exchange_strong(none, static_cast<int>(failure))) error_.store(error);
}

std::uint64_t ComediScanReader::waitForScans() noexcept {
  if (failure() != Failure::kNone || !running_) return 0;
  // poll, then read what is there without blocking (start() made the descriptor O_NONBLOCK): no buffer query, so the
  // cycle's only ioctl is its write list. A partial scan stays at the front of the buffer for the next cycle.
  const int fd = comedi_fileno(device_);
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, poll_timeout_ms_);
    if (ready < 0) {
      if (errno == EINTR) continue;
      fail(Failure::kIo, errno);
      return 0;
    }
    if (ready == 0) {
      fail(Failure::kStopped, ETIMEDOUT);  // no scan for 100 periods: the board's clock stopped
      return 0;
    }
    const ssize_t n = ::read(fd, buffer_.data() + carried_bytes_, buffer_.size() - carried_bytes_);
    if (n > 0) {
      const std::size_t bytes = carried_bytes_ + static_cast<std::size_t>(n);
      const std::size_t scans = bytes / scan_bytes_;
      if (scans == 0) {
        carried_bytes_ = bytes;
        continue;
      }
      pending_bytes_ = scans * scan_bytes_;
      carried_bytes_ = bytes - pending_bytes_;
      behind_at_failure_.store(scans, std::memory_order_relaxed);
      return scans;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    // End of data (0) or an error: an overrun reads as EPIPE on a board; the buffer query (an ioctl, on this path
    // only) tells an overflow from a stop where the read does not say.
    const int read_error = n < 0 ? errno : 0;
    const bool overflow = read_error == EPIPE ||
                          (comedi_get_buffer_contents(device_, subdevice_) < 0 && comedi_errno() == EPIPE);
    if (overflow) {
      fail(Failure::kOverflow, EPIPE);
    } else if (n == 0) {
      fail(Failure::kStopped, 0);  // the acquisition ended
    } else {
      fail(Failure::kIo, read_error);
    }
    return 0;
  }
}

bool ComediScanReader::takeNewest(lsampl_t* codes) noexcept {
  if (failure() != Failure::kNone || pending_bytes_ == 0) {
    if (failure() == Failure::kNone) fail(Failure::kNotStarted, 0);
    return false;
  }
  const unsigned char* newest = buffer_.data() + pending_bytes_ - scan_bytes_;
  for (int c = 0; c < count_; ++c) {
    if (sample_bytes_ == sizeof(lsampl_t)) {
      lsampl_t v;
      std::memcpy(&v, newest + c * sizeof(lsampl_t), sizeof v);
      codes[c] = v;
    } else {
      sampl_t v;
      std::memcpy(&v, newest + c * sizeof(sampl_t), sizeof v);
      codes[c] = v;
    }
  }
  std::memmove(buffer_.data(), buffer_.data() + pending_bytes_, carried_bytes_);  // the partial scan to the front
  pending_bytes_ = 0;
  return true;
}

std::string ComediScanReader::describeFailure() const {
  const int error = error_.load();
  switch (failure()) {
    case Failure::kNone: return "";
    case Failure::kOverflow:
      return "analog-input acquisition overrun: the board's buffer (" + std::to_string(buffer_scans_) +
             " scans) overflowed while the loop was away (" + std::to_string(behind_at_failure_.load()) +
             " scans waiting at the last cycle); the acquisition stopped, restart the driver";
    case Failure::kStopped:
      return "analog-input acquisition stopped: no scan for " + std::to_string(poll_timeout_ms_) +
             " ms or end of data (" + std::string(error ? std::strerror(error) : "end of file") + ")";
    case Failure::kIo:
      return std::string("analog-input acquisition failed (") + std::strerror(error) + ")";
    case Failure::kNotStarted:
      return "analog-input acquisition not running (comedi_command failed or no scan waited for)";
  }
  return "";
}

std::string ComediScanReader::describeCommand() const {
  std::ostringstream s;
  s << "hardware-timed: AI command, scan clock " << command_.scan_begin_arg << " ns, conversions "
    << command_.convert_arg << " ns apart, " << count_ << " channels, buffer " << buffer_scans_ << " scans";
  return s.str();
}

}  // namespace xystage_driver
