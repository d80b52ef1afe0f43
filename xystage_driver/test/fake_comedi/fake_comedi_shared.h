// The fake libcomedi's shared-memory block (test tree only): what a test, the guard's test or a second
// process sees of the fake NI-6221 while a driver drives it. One block per fake device, in the file
// $FAKE_COMEDI_SHM (default /dev/shm/fake_comedi_<basename of the device file>). Fixed layout, every field
// naturally aligned and lock-free, so that Python (struct.unpack_from at the offsets below) reads it too.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace fake_comedi {

constexpr std::uint32_t kMagic = 0x46434d31;  // "FCM1"
constexpr int kAiChannels = 16;
constexpr int kAoChannels = 2;

/// Faults a test can switch on at run time (FAKE_COMEDI_FAULT sets them at comedi_open; tests may store them
/// later). A channel of -1 means none.
// Each fault names a channel as channel + 1, 0 = none: a zero-filled block (a new file) has no faults, and so
// does every moment of a writer that zero-fills before it stores. Python's struct.pack_into does exactly that:
// with "channel, -1 = none" every test's set_fault() made AI0 unreadable and AO0 unwritable for a few calls.
struct Faults {
  std::atomic<std::int32_t> read_error_channel_plus_one{0};   ///< comedi_data_read of this AI channel fails (EIO)
  std::atomic<std::int32_t> stuck_channel_plus_one{0};        ///< this AI channel repeats its last code
  std::atomic<std::int32_t> write_error_channel_plus_one{0};  ///< comedi_data_write of this AO channel fails (EIO)
  std::atomic<std::int32_t> reserved{0};
};

/// One edge of a DIO output line, as the fake saw it written.
struct DioEdge {
  std::uint32_t line;        ///< DIO line
  std::uint32_t level;       ///< 1 rising, 0 falling
  std::uint64_t cycle;       ///< 0-based count of the cycles that wrote AO0 before it (this cycle's write list)
  std::int64_t scan;         ///< hardware timing: the newest scan the reader had taken (the loop's sample index); -1
  std::uint64_t plant_step;  ///< the plant's sample at the write
};
constexpr int kEdges = 1024;  ///< edges kept (the first kEdges; edge_count goes on counting)

struct SharedBlock {
  std::uint32_t magic;                                 // offset 0
  std::uint32_t version;                               // 4
  std::atomic<std::uint32_t> ao_code[kAoChannels];     // 8, 12: last DAC code written per AO channel
  std::atomic<std::uint64_t> ao_writes[kAoChannels];   // 16, 24: comedi_data_write calls per AO channel
  std::atomic<std::int64_t> ao_write_ns[kAoChannels];  // 32, 40: CLOCK_MONOTONIC ns of the last write
  std::atomic<std::uint32_t> ai_code[kAiChannels];     // 48..111: last ADC code read per AI channel
  std::atomic<std::uint64_t> plant_steps;              // 112: plant samples advanced (wall time / Ts)
  std::atomic<std::uint64_t> dropped_steps;            // 120: samples skipped after a stall (resync)
  std::atomic<double> true_position[2];                // 128, 136: m, noise-free plant output X, Y
  std::atomic<double> ao_volts[kAoChannels];           // 144, 152: V the fake DAC actually outputs
  Faults faults;                                       // 160..175
  std::atomic<std::uint64_t> io_calls;                 // 176: the I/O calls that are one ioctl each on a board
  std::atomic<std::uint64_t> plant_ns;                 // 184: ns spent advancing the plant inside those calls
  std::atomic<std::uint64_t> ai_conversions;           // 192: analog-input samples converted
  std::atomic<std::uint32_t> dio_state;                // 200: the DIO subdevice's 24 lines (1 = high)
  std::atomic<std::uint32_t> dio_outputs;              // 204: the lines configured as outputs
  std::atomic<double> ai_volts[kAiChannels];           // 208..335: V a test applies to AI2..AI15 (aux inputs)
  std::atomic<std::uint64_t> edge_count;               // 336: DIO output edges seen
  DioEdge edges[kEdges];                               // 344: the first kEdges of them
};
static_assert(offsetof(SharedBlock, ao_code) == 8, "layout");
static_assert(offsetof(SharedBlock, ai_code) == 48, "layout");
static_assert(offsetof(SharedBlock, plant_steps) == 112, "layout");
static_assert(offsetof(SharedBlock, ao_volts) == 144, "layout");
static_assert(offsetof(SharedBlock, faults) == 160, "layout");
static_assert(offsetof(SharedBlock, io_calls) == 176, "layout");
static_assert(offsetof(SharedBlock, dio_state) == 200, "layout");
static_assert(offsetof(SharedBlock, ai_volts) == 208, "layout");
static_assert(offsetof(SharedBlock, edges) == 344 && sizeof(DioEdge) == 32, "layout");
static_assert(std::atomic<std::uint64_t>::is_always_lock_free && std::atomic<double>::is_always_lock_free,
              "the block is shared between processes: its atomics must be lock-free");

}  // namespace fake_comedi
