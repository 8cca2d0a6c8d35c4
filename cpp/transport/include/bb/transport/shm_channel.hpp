// A POSIX shared-memory channel between one plant and one controller on the
// same machine: shm_open + mmap of a 1216-byte segment, sequence counters in
// std::atomic<uint32_t> words, spin then futex wait (see futex.hpp).
//
// The controller creates the segment ("/NAME", mode 0600) for its counts of
// sensor values N and actuator values M (1..kMaxValues each) and unlinks it
// when it stops; the plant opens it (waiting for it to appear) and refuses a
// segment of other counts or another version, naming both sides'. Layout, in
// the machine's byte order (both ends run on one machine), offsets in bytes
// (ShmLayout below; Python's blockbridge._shm takes them from it):
//
//     0 u32 magic          0x31534242 ("BBS1")
//     4 u32 version        3 (2 fixed N = 4, M = 1 in a 256-byte segment)
//     8 u32 size           1216
//    12 u32 state          0 being created, 1 ready, 2 closed (controller gone)
//    16 i32 controller_pid
//    20 i32 plant_pid      the attached plant, 0 none
//    24 u32 sensor_count   N, set by the controller
//    28 u32 actuator_count M, set by the controller
//   request, plant -> controller (own cache line):
//    64 u32 req_begin      = n before the plant starts writing request n
//    68 u32 req_seq        = n once request n is written       (futex word)
//    72 u32 req_waiting    1 while the controller sleeps on req_seq
//    76 u32 req_kind       1 step, 2 bye (the run ended)
//    80 u32 req_flags      bit0 first hit of a run
//    88 i64 step           major step index k
//    96 f64 t              simulation time t_k, s
//   104 f64 period         the block's sample period, s
//   112 f64 dt             the engine's base step, s
//   reply, controller -> plant (own cache line):
//   128 u32 rep_seq        = n once the reply to request n is written (futex word)
//   132 u32 rep_waiting    1 while the plant sleeps on rep_seq
//   136 u32 rep_flags      bit0 stop requested, bit1 controller failed
//   144 f64 rep_period     the controller's own sample period, s (0: none);
//                          the plant adopts it or refuses a mismatch
//   192 f64[64] sensors    the request's values; the first N are used
//   704 f64[64] actuators  the reply's values; the first M are used
//
// Protocol (n counts requests, wrapping at 2^32; the first is req_seq + 1):
//   plant:      req_begin = n; [release fence]; write kind, flags, step, t,
//               period, dt, sensors; store_and_wake(req_seq, n, req_waiting);
//               then wait until rep_seq == n (a change to another value is a
//               late reply to a request that timed out: count it, wait on).
//   controller: wait until req_seq != last; s = req_seq [acquire]; copy the
//               request; [acquire fence]; if req_begin != s the plant began
//               a newer request while we copied (it gave up on s): copy again.
//               Compute; write rep_flags, rep_period, actuators;
//               store_and_wake(rep_seq, s, rep_waiting); last = s.
// A side that sleeps checks between slices that the other's pid is alive,
// and the plant also that state != closed, so a peer that died ends the
// wait at once, not at the timeout.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "bb/transport/codec.hpp"
#include "bb/transport/counters.hpp"
#include "bb/transport/futex.hpp"

namespace bb::transport {

constexpr std::uint32_t kShmMagic = 0x31534242u;  // "BBS1"
constexpr std::uint32_t kShmVersion = 3;
enum ShmState : std::uint32_t { kShmCreating = 0, kShmReady = 1, kShmClosed = 2 };

struct ShmLayout {
  std::uint32_t magic;
  std::uint32_t version;
  std::uint32_t size;
  std::atomic<std::uint32_t> state;
  std::int32_t controller_pid;
  std::atomic<std::int32_t> plant_pid;
  std::uint32_t sensor_count;
  std::uint32_t actuator_count;
  std::uint8_t pad0[32];

  std::atomic<std::uint32_t> req_begin;
  std::atomic<std::uint32_t> req_seq;
  std::atomic<std::uint32_t> req_waiting;
  std::uint32_t req_kind;
  std::uint32_t req_flags;
  std::uint32_t pad1;
  std::int64_t step;
  double t;
  double period;
  double dt;
  std::uint8_t pad2[8];

