#include "bb/interrupt.hpp"

#include <atomic>

namespace bb {
namespace {
// Lock-free, so it may be stored from a signal handler.
std::atomic<bool> g_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "a signal handler must be able to raise the interrupt");
}  // namespace

void request_interrupt() noexcept { g_requested.store(true, std::memory_order_relaxed); }
bool interrupt_requested() noexcept { return g_requested.load(std::memory_order_relaxed); }
void clear_interrupt() noexcept { g_requested.store(false, std::memory_order_relaxed); }

}  // namespace bb
