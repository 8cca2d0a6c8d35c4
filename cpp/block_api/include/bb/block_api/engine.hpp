// The engine: runs a diagram in lockstep at a fixed base step.
//
// Major step k at t_k = k * dt:
//   1. outputs() of every block with a hit at t_k, in execution order (a
//      plant has no direct feedthrough, so its sensors come first);
//   2. update() of every block with a hit (a plant applies its input and
//      advances its physics t_k -> t_k+1 here);
//   3. the logged signals are recorded as row k.
// A run of duration T has round(T/dt) + 1 major steps, t = 0 and t = T
// included, and round(T/dt) advances: at its last step (and at a step a stop
// was asked in) no step follows, so the blocks get last_step() instead of
// update() and a plant stays where the last row shows it, at t = T (as an
// FMI doStep ends at its communication point). A resumed run (resume = true)
// goes on from there: the held update of that step first, then rows
// t_N + dt ... t_N + T, so two runs log exactly the rows of one run of their
// sum, bit for bit. Between hits a block's outputs hold (zero-order hold).
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "bb/block_api/diagram.hpp"
#include "bb/block_api/log.hpp"

namespace bb {

struct EngineOptions {
  double dt = 1e-3;  // base step, seconds
  // Flush subnormal floats to zero during a run: a balanced state decays
  // towards 1e-300 and subnormal arithmetic costs several times more.
  bool flush_denormals = true;
};

// Called after every completed step (row `step` logged, at time `t`):
// progress, pacing to the wall clock, interruption. Returning true ends the
// run as Interrupted, with terminate as usual.
class StepMonitor {
 public:
  virtual ~StepMonitor() = default;
  virtual bool after_step(std::int64_t step, double t) = 0;
};

// A monitor another thread (or a signal handler) can raise.
class InterruptFlag : public StepMonitor {
 public:
  void raise() { flag_.store(true, std::memory_order_relaxed); }
  void clear() { flag_.store(false, std::memory_order_relaxed); }
  bool after_step(std::int64_t /*step*/, double /*t*/) override { return flag_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> flag_{false};
};

enum class StopKind { Completed, StopRequested, Interrupted, Error };
const char* to_string(StopKind kind);

struct RunResult {
  StopKind kind = StopKind::Completed;
  std::int64_t steps = 0;  // completed major steps (logged rows, unless decimated)
  double t_end = 0.0;      // time of the last completed step
  std::string reason;      // stop condition or error message
  std::string block;       // block that requested the stop or failed
};

class Engine {
 public:
  // Resolves sample times, orders the blocks and lays out the signal
  // buffers. The diagram must outlive the engine and not change under it.
  Engine(const Diagram& diagram, EngineOptions options = {});

  void log_output(const Block& block, const std::string& port, std::string channel = "");
  // Logs what feeds an input (the connected output).
  void log_input(const Block& block, const std::string& port, std::string channel = "");
  void log_probe(const Block& block, const std::string& probe, std::string channel = "");
  void clear_log_channels() { log_.clear_channels(); }
  // Log every `every`-th step (decimation) from the next run on; rows are
  // steps 0, every, 2 every, ... (ParameterError unless every >= 1).
  void set_log_every(std::int64_t every) { log_.set_every(every); }
  // Send the log to `sink` (not owned; nullptr: keep it in memory) from the
  // next run on. The run opens it before initialize and closes it after
  // terminate, however the run ends; a failed write ends the run as an
  // Error and run() throws LogWriteError (after terminate).
  void set_log_sink(LogSink* sink, std::size_t chunk_bytes = Log::kChunkBytes) {
    log_.set_sink(sink);
    log_.set_chunk_bytes(chunk_bytes);
  }
  // Moves the in-memory log's storage out (rows() x row_width(), no copy).
  std::vector<double> take_log_data() { return log_.take_data(); }

