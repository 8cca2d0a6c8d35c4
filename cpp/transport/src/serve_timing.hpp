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

// A run belongs to the address that started it until its plant says bye
// or goes silent this long (it died): then another address may start one.
// Raw UDP has no bye, so only the silence ends its run. (Python's serve:
// SESSION_SILENCE and RAW_NEW_RUN_GAP in _serve.py, the same values.)
constexpr auto kSessionSilenceFramed = std::chrono::seconds(2);
constexpr auto kSessionSilenceRaw = std::chrono::milliseconds(500);

// The period a controller computes with: its own, else the one the plant
// asks at (0 from a plant that adopts the controller's), else the base step.
inline void settle_request_period(Request& r, const Controller& controller) {
  const double own = controller.sample_period();
  if (own > 0.0) {
    r.period = own;
  } else if (!(r.period > 0.0)) {
    r.period = r.dt;
  }
}

// How long the next wait for a request may last: until the idle deadline, or
// 5 ms when a cancel flag must be polled.
inline Clock::time_point next_wait(Clock::time_point idle_deadline, const ServeLimits& limits) {
  constexpr auto kCancelPoll = std::chrono::milliseconds(5);
  return limits.cancel != nullptr ? std::min(idle_deadline, Clock::now() + kCancelPoll) : idle_deadline;
}

}  // namespace bb::transport::detail
