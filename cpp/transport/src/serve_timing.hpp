// Timing shared by the controller-side servers' request loops.
#pragma once

#include <algorithm>
#include <chrono>

#include "bb/transport/deadline.hpp"
#include "bb/transport/server.hpp"

namespace bb::transport::detail {

// The idle deadline, saturating (an idle_timeout of 1e300 s waits forever).
inline Clock::time_point idle_deadline_from_now(const ServeLimits& limits) {
  return deadline_after(Clock::now(), limits.idle_timeout);
}

// How long the next wait for a request may last: until the idle deadline, or
// 5 ms when a cancel flag must be polled.
inline Clock::time_point next_wait(Clock::time_point idle_deadline, const ServeLimits& limits) {
  constexpr auto kCancelPoll = std::chrono::milliseconds(5);
  return limits.cancel != nullptr ? std::min(idle_deadline, Clock::now() + kCancelPoll) : idle_deadline;
}

}  // namespace bb::transport::detail