  // Runs round(duration/dt) + 1 major steps (resume: round(duration/dt),
  // after the last run's). `monitor`, if given, is called after every step
  // with the step's index in this run. A callback that throws ends the run:
  // terminate() runs, then BlockError is thrown with the original exception
  // nested; log() and last_result() keep what was done.
  //
  // resume: continue the last run (it must have completed: can_resume())
  // instead of starting again at t = 0. No block is reset or initialized:
  // each gets resume() (it was terminated when that run ended and is
  // terminated again at the end of this one); the log keeps its channels and decimation phase, and
  // holds this run's rows (a sink is opened anew: it holds them alone).
  RunResult run(double duration, StepMonitor* monitor = nullptr, bool resume = false);
  RunResult run_steps(std::int64_t steps, StepMonitor* monitor = nullptr, bool resume = false);
  // Whether the last run completed, so that the next may resume it.
  bool can_resume() const { return resumable_; }

  // The same run driven one step at a time from outside, for bb::Batch,
  // which steps N engines in lockstep and calls vectorized blocks between
  // them; run_steps() is exactly this sequence. begin(steps) resets and
  // initializes every block (resume: runs the held update of the last run's
  // final step instead); then for each step k from first_step():
  // outputs(k, from, to) over positions [from, to) of execution_order() (in
  // order, covering them all), updates(k) (last_step() at the run's last
  // step), end_step(k) (records row k; false once the run stops there).
  // A callback that throws leaves its exception to the caller, who passes
  // it to finish(), as run_steps does; finish() terminates, closes the log
  // and returns the result (throwing as run_steps does).
  void begin(std::int64_t steps, bool resume = false);
  // The first step of the run begin() started: 0, or the step after the
  // resumed run's last.
  std::int64_t first_step() const { return first_step_; }
  void outputs(std::int64_t k, std::size_t from, std::size_t to);
  void updates(std::int64_t k);
  bool end_step(std::int64_t k);
  RunResult finish(std::exception_ptr failure = nullptr);
  // What feeds an input (the connected output's buffer).
  Span<const double> input_value(const Block& block, const std::string& port) const;
  // round(duration/dt) + 1 (a resumed run: one fewer); ParameterError
  // unless duration is finite and >= 0.
  std::int64_t steps_for(double duration) const;

  const Log& log() const { return log_; }
  const RunResult& last_result() const { return result_; }
  double dt() const { return options_.dt; }
  const std::vector<std::size_t>& execution_order() const { return order_; }
  const Diagram& diagram() const { return diagram_; }
  // The current value of an output buffer (between runs: the last values).
  Span<const double> output_value(const Block& block, const std::string& port) const;
  // Shares ownership of every signal and discrete-state buffer: a view made
  // over them stays valid while it holds this, even after the engine is gone.
  std::shared_ptr<void> buffer_owner() const { return storage_; }

 private:
  friend class Context;
  struct BlockSlot {
    Block* block;
    SampleHits hits;
    Context ctx;
    std::vector<Span<const double>> in;
    std::vector<Span<double>> out;
  };

  void request_stop(std::size_t block_index, const std::string& reason);
  void reset_for_run();
  // begin() in two: reset (or, resuming, keep) and size the log (a log that
  // cannot open throws here), then initialize every block (resuming: the
  // held update instead).
  void prepare(std::int64_t steps, bool resume);
  void initialize_all();
  void terminate_initialized(std::size_t initialized);
  // Records the failure in result_ and throws BlockError with `error` nested.
  [[noreturn]] void fail(const std::exception_ptr& error, const std::string& block, const char* callback,
                         double time);

  const Diagram& diagram_;
  EngineOptions options_;
  std::vector<std::size_t> order_;
  std::vector<BlockSlot> slots_;
  // Every output port, then every block's discrete state, contiguous; sized
  // once at construction, never reallocated.
  std::shared_ptr<std::vector<double>> storage_;
  Log log_;
  RunResult result_;
  // The run's steps are [first_step_, last_step_]; held_update_: the step
  // whose update() a resumed run runs first (-1: none).
  std::int64_t first_step_ = 0;
  std::int64_t last_step_ = -1;
  std::int64_t held_update_ = -1;
  bool resumable_ = false;
  bool resuming_ = false;  // this run resumes: blocks get resume(), not initialize()
  bool stop_requested_ = false;
  std::size_t stop_block_ = 0;
  std::string stop_reason_;
  std::exception_ptr terminate_error_;
  std::string terminate_error_block_;
  // Where a stepped run is, for finish() to name a failure.
  std::size_t initialized_ = 0;
  std::size_t failed_block_ = 0;
  const char* failed_callback_ = "initialize";
  double failed_time_ = 0.0;
};

}  // namespace bb
