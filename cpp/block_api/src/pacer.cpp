#include "bb/block_api/pacer.hpp"

#include <algorithm>
#include <cstdio>
#include <thread>

#include "bb/block_api/interrupt.hpp"
#include "bb/block_api/parameter_error.hpp"

namespace bb {

void check_realtime_factor(const char* where, double factor) {
  if (factor == 0.0 || realtime_factor_in_range(factor)) return;
  char expected[128];
  std::snprintf(expected, sizeof expected, "a factor between %g and %g (simulated s per wall s), or 0: unpaced",
                kRealtimeMin, kRealtimeMax);
  throw ParameterError(where, "realtime", factor, expected);
}

bool sleep_until_sliced(PacingClock::time_point deadline, bool (*interrupted)(const void*), const void* context) {
  for (;;) {
    if (interrupted(context)) return false;
    const PacingClock::time_point now = PacingClock::now();
    if (now >= deadline) return true;
    // The last slice sleeps to the deadline itself, so slicing adds nothing to the wake-up's lateness.
    std::this_thread::sleep_until(std::min(deadline, now + kPacingSlice));
    if (PacingClock::now() >= deadline) return true;
  }
}

bool sleep_until_unless_interrupted(PacingClock::time_point deadline, const void* /*context*/) {
  return sleep_until_sliced(deadline, [](const void*) { return interrupt_requested(); }, nullptr);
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

Pacer::Pacer(const char* where, double factor, double dt, PacingStats& stats, Sleep sleep, const void* context)
    : factor_(factor), dt_(dt), stats_(stats), sleep_(sleep), context_(context) {
  if (!realtime_factor_in_range(factor)) {
    char expected[96];
    std::snprintf(expected, sizeof expected, "a factor between %g and %g (simulated s per wall s)", kRealtimeMin,
                  kRealtimeMax);
    throw ParameterError(where, "realtime", factor, expected);
  }
}

bool Pacer::after_step(std::int64_t /*step*/, double t) {
  const auto deadline =
      start_ + std::chrono::duration_cast<PacingClock::duration>(std::chrono::duration<double>((t + dt_) / factor_));
  return !stats_.pace(PacingClock::now(), deadline, t + dt_,
                      [this](PacingClock::time_point d) { return sleep_(d, context_); });
}

}  // namespace bb
