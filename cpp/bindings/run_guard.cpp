#include "run_guard.hpp"

#include "bb/block_api/interrupt.hpp"
#include "pacing.hpp"

#include <pybind11/pybind11.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <optional>

namespace bbpy {

namespace py = pybind11;

namespace {
using Clock = std::chrono::steady_clock;

// Polls Python's signal handlers; keeps the exception one of them raised.
class PythonSignals : public bb::StepMonitor {
 public:
  bool after_step(std::int64_t /*step*/, double /*t*/) override {
    if (PyErr_CheckSignals() == 0) return false;
    pending.emplace();  // fetches (and clears) the error indicator
    return true;
  }
  std::optional<py::error_already_set> pending;
};

// A bar on stderr, redrawn ~5 times a second once the run has taken 1 s.
class ProgressBar : public bb::StepMonitor {
 public:
  explicit ProgressBar(std::int64_t steps) : steps_(steps) {}
  ~ProgressBar() override {
    if (shown_) std::fputs("\n", stderr);
  }
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  bool after_step(std::int64_t step, double /*t*/) override {
    if ((step & 1023) != 0 && step + 1 != steps_) return false;  // read the clock rarely
    const auto now = Clock::now();
    if (now - start_ < std::chrono::seconds(1) || (now - last_ < std::chrono::milliseconds(200) && step + 1 != steps_)) {
      return false;
    }
    last_ = now;
    shown_ = true;
    const double done = static_cast<double>(step + 1) / static_cast<double>(steps_);
    char bar[31];
    const int filled = static_cast<int>(done * 30.0);
    for (int i = 0; i < 30; ++i) bar[i] = i < filled ? '#' : '.';
    bar[30] = '\0';
    std::fprintf(stderr, "\r[%s] %3.0f%%  step %lld / %lld", bar, done * 100.0, static_cast<long long>(step + 1),
                 static_cast<long long>(steps_));
    std::fflush(stderr);
    return false;
  }

 private:
  std::int64_t steps_;
  bool shown_ = false;
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_ = start_;
};

// Calls each monitor; stops when any asks to.
class Monitors : public bb::StepMonitor {
 public:
  void add(bb::StepMonitor* m) {
    if (count_ < kMax) items_[count_++] = m;
  }
  bool after_step(std::int64_t step, double t) override {
    bool stop = false;
    for (std::size_t i = 0; i < count_; ++i) stop = items_[i]->after_step(step, t) || stop;
    return stop;
  }

