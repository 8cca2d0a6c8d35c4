// The Python side of pacing (bb/block_api/pacer.hpp has the pacer, its
// bounds and its stats): a pacing wait that lets the GIL go, shared by a
// plain run's pacer (run_guard.cpp) and the viewer's link (live_link.cpp).
#pragma once

#include <chrono>

#include "bb/block_api/pacer.hpp"

namespace bbpy {

// Sleeps until `deadline` without holding the GIL (a diagram with Python
// blocks runs holding it; other threads need it meanwhile), in slices of
// bb::kPacingSlice. After each slice it gives up if bb::interrupt_requested()
// (which the run's SIGINT handler raises in front of Python's), or
// `give_up(context)` (may be null) says so. True: slept to the deadline.
bool sleep_until_interruptible(bb::PacingClock::time_point deadline, bool (*give_up)(const void*) = nullptr,
                               const void* context = nullptr);

// bb::Pacer's wait from Python: sleep_until_interruptible with no give_up.
bool sleep_without_gil(bb::PacingClock::time_point deadline, const void* context);

}  // namespace bbpy
