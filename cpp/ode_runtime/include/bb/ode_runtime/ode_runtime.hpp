// ODE's process-wide and per-thread set-up, done once each, and the step
// working memory each thread's worlds share.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>

struct dxWorld;                    // ODE's world (dWorldID)
struct dxThreadingImplementation;  // ODE's step-threading object (dThreadingImplementationID)

namespace bb {

// Initializes ODE once per process (with blockbridge's error, debug and
// message handlers: see ode_runtime.cpp) and its per-thread data once per
// thread.
void ensure_ode_ready();

// ODE keeps a working memory per world for its step (tens of kB, reserved
// for the largest step so far). Stepping N worlds in turn from one thread
// (a batch) would walk N such arenas a step; instead every world stepped on
// a thread uses that thread's one arena (dWorldUseSharedWorkingMemory),
// which stays in cache. The arena is scratch space, so results do not
// depend on the sharing.
//
// ODE's arena is not thread-safe: binding a world to it, stepping in it and
// destroying a world bound to it (which releases the world's reservations in
// it) must not overlap. A world can be destroyed on any thread (Python's
// garbage collector runs on whichever thread allocates: a Dask worker's
// event loop frees a sample's plant while its task thread steps the next),
// so every such operation holds the arena's lock: uncontended, and so
// cheap, but for that rare overlap.
//
// ODE's built-in step-threading object is one per process and not thread
// safe, so each world gets its own (give_own_threading). ODE's shared
// memory locks itself through the first world that stepped in it and keeps
// a pointer to it: each arena is first stepped by a world of its own, never
// by a plant, so a plant can move between threads and be destroyed
// anywhere without leaving an arena pointing at it.
struct ArenaBinding {
  std::uint64_t serial = 0;           // the arena's (0: not bound yet)
  std::shared_ptr<std::mutex> lock;   // the arena's lock, alive as long as a world is bound to it
  dxThreadingImplementation* threading = nullptr;  // the world's own (give_own_threading)
};

// Gives a new world its own step-threading object, kept in `bound` and
// freed by destroy_world.
void give_own_threading(dxWorld* world, ArenaBinding& bound);

// Call before each dWorldStep and hold the lock it returns across the step:
// `bound` is the world's own record of the arena it is bound to; it is
// rebound to this thread's when the thread changes.
[[nodiscard]] std::unique_lock<std::mutex> use_thread_working_memory(dxWorld* world, ArenaBinding& bound);

// Destroys a world (dWorldDestroy) under its arena's lock, then its own
// threading object.
void destroy_world(dxWorld* world, ArenaBinding& bound) noexcept;

// After ODE abandoned a step on this thread with an error, its arena may be
// left half in use: the thread takes a fresh one, and every world bound to
// the old one rebinds at its next step (the failed world, never stepped
// again, keeps the old one alive).
void abandon_thread_working_memory() noexcept;

}  // namespace bb
