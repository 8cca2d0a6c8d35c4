// A process-wide interrupt request: what Ctrl-C means to a run.
//
// A signal handler raises it (request_interrupt is async-signal-safe); the
// engine ends the run as Interrupted after the step in which it was seen;
// a block that waits on something outside the process (a transport waiting
// for its peer) polls it while it waits and throws RunInterrupted, which the
// engine reports as Interrupted too, not as an error. In every case
// terminate runs and the log up to the last completed step is kept.
//
// Whoever installs a handler clears the request when it starts a run, so a
// Ctrl-C meant for one run never ends the next.
#pragma once

#include <stdexcept>

namespace bb {

void request_interrupt() noexcept;  // async-signal-safe
bool interrupt_requested() noexcept;
void clear_interrupt() noexcept;

// For an executable (cartpole_sim, urdf_sim): clears the request and routes
// SIGINT to request_interrupt, once: the handler resets itself, so a second
// Ctrl-C ends the process at once. No SA_RESTART, so a blocking wait
// returns EINTR and looks at the request. Not for a process whose SIGINT
// belongs to someone else (Python: the bindings chain to its handler).
void route_sigint_to_interrupt() noexcept;

// Thrown by a block that gave up waiting because an interrupt was requested.
class RunInterrupted : public std::runtime_error {
 public:
  RunInterrupted() : std::runtime_error("interrupted") {}
};

}  // namespace bb
