#include "bb/ode_runtime/ode_runtime.hpp"

#include <ode/ode.h>
#include <ode/threading_impl.h>

#include <atomic>
#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <new>
#include <stdexcept>
#include <string>

#include "bb/ode_runtime/physics_engine_error.hpp"

namespace bb {

namespace {

std::string format_ode_message(const char* what, int errnum, const char* msg, va_list ap) {
  char text[512];
  std::vsnprintf(text, sizeof text, msg, ap);
  return std::string(what) + " " + std::to_string(errnum) + ": " + text;
}

// ODE's error and debug handlers must not return: after them ODE calls
// exit() or abort(), which would take the whole process (and its log) with
// it. ODE is C++ built with unwind tables, so an exception unwinds through
// its frames back to CartPole::advance, which abandons the step and marks
// the world for rebuilding: nothing ever steps a world left half-updated.
[[noreturn]] void throw_on_ode_error(int errnum, const char* msg, va_list ap) {
  throw PhysicsEngineError(format_ode_message("ODE error", errnum, msg, ap));
}

[[noreturn]] void throw_on_ode_debug(int errnum, const char* msg, va_list ap) {
  throw PhysicsEngineError(format_ode_message("ODE internal error", errnum, msg, ap));
}

// Messages are warnings (e.g. a badly conditioned LCP): ODE carries on.
void print_ode_message(int errnum, const char* msg, va_list ap) {
  std::fprintf(stderr, "blockbridge: %s\n", format_ode_message("ODE message", errnum, msg, ap).c_str());
}

// Threads' arenas are told apart by a serial, never reused (a thread's
// address may be reused by the next thread).
std::atomic<std::uint64_t> g_arena_serial{0};

// This thread's arena: held by a world that is never stepped but once,
// empty (the donor); the arena is reference-counted by ODE, so the worlds
// bound to it keep it when the thread ends and the donor goes. Its lock is
// shared the same way. ODE locks an arena through the threading of the
// first world that stepped in it and keeps a pointer to that world: the
// donor's one empty step makes it that world, so no plant ever is (a plant
// that did, then moved to another thread and was destroyed, left the arena
// pointing at freed memory).
struct ThreadArena {
  std::uint64_t serial = ++g_arena_serial;
  dWorldID donor = nullptr;
  ArenaBinding donor_threading;  // the donor's own threading object
  std::shared_ptr<std::mutex> lock;
  ThreadArena() = default;
  ThreadArena(const ThreadArena&) = delete;
  ThreadArena& operator=(const ThreadArena&) = delete;
  ~ThreadArena() { drop(); }
  void start() {
    lock = std::make_shared<std::mutex>();
    donor = dWorldCreate();
    give_own_threading(donor, donor_threading);
    if (dWorldStep(donor, 1.0) == 0) throw std::bad_alloc();  // makes the arena, the donor its owner
  }
  void drop() noexcept {
    if (donor != nullptr) {
      const std::lock_guard<std::mutex> hold(*lock);
      dWorldSetStepThreadingImplementation(donor, nullptr, nullptr);
      dWorldDestroy(donor);
    }
    if (donor_threading.threading != nullptr) dThreadingFreeImplementation(donor_threading.threading);
    donor_threading.threading = nullptr;
    donor = nullptr;
    lock.reset();
  }
};
thread_local ThreadArena t_arena;

}  // namespace

void give_own_threading(dxWorld* world, ArenaBinding& bound) {
  bound.threading = dThreadingAllocateSelfThreadedImplementation();
  if (bound.threading == nullptr) throw std::bad_alloc();
  dWorldSetStepThreadingImplementation(world, dThreadingImplementationGetFunctions(bound.threading), bound.threading);
}

std::unique_lock<std::mutex> use_thread_working_memory(dxWorld* world, ArenaBinding& bound) {
  ThreadArena& arena = t_arena;
  if (bound.serial == arena.serial) return std::unique_lock<std::mutex>(*bound.lock);
  if (arena.donor == nullptr) arena.start();
  if (bound.lock != nullptr) {
    // Detach first, under the old arena's lock: ODE refuses to replace a
    // world's own arena by a shared one. The arena holds nothing of the
    // world (its donor owns it), so this allocates and frees nothing.
    const std::lock_guard<std::mutex> hold(*bound.lock);
    dWorldUseSharedWorkingMemory(world, nullptr);
  }
  std::unique_lock<std::mutex> hold(*arena.lock);
  if (bound.lock == nullptr) dWorldUseSharedWorkingMemory(world, nullptr);
  if (dWorldUseSharedWorkingMemory(world, arena.donor) == 0) throw std::bad_alloc();
  bound.serial = arena.serial;
  bound.lock = arena.lock;
  return hold;
}

void destroy_world(dxWorld* world, ArenaBinding& bound) noexcept {
  {
    std::unique_lock<std::mutex> hold;
    if (bound.lock != nullptr) hold = std::unique_lock<std::mutex>(*bound.lock);
    // Releases through the world's own threading what ODE made with it
    // (its call wait) while that still exists.
    if (bound.threading != nullptr) dWorldSetStepThreadingImplementation(world, nullptr, nullptr);
    dWorldDestroy(world);
  }
  if (bound.threading != nullptr) dThreadingFreeImplementation(bound.threading);
  bound.threading = nullptr;
}

void abandon_thread_working_memory() noexcept {
  ThreadArena& arena = t_arena;
  arena.drop();
  arena.serial = ++g_arena_serial;
}

void ensure_ode_ready() {
  static std::once_flag process_once;
  std::call_once(process_once, [] {
    dSetErrorHandler(throw_on_ode_error);
    dSetDebugHandler(throw_on_ode_debug);
    dSetMessageHandler(print_ode_message);
    if (dInitODE2(0) == 0) throw std::runtime_error("ODE failed to initialize (dInitODE2)");
  });
  thread_local bool thread_ready = false;
  if (!thread_ready) {
    if (dAllocateODEDataForThread(dAllocateMaskAll) == 0) {
      throw std::runtime_error("ODE failed to allocate its per-thread data");
    }
    thread_ready = true;
  }
}

}  // namespace bb
