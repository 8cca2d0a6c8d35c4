// ODE's process-wide and per-thread set-up, done once each, and the step
// working memory each thread's worlds share.
#pragma once

#include <cstdint>

struct dxWorld;  // ODE's world (dWorldID)

namespace bb {

// Initializes ODE once per process (with blockbridge's error, debug and
// message handlers: see ode_runtime.cpp) and its per-thread data once per
// thread.
void ensure_ode_ready();

// ODE keeps a working memory per world for its step (tens of kB, reserved
// for the largest step so far). Stepping N worlds in turn from one thread
// (a batch) would walk N such arenas a step; instead every world stepped on
// a thread uses that thread's one arena (dWorldUseSharedWorkingMemory),
// which stays in cache. Call before each dWorldStep: `bound` is the world's
// own record of the thread it is bound to (0: none yet); it is rebound when
// the thread changes. Worlds on different threads never share one. The
// arena is scratch space, so results do not depend on the sharing.
void use_thread_working_memory(dxWorld* world, std::uint64_t& bound);

// After ODE abandoned a step on this thread with an error, its arena may be
// left half in use: the thread takes a fresh one, and every world bound to
// the old one rebinds at its next step (the failed world, never stepped
// again, keeps the old one alive).
void abandon_thread_working_memory() noexcept;

}  // namespace bb
