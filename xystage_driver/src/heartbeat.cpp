#include "xystage_driver/heartbeat.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace xystage_driver {

namespace {
constexpr std::uint32_t kHeartbeatMagic = 0x58594842;  // "XYHB"
static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "the heartbeat is shared between processes");
}  // namespace

std::string defaultHeartbeatFile(const std::string& device_file) {
  return "/dev/shm/xystage_heartbeat_" + device_file.substr(device_file.find_last_of('/') + 1);
}

bool HeartbeatMapping::map(const std::string& path, std::string* why_not) {
  unmap();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT, 0660);
  auto fail = [&](const char* what) {
    if (why_not) *why_not = "heartbeat file " + path + ": " + what + " (" + std::strerror(errno) + ")";
    if (fd >= 0) ::close(fd);
    return false;
  };
  if (fd < 0) return fail("cannot open");
  struct stat st {};
  if (fstat(fd, &st) != 0) return fail("cannot stat");
  if (static_cast<std::size_t>(st.st_size) < sizeof(HeartbeatBlock) && ftruncate(fd, sizeof(HeartbeatBlock)) != 0)
    return fail("cannot size");
  void* p = mmap(nullptr, sizeof(HeartbeatBlock), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (p == MAP_FAILED) return fail("cannot map");
  ::close(fd);
  block_ = static_cast<HeartbeatBlock*>(p);
  if (block_->magic != kHeartbeatMagic) {  // a new file (zero-filled): counter 0, state none
    block_->version = 1;
    block_->magic = kHeartbeatMagic;
  }
  beats_ = block_->counter.load(std::memory_order_relaxed);
  return true;
}

void HeartbeatMapping::unmap() noexcept {
  if (block_) munmap(block_, sizeof(HeartbeatBlock));
  block_ = nullptr;
}

void HeartbeatMapping::markRunning() noexcept {
  if (!block_) return;
  block_->pid.store(static_cast<std::int32_t>(::getpid()), std::memory_order_relaxed);
  block_->state.store(static_cast<std::uint32_t>(HeartbeatState::kRunning), std::memory_order_release);
}

void HeartbeatMapping::markClosed() noexcept {
  if (block_) block_->state.store(static_cast<std::uint32_t>(HeartbeatState::kClosed), std::memory_order_release);
}

HeartbeatWatch::Event HeartbeatWatch::update(std::uint64_t counter, HeartbeatState state, double now) {
  if (!seen_) {
    seen_ = true, last_counter_ = counter, last_change_ = now;
    return Event::kNone;
  }
  const bool moved = counter != last_counter_;
  if (moved) last_counter_ = counter, last_change_ = now;
  if (state == HeartbeatState::kClosed) {
    const bool was_armed = armed_;
    armed_ = false, lost_ = false;
    return was_armed ? Event::kClosed : Event::kNone;
  }
  if (state != HeartbeatState::kRunning) return Event::kNone;
  if (moved) {
    if (lost_) {
      lost_ = false, armed_ = true;
      return Event::kResumed;
    }
    if (!armed_) {
      armed_ = true;
      return Event::kArmed;
    }
    return Event::kNone;
  }
  if (armed_ && !lost_ && now - last_change_ >= timeout_) {
    lost_ = true, armed_ = false, silence_ = now - last_change_;
    return Event::kLost;
  }
  return Event::kNone;
}

}  // namespace xystage_driver
