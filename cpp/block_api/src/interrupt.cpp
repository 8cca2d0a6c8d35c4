#include "bb/block_api/interrupt.hpp"

#include <atomic>
#include <csignal>

namespace bb {
namespace {
// Lock-free, so it may be stored from a signal handler.
std::atomic<bool> g_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "a signal handler must be able to raise the interrupt");

extern "C" void request_interrupt_on_signal(int /*signal*/) { request_interrupt(); }
}  // namespace

void request_interrupt() noexcept { g_requested.store(true, std::memory_order_relaxed); }
bool interrupt_requested() noexcept { return g_requested.load(std::memory_order_relaxed); }
void clear_interrupt() noexcept { g_requested.store(false, std::memory_order_relaxed); }

void route_sigint_to_interrupt() noexcept {
  clear_interrupt();
  struct sigaction action {};
  action.sa_handler = request_interrupt_on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &action, nullptr);
}

}  // namespace bb
