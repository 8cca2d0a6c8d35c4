// Pacing a run to the wall clock, and what it measured. No Python: the
// C++ executables pace with it (a SIGINT handler raising bb::interrupt),
// and so do the Python bindings (a plain run, the viewer's link), which
// hand it a wait that lets the GIL go.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>

#include "bb/block_api/engine.hpp"

namespace bb {

// The real-time factors a run may be paced at (simulated seconds per wall
// second; 0 means unpaced). Below the minimum a step of a usual dt would
// take minutes of wall clock; above the maximum pacing is meaningless (no
// loop keeps up). Bounded, a deadline ((t + dt) / factor) stays far inside
// the clock's range for any run that can finish.
constexpr double kRealtimeMin = 1e-3;
constexpr double kRealtimeMax = 1e3;

// True if `factor` may pace a run: within [kRealtimeMin, kRealtimeMax].
constexpr bool realtime_factor_in_range(double factor) {
  return factor >= kRealtimeMin && factor <= kRealtimeMax;
}

// A ParameterError (naming `where`'s realtime) unless `factor` is 0 or
// within [kRealtimeMin, kRealtimeMax].
void check_realtime_factor(const char* where, double factor);

// A pacing wait is cut into slices this long: between them it asks whether
// the run was interrupted, so a slow factor never outlasts a Ctrl-C by more
// than a slice.
constexpr std::chrono::milliseconds kPacingSlice{20};

using PacingClock = std::chrono::steady_clock;

// Sleeps until `deadline` in slices of kPacingSlice, asking
// `interrupted(context)` before each. True: slept to the deadline; false:
// `interrupted` said so first. A function pointer and a context, not a
// std::function: a paced step allocates nothing.
bool sleep_until_sliced(PacingClock::time_point deadline, bool (*interrupted)(const void*), const void* context);

// The wait a pacer uses unless told otherwise: sliced, giving up on
// bb::interrupt_requested() (which the executables' SIGINT handler raises).
bool sleep_until_unless_interrupted(PacingClock::time_point deadline, const void* context);

struct PacingStats {
  using Clock = PacingClock;
  // Wake-up lateness histogram: bin i holds steps that started between
  // i and i+1 bin widths after their slot; the last bin, anything later.
  static constexpr std::size_t kBins = 500;
  static constexpr double kBinSeconds = 10e-6;

  std::int64_t overruns = 0;    // steps that finished after their wall-clock deadline
  double worst_lateness = 0.0;  // seconds, of those
  std::array<std::int64_t, kBins + 1> wake_lateness{};
  double worst_wake_lateness = 0.0;  // seconds
  // The loop's own clock, in wall and in simulated time: from the first
  // paced step's deadline to when the last one was done (slept to its
  // deadline, or late). Never shorter than the simulated span / factor; a
  // run's own set-up and teardown lie outside it.
  Clock::time_point first{}, last{};
  double t_first = 0.0, t_last = 0.0;
  bool started = false;

  // Simulated seconds per wall second from the first paced step to the last.
  double achieved_factor() const {
    const double wall = started ? std::chrono::duration<double>(last - first).count() : 0.0;
    return wall > 0.0 ? (t_last - t_first) / wall : 0.0;
  }
  // The q-quantile (0..1) of how late steps started after their slot, in
  // seconds (to the bin's upper edge; 0 if no step was paced).
  double wake_lateness_quantile(double q) const;
  void reset() { *this = PacingStats{}; }

  // Called after a step that ended (simulated) at t_done and was due then
  // at `deadline`: counts it late, or sleeps (sleep(deadline), true if it
  // slept that long) until then and records how late the wake-up was. `now`
  // is the step's end. False: the sleep gave up early (an interrupt); that
  // wake-up is not a pacing figure.
  template <class Sleep>
  bool pace(Clock::time_point now, Clock::time_point deadline, double t_done, const Sleep& sleep) {
    bool slept = true;
    if (now > deadline) {
      ++overruns;
      const double late = std::chrono::duration<double>(now - deadline).count();
      if (late > worst_lateness) worst_lateness = late;
      last = now;
    } else if (sleep(deadline)) {
      last = Clock::now();
      const double woke = std::chrono::duration<double>(last - deadline).count();
      if (woke > worst_wake_lateness) worst_wake_lateness = woke;
      const auto bin = static_cast<std::size_t>(woke / kBinSeconds);
      ++wake_lateness[bin < kBins ? bin : kBins];
    } else {
      last = Clock::now();
      slept = false;
    }
    t_last = t_done;
    if (!started) {  // the loop's clock starts at the first step's deadline
      started = true;
      first = deadline;
      t_first = t_done;
    }
    return slept;
  }
};

// A step monitor that holds each step until the wall clock reaches its end
// time / factor, counted from the pacer's construction; a wait that gives
// up (an interrupt) ends the run there as Interrupted (the step itself is
// complete, so terminate and the log see a whole step).
class Pacer : public StepMonitor {
 public:
  // How the pacer waits for a deadline: true if it slept that long.
  using Sleep = bool (*)(PacingClock::time_point deadline, const void* context);

  // ParameterError (naming `where`) unless factor is within
  // [kRealtimeMin, kRealtimeMax]; dt is the engine's base step.
  Pacer(const char* where, double factor, double dt, PacingStats& stats,
        Sleep sleep = sleep_until_unless_interrupted, const void* context = nullptr);
  bool after_step(std::int64_t step, double t) override;

 private:
  double factor_, dt_;
  PacingStats& stats_;
  Sleep sleep_;
  const void* context_;
  PacingClock::time_point start_ = PacingClock::now();
};

}  // namespace bb
