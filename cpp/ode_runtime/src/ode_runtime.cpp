#include "bb/ode_runtime.hpp"

#include <ode/ode.h>

#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <string>

#include "bb/physics_engine_error.hpp"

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

}  // namespace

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
