#include "bb/transport/futex.hpp"

#include <linux/futex.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <ctime>

#include "bb/block_api/interrupt.hpp"

namespace bb::transport {

namespace {
std::int64_t ns_until(Clock::time_point deadline) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now()).count();
}
}  // namespace

void futex_wait(std::atomic<std::uint32_t>* word, std::uint32_t expected, std::int64_t timeout_ns) {
  const timespec ts{static_cast<time_t>(timeout_ns / 1000000000), static_cast<long>(timeout_ns % 1000000000)};
  // Relative timeout. EAGAIN (changed), ETIMEDOUT and EINTR all mean: look again.
  ::syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), FUTEX_WAIT, expected, &ts, nullptr, 0);
}

void futex_wake(std::atomic<std::uint32_t>* word) {
  ::syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), FUTEX_WAKE, 1 << 30, nullptr, nullptr, 0);
}

WaitStatus wait_for_change(std::atomic<std::uint32_t>& word, std::uint32_t old, std::atomic<std::uint32_t>& waiting,
                           Clock::time_point deadline, std::int64_t spin_ns, PeerAlive alive, const void* context) {
  if (word.load(std::memory_order_acquire) != old) return WaitStatus::Changed;
  if (spin_ns > 0) {
    // Pause-spin first; then yield between looks, so a peer that shares
    // this core (a busy machine) gets to run instead of waiting for a tick.
    const Clock::time_point start = Clock::now();
    const Clock::time_point spin_end = std::min(deadline, start + std::chrono::nanoseconds(spin_ns));
    const Clock::time_point pause_end = std::min(spin_end, start + std::chrono::nanoseconds(kPauseSpinNs));
    for (std::uint32_t i = 1;; ++i) {
      cpu_relax();
      if (word.load(std::memory_order_acquire) != old) return WaitStatus::Changed;
      if ((i & 63u) == 0 && Clock::now() >= pause_end) break;
    }
    while (Clock::now() < spin_end) {
      ::sched_yield();
      if (word.load(std::memory_order_acquire) != old) return WaitStatus::Changed;
    }
  }
  if (interrupt_requested()) return WaitStatus::Interrupted;
  waiting.store(1, std::memory_order_seq_cst);
  WaitStatus status = WaitStatus::Changed;
  while (word.load(std::memory_order_seq_cst) == old) {
    const std::int64_t left = ns_until(deadline);
    if (left <= 0) {
      status = WaitStatus::Timeout;
      break;
    }
    futex_wait(&word, old, std::min(left, kSliceNs));
    if (word.load(std::memory_order_acquire) != old) break;
    if (interrupt_requested()) {
      status = WaitStatus::Interrupted;
      break;
    }
    if (alive != nullptr && !alive(context)) {
      status = WaitStatus::PeerGone;
      break;
    }
  }
  waiting.store(0, std::memory_order_relaxed);
  if (status != WaitStatus::Changed && word.load(std::memory_order_acquire) != old) status = WaitStatus::Changed;
  return status;
}

void store_and_wake(std::atomic<std::uint32_t>& word, std::uint32_t value, std::atomic<std::uint32_t>& waiting) {
  word.store(value, std::memory_order_seq_cst);
  if (waiting.load(std::memory_order_seq_cst) != 0) futex_wake(&word);
}

}  // namespace bb::transport