  std::atomic<std::uint32_t> rep_seq;
  std::atomic<std::uint32_t> rep_waiting;
  std::uint32_t rep_flags;
  std::uint32_t pad3;
  double rep_period;
  std::uint8_t pad4[40];

  double sensors[kMaxValues];
  double actuators[kMaxValues];
};

// "/name" from "name" or "/name"; ParameterError naming `owner` unless it is
// 1..200 characters of [A-Za-z0-9._-].
std::string shm_name(const std::string& name, const std::string& owner, const std::string& parameter);

// A mapping of the segment (RAII). The creator unlinks it on destruction.
class ShmSegment {
 public:
  // The controller's end: a new segment for `shape`, state ready. A leftover
  // segment whose controller is dead is replaced; a live one is a TransportError.
  static ShmSegment create(const std::string& name, const Shape& shape);
  // The plant's end: TransportError if `name` does not exist (yet), is
  // not a blockbridge segment of this version (the message names both
  // versions), or is not private to this user (owned by another uid, or
  // group/other permission bits set).
  static ShmSegment open(const std::string& name);
  // As open(), but an empty optional when `name` does not exist.
  static std::optional<ShmSegment> open_if_exists(const std::string& name);

  ShmSegment(ShmSegment&& other) noexcept;
  ShmSegment& operator=(ShmSegment&& other) noexcept;
  ShmSegment(const ShmSegment&) = delete;
  ShmSegment& operator=(const ShmSegment&) = delete;
  ~ShmSegment();

  ShmLayout& layout() const { return *layout_; }
  const std::string& name() const { return name_; }

 private:
  ShmSegment(std::string name, ShmLayout* layout, bool owner) : name_(std::move(name)), layout_(layout), owner_(owner) {}
  void release();
  std::string name_;
  ShmLayout* layout_ = nullptr;
  bool owner_ = false;
};

// Whether process `pid` exists (0: no process, reported as gone).
bool process_alive(std::int32_t pid);

// The plant's side of the protocol.
class ShmPlantEnd {
 public:
  enum class Wait { Reply, Timeout, ControllerGone, Interrupted };
  // Attaches (plant_pid); TransportError if another live plant is attached.
  explicit ShmPlantEnd(ShmSegment segment);
  ~ShmPlantEnd();  // detaches
  ShmPlantEnd(const ShmPlantEnd&) = delete;
  ShmPlantEnd& operator=(const ShmPlantEnd&) = delete;

  // Writes the request and wakes the controller; returns its number n.
  std::uint32_t post(const Request& r);
  // Waits for the reply to request n; counts late replies. Interrupted:
  // bb::interrupt_requested() (Ctrl-C) while it waited.
  Wait wait_reply(std::uint32_t n, Clock::time_point deadline, std::int64_t spin_ns, Reply& out,
                  TransportCounters& counters);
  const ShmSegment& segment() const { return segment_; }
  // The counts the controller made the segment for.
  Shape shape() const;

 private:
  ShmSegment segment_;
  std::uint32_t last_ = 0;        // the last request posted
  std::uint32_t last_reply_ = 0;  // the last rep_seq seen
};

// The controller's side of the protocol.
class ShmControllerEnd {
 public:
  enum class Wait { Request, Timeout, PlantGone, Interrupted };
  // Creates the segment for `shape`.
  explicit ShmControllerEnd(const std::string& name, const Shape& shape = {});
  ~ShmControllerEnd();                                 // state closed, wakes the plant
  ShmControllerEnd(const ShmControllerEnd&) = delete;
  ShmControllerEnd& operator=(const ShmControllerEnd&) = delete;

  // Waits for the next request; `n` is its number. PlantGone: the attached
  // plant process exited.
  Wait wait_request(Clock::time_point deadline, std::int64_t spin_ns, Request& out, std::uint32_t& n);
  // Writes the first shape().actuators values of r.
  void reply(std::uint32_t n, const Reply& r);
  const ShmSegment& segment() const { return segment_; }
  const Shape& shape() const { return shape_; }

 private:
  ShmSegment segment_;
  Shape shape_;
  std::uint32_t last_ = 0;
};

}  // namespace bb::transport
