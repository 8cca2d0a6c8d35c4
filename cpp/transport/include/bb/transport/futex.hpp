// Waiting on a 32-bit word in shared memory: spin briefly, then sleep on a
// futex (syscall SYS_futex, shared between processes: not FUTEX_PRIVATE).
//
// The waiter announces itself in a `waiting` word before it sleeps, so the
// other side only makes the wake syscall when someone sleeps:
//   waker:  word.store(new, seq_cst);  if (waiting.load(seq_cst)) futex_wake(word)
//   waiter: waiting.store(1, seq_cst); while (word == old) futex_wait(word, old);
//           waiting.store(0)
// futex_wait returns at once when the word no longer holds `old`, so a wake
// cannot be lost between the check and the sleep. Sleeps are cut into
// slices (kSliceNs) so a peer that died is noticed, and a peer that cannot
// order its store before its load (Python) costs at most one slice.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>

namespace bb::transport {

using Clock = std::chrono::steady_clock;

constexpr std::int64_t kSliceNs = 2'000'000;    // 2 ms
constexpr std::int64_t kPauseSpinNs = 5'000;     // then sched_yield between looks

static_assert(std::atomic<std::uint32_t>::is_always_lock_free, "futex words must be lock-free");

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield" ::: "memory");
#endif
}

// Sleeps while *word == expected, for at most timeout_ns (> 0).
void futex_wait(std::atomic<std::uint32_t>* word, std::uint32_t expected, std::int64_t timeout_ns);
void futex_wake(std::atomic<std::uint32_t>* word);

enum class WaitStatus { Changed, Timeout, PeerGone, Interrupted };

// Returns false when the peer is gone (checked between sleep slices).
using PeerAlive = bool (*)(const void* context);

// Waits until word != old (Changed), the deadline passes (Timeout),
// `alive` says the peer is gone (PeerGone) or bb::interrupt_requested()
// (Interrupted: Ctrl-C; looked at between sleep slices, and a signal ends a
// slice at once). Spins up to spin_ns first (the
// first kPauseSpinNs with the pause instruction, then yielding the core).
WaitStatus wait_for_change(std::atomic<std::uint32_t>& word, std::uint32_t old, std::atomic<std::uint32_t>& waiting,
                           Clock::time_point deadline, std::int64_t spin_ns, PeerAlive alive = nullptr,
                           const void* context = nullptr);

// Stores `value` into `word` and wakes a sleeper announced in `waiting`.
void store_and_wake(std::atomic<std::uint32_t>& word, std::uint32_t value, std::atomic<std::uint32_t>& waiting);

}  // namespace bb::transport
