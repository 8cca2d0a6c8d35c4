// How a run is driven from Python: the GIL, Ctrl-C, pacing and progress.
//
// A diagram with Python blocks runs with the GIL held throughout (never
// released and re-taken per step; only a pacing wait lets it go) and polls
// Python's signal handlers once per step, so Ctrl-C stops it within a step. A diagram of C++ blocks only
// releases the GIL once around the whole run; on the main thread a
// temporary SIGINT handler raises the engine's interrupt flag. Either way
// a pacing wait, however slow the factor, ends within a slice
// (bb::kPacingSlice), terminate runs and KeyboardInterrupt reaches the caller.
#pragma once

#include <csignal>
#include <cstdint>

#include "bb/block_api/engine.hpp"
#include "live_link.hpp"
#include "bb/block_api/pacer.hpp"

namespace bbpy {

struct RunOptions {
  double realtime_factor = 0.0;  // > 0: pace simulated time to factor x wall time
  bool progress = false;         // a progress bar on stderr once a run takes > 1 s
  // A viewer's link (not owned): published to, paced and changed by it; a
  // reset or stop it asks for ends the run as StopRequested, not Interrupted.
  LiveLink* live = nullptr;
  bool resume = false;  // continue the engine's last run (bb::Engine::run_steps)
};

// While alive, on the main thread with Python's own SIGINT handler
// installed: a C handler in front of Python's raises bb::request_interrupt(),
// so the engine (or a batch) stops after the step and a transport block
// waiting on its peer inside a C++ call (no bytecode runs there) gives up
// too; the caller then raises KeyboardInterrupt. A second Ctrl-C goes on to
// Python's handler (for a Python callback that never returns). Elsewhere it
// does nothing.
class ChainedSigint {
 public:
  ChainedSigint();
  ~ChainedSigint();
  ChainedSigint(const ChainedSigint&) = delete;
  ChainedSigint& operator=(const ChainedSigint&) = delete;

 private:
  bool active_ = false;
  struct sigaction saved_ {};
};

bb::RunResult run_from_python(bb::Engine& engine, std::int64_t steps, bool has_python_blocks,
                              const RunOptions& options, bb::PacingStats& pacing);

}  // namespace bbpy
