// ODE's process-wide and per-thread set-up, done once each.
#pragma once

namespace bb {

// Initializes ODE once per process (with blockbridge's error, debug and
// message handlers: see ode_runtime.cpp) and its per-thread data once per
// thread.
void ensure_ode_ready();

}  // namespace bb
