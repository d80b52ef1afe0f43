// Hardware-timed acquisition of the comedi backend (comedi/timing: hardware): an analog-input command with a
// TRIG_TIMER scan clock at the loop rate over the cycle's input channels (sensors, then auxiliary inputs),
// TRIG_NONE stop, CMDF_WAKE_EOS (the reader wakes at every scan end). The loop's pacer waits for whole scans in
// the buffer (poll on comedi_fileno, comedi_get_buffer_contents); read() then takes every waiting scan with one
// read() and uses the newest. An overflow (the buffer filled while the loop was away) ends the acquisition: the
// device faults with kAcquisitionOverrun and the reason.
#pragma once

#include <comedilib.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "xystage_driver/comedi_cycle_io.h"

namespace xystage_driver {

class ComediScanReader {
 public:
  enum class Failure : int { kNone = 0, kOverflow, kStopped, kIo, kNotStarted };

  // ---- not real-time safe ----
  /// Tests the command (comedi_command_test until it passes) for `period` s over `channels`; refuses a board whose
  /// scan clock cannot make the period exactly, naming the nearest. False with *what saying why.
  bool configure(comedi_t* device, unsigned subdevice, const ComediChannel* channels, int count, double period,
                 std::string* what);
  /// (Re)starts the command. False with *why_not.
  bool start(std::string* why_not);
  /// comedi_cancel of a running command; idempotent.
  void cancel() noexcept;
  /// "analog-input buffer overflow: ..." for the latest failure, "" when none.
  std::string describeFailure() const;
  std::size_t bufferScans() const { return buffer_scans_; }
  std::string describeCommand() const;

  // ---- real-time safe ----
  /// Blocks until a whole scan is buffered and reads every whole scan there (non-blocking read, no ioctl); their
  /// number, 0 on failure.
  std::uint64_t waitForScans() noexcept;
  /// Puts the newest of the scans waitForScans() read into codes[0 .. count). False on failure (failure() says
  /// which).
  bool takeNewest(lsampl_t* codes) noexcept;
  Failure failure() const noexcept { return static_cast<Failure>(failure_.load(std::memory_order_relaxed)); }

 private:
  void fail(Failure failure, int error) noexcept;

  comedi_t* device_ = nullptr;
  unsigned subdevice_ = 0;
  comedi_cmd command_{};
  std::array<unsigned, ComediCycleIo::kMaxInputs> chanlist_{};
  int count_ = 0;
  std::size_t sample_bytes_ = 2, scan_bytes_ = 4, buffer_scans_ = 0;
  int poll_timeout_ms_ = 100;
  bool running_ = false;
  std::vector<unsigned char> buffer_;  // sized at configure(): the board's whole buffer
  std::size_t pending_bytes_ = 0;  // whole scans read by the last waitForScans(), at the buffer's front
  std::size_t carried_bytes_ = 0;  // a partial scan after them, moved to the front by takeNewest()
  std::atomic<int> failure_{0}, error_{0};
  std::atomic<std::uint64_t> behind_at_failure_{0};
};

}  // namespace xystage_driver
