// What the driver does when the ROS master goes away (killed, restarted, unreachable): decides, from the
// checks a non-real-time thread makes (is the master answering; does it still list this node at this
// process's XML-RPC URI), when the loss began, when the master is back with our registration, and when the
// stack is to be shut down. ROS-free and clock-free (wall time is passed in); the driver nodelet feeds it
// from a wall timer and acts on its events (latch MASTER_LOST: the loop holds; shut down).
//
// Why a loss is fatal after shutdown_after: roscpp registers publishers, subscribers and services with the
// master only when they are created, and never again; a restarted master knows none of the stack's nodes (nor
// its parameters), so no new client can find the stage and nothing can re-register it short of restarting the
// processes (docs/reliability.md, "Lost master").
#pragma once

#include <cstdint>

namespace xystage_driver {

struct MasterLossConfig {
  double check_period = 0.2;    ///< s (wall) between two checks of the master
  double check_timeout = 1.0;   ///< s (wall): a check still unanswered after this counts as a lost master
  double shutdown_after = 3.0;  ///< s (wall) from the loss to the shutdown, unless the master knows us again
  /// Throws xystage_params::ConfigError naming the field.
  void validate() const;
};

/// The outcome of one check of the master.
enum class MasterCheck : std::uint8_t {
  kNotYet,        ///< no check has completed yet (taken as healthy)
  kRegistered,    ///< the master answered and lists this node at this process's URI
  kUnreachable,   ///< the master did not answer (killed, or the network is down)
  kUnregistered,  ///< the master answers but does not list this node at our URI (a restarted master)
  kTimedOut,      ///< a check has been waiting longer than check_timeout (a hung master or network)
};
const char* describeMasterCheck(MasterCheck check);

/// What the checking thread last reported (wall times in s).
struct MasterProbe {
  MasterCheck last = MasterCheck::kNotYet;  ///< result of the last completed check
  double pending_since = -1.0;              ///< start of a check not yet answered; < 0: none
};

class MasterWatch {
 public:
  enum class Event { kNone, kLost, kReturned, kShutdown };

  explicit MasterWatch(const MasterLossConfig& config) : config_(config) {}

  /// One poll at wall time `wall`. Reports each change once: kLost when the master stops being healthy,
  /// kReturned when it lists us again, kShutdown once, shutdown_after s into a loss that lasts.
  Event poll(const MasterProbe& probe, double wall) {
    MasterCheck now = probe.last;
    if (probe.pending_since >= 0.0 && wall - probe.pending_since > config_.check_timeout) now = MasterCheck::kTimedOut;
    const bool healthy = now == MasterCheck::kRegistered || now == MasterCheck::kNotYet;
    if (healthy) {
      const bool was_lost = lost_;
      lost_ = false;
      return was_lost ? Event::kReturned : Event::kNone;
    }
    cause_ = now;
    if (!lost_) {
      lost_ = true;
      lost_wall_ = wall;
      first_cause_ = now;
      return Event::kLost;
    }
    if (!shutdown_sent_ && wall - lost_wall_ >= config_.shutdown_after) {
      shutdown_sent_ = true;
      return Event::kShutdown;
    }
    return Event::kNone;
  }

  bool lost() const { return lost_; }
  double lostSinceWall() const { return lost_wall_; }
  /// Why the master counts as lost: the latest failed check, and the one that began the loss.
  MasterCheck cause() const { return cause_; }
  MasterCheck firstCause() const { return first_cause_; }
  const MasterLossConfig& config() const { return config_; }

 private:
  MasterLossConfig config_;
  bool lost_ = false;
  bool shutdown_sent_ = false;
  double lost_wall_ = 0.0;
  MasterCheck cause_ = MasterCheck::kNotYet;
  MasterCheck first_cause_ = MasterCheck::kNotYet;
};

}  // namespace xystage_driver