 private:
  static constexpr std::size_t kMax = 4;
  bb::StepMonitor* items_[kMax] = {};
  std::size_t count_ = 0;
};

std::atomic<bb::InterruptFlag*> g_sigint_target{nullptr};

extern "C" void raise_interrupt_flag(int /*signal*/) {
  bb::request_interrupt();  // also wakes a transport block waiting on its peer
  if (bb::InterruptFlag* flag = g_sigint_target.load()) flag->raise();
}

// Python's own C-level SIGINT handler, while ChainedSigint is installed.
void (*g_python_sigint)(int) = nullptr;
std::atomic<int> g_sigints_this_run{0};
static_assert(std::atomic<int>::is_always_lock_free, "used from a signal handler");

extern "C" void request_then_python(int signal) {
  bb::request_interrupt();
  // The first Ctrl-C ends the run after its step, so terminate then runs
  // whole (a KeyboardInterrupt pending in Python would strike inside it); a
  // second one is Python's at once, for a callback that never returns.
  if (g_sigints_this_run.fetch_add(1) >= 1 && g_python_sigint != nullptr) g_python_sigint(signal);
}

bool python_handles_sigint_here() {
  py::module_ threading = py::module_::import("threading");
  py::module_ signal = py::module_::import("signal");
  const bool main_thread = threading.attr("current_thread")().is(threading.attr("main_thread")());
  return main_thread && signal.attr("getsignal")(signal.attr("SIGINT")).is(signal.attr("default_int_handler"));
}

}  // namespace

ChainedSigint::ChainedSigint() {
  if (!python_handles_sigint_here()) return;
  struct sigaction current {};
  if (sigaction(SIGINT, nullptr, &current) != 0 || (current.sa_flags & SA_SIGINFO) != 0 ||
      current.sa_handler == SIG_DFL || current.sa_handler == SIG_IGN) {
    return;
  }
  g_python_sigint = current.sa_handler;
  g_sigints_this_run.store(0);
  struct sigaction action = current;
  action.sa_handler = request_then_python;
  active_ = sigaction(SIGINT, &action, &saved_) == 0;
}

ChainedSigint::~ChainedSigint() {
  if (active_) sigaction(SIGINT, &saved_, nullptr);
}

namespace {

// Routes SIGINT to `flag` while alive, if this is the main thread and
// Python's own handler is installed; restores the previous handler.
class ScopedSigint {
 public:
  explicit ScopedSigint(bb::InterruptFlag& flag) {
    if (!python_handles_sigint_here()) return;
    struct sigaction action {};
    action.sa_handler = raise_interrupt_flag;
    sigemptyset(&action.sa_mask);
    g_sigint_target.store(&flag);
    active_ = sigaction(SIGINT, &action, &saved_) == 0;
  }
  ~ScopedSigint() {
    if (!active_) return;
    sigaction(SIGINT, &saved_, nullptr);
    g_sigint_target.store(nullptr);
  }
  ScopedSigint(const ScopedSigint&) = delete;
  ScopedSigint& operator=(const ScopedSigint&) = delete;

 private:
  bool active_ = false;
  struct sigaction saved_ {};
};
}  // namespace

bb::RunResult run_from_python(bb::Engine& engine, std::int64_t steps, bool has_python_blocks,
                              const RunOptions& options, bb::PacingStats& pacing) {
  Monitors monitors;
  std::optional<bb::Pacer> pacer;
  std::optional<ProgressBar> progress;
  if (options.realtime_factor > 0.0) {
    // Each step held until its end time / factor; a Ctrl-C during the wait
    // ends the run there (the step itself is complete).
    monitors.add(&pacer.emplace("run", options.realtime_factor, engine.dt(), pacing, sleep_without_gil));
  }
  if (options.progress) monitors.add(&progress.emplace(steps));
  if (options.live != nullptr) {
    options.live->begin_run();
    monitors.add(options.live);
  }
  // A reset or stop from the viewer is the user's wish, not an interruption.
  auto viewer_stop = [&options](bb::RunResult& r) {
    if (options.live == nullptr || r.kind != bb::StopKind::Interrupted) return false;
    std::string reason = options.live->take_stop_reason();
    if (reason.empty()) return false;
    r.kind = bb::StopKind::StopRequested;
    r.reason = std::move(reason);
    return true;
  };

  bb::clear_interrupt();  // a Ctrl-C meant for an earlier run does not end this one
  if (has_python_blocks) {
    PythonSignals signals;
    monitors.add(&signals);
    bb::RunResult r;
    {
      ChainedSigint chain;
      r = engine.run_steps(steps, &monitors, options.resume);
    }
    if (signals.pending) throw *signals.pending;
    if (viewer_stop(r)) return r;
    if (r.kind == bb::StopKind::Interrupted) {
      // Seen by the engine or a waiting block before Python ran its handler:
      // let it raise now (KeyboardInterrupt), or raise one.
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      PyErr_SetNone(PyExc_KeyboardInterrupt);
      throw py::error_already_set();
    }
    return r;
  }
  bb::InterruptFlag flag;
  monitors.add(&flag);
  bb::RunResult r;
  {
    ScopedSigint route(flag);
    py::gil_scoped_release release;
    r = engine.run_steps(steps, &monitors, options.resume);
  }
  if (viewer_stop(r)) return r;
  if (r.kind == bb::StopKind::Interrupted) {
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  return r;
}

}  // namespace bbpy
