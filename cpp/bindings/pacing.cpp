#include "pacing.hpp"

#include <pybind11/pybind11.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <thread>

#include "bb/errors.hpp"
#include "bb/interrupt.hpp"

namespace bbpy {

void check_realtime_factor(const char* where, double factor) {
  if (factor == 0.0 || (factor >= kRealtimeMin && factor <= kRealtimeMax)) return;
  char expected[128];
  std::snprintf(expected, sizeof expected, "a factor between %g and %g (simulated s per wall s), or 0: unpaced",
                kRealtimeMin, kRealtimeMax);
  throw bb::ParameterError(where, "realtime", factor, expected);
}

bool sleep_until_interruptible(std::chrono::steady_clock::time_point deadline, bool (*give_up)(const void*),
                               const void* context) {
  using Clock = std::chrono::steady_clock;
  std::optional<pybind11::gil_scoped_release> release;
  if (PyGILState_Check() != 0) release.emplace();
  for (;;) {
    if (bb::interrupt_requested() || (give_up != nullptr && give_up(context))) return false;
    const Clock::time_point now = Clock::now();
    if (now >= deadline) return true;
    // The last slice sleeps to the deadline itself, so slicing adds nothing to the wake-up's lateness.
    std::this_thread::sleep_until(std::min(deadline, now + kPacingSlice));
    if (Clock::now() >= deadline) return true;
  }
}

double PacingStats::wake_lateness_quantile(double q) const {
  std::int64_t total = 0;
  for (std::int64_t n : wake_lateness) total += n;
  if (total == 0) return 0.0;
  const auto wanted = static_cast<std::int64_t>(q * static_cast<double>(total - 1)) + 1;
  std::int64_t seen = 0;
  for (std::size_t i = 0; i <= kBins; ++i) {
    seen += wake_lateness[i];
    if (seen >= wanted) return static_cast<double>(i + 1) * kBinSeconds;
  }
  return static_cast<double>(kBins + 1) * kBinSeconds;
}

}  // namespace bbpy
