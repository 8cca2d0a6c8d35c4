// A batch: N copies of one diagram stepped in lockstep.
//
// Each copy is an Engine over its own diagram (its own plant, parameters,
// seeds and log). Per step k, the copies run their blocks' outputs() up to
// the first vectorized block's BatchSlot, on `threads` threads (copies
// split in contiguous shares; on the calling thread alone where the others
// were measured not to gain: BatchThreadChoice); the slot's inputs are gathered into
// row i of the stage's (N, width) input arrays; the stage (the vectorized
// block) runs once for every copy, on the calling thread; then the next
// segment, and so on; last the copies' updates() and log rows. A copy
// runs exactly the calls a single run of its diagram makes, in the same
// order, so its log has the same bytes as that run's, whatever `threads`.
//
// One pass over the copies a step, where it can: each copy finishes step
// k and runs step k+1 up to the first stage in one go, so its memory is
// walked once a step (the calls and their order are the same).
//
// A copy that stops (a stop condition, an error in one of its blocks) is
// masked: never stepped again, terminated at once, its result and error
// kept; the others go on. An interrupt request (bb::request_interrupt:
// Ctrl-C) ends every copy after the step in which it was seen (their
// results: Interrupted), as it ends a single run. An exception from a stage ends every copy still
// running (their results: Error, the stage's message) and run_steps()
// rethrows it after every copy and stage terminated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "bb/block_api/batch_slot.hpp"
#include "bb/block_api/engine.hpp"

namespace bb {

// A vectorized block, as the batch calls it: once per step for all copies.
// Its inputs and outputs are the batch's (N, width) arrays (input_array,
// output_array); `active` (N bytes) says which copies are still running.
class VectorizedStage {
 public:
  virtual ~VectorizedStage() = default;
  virtual void initialize() = 0;
  // In place of initialize() when the batch resumes its last run (its state kept).
  virtual void resume() {}
  // The block's outputs() then update() for step k at time t (a vectorized
  // block's update sees only its own inputs and state, so it may follow its
  // outputs at once).
  virtual void step(std::int64_t k, double t) = 0;
  virtual void terminate() = 0;
};

struct CopyResult {
  RunResult run;
  std::exception_ptr error;  // what finish() threw for this copy (a BlockError with the cause nested)
};

class BatchShares;

class Batch {
 public:
  // `copies`: one engine per copy, each over a diagram of the same shape
  // (the same block names in the same execution order); not owned.
  Batch(std::vector<Engine*> copies, std::size_t threads, bool flush_denormals = true);
  ~Batch();
  Batch(const Batch&) = delete;
  Batch& operator=(const Batch&) = delete;

  // Adds a vectorized block: `slots[i]` is its stand-in in copy i (one per
  // copy, at the same place of every copy's execution order). Returns the
  // stage's index. DiagramError when the copies disagree.
  std::size_t add_stage(std::vector<BatchSlot*> slots, VectorizedStage* stage);

  std::size_t size() const { return copies_.size(); }
  std::size_t threads() const { return threads_; }
  // The stage's (N, width) arrays, row-major, owned by the batch.
  double* input_array(std::size_t stage, std::size_t port);
  double* output_array(std::size_t stage, std::size_t port);
  // 1 for each copy still running, else 0 (N bytes).
  const std::uint8_t* active() const { return active_.data(); }
  // Asks copy `copy` to stop after this step (from a stage's step()).
  void request_stop(std::size_t stage, std::size_t copy, std::string reason);

  // Runs `steps` steps of every copy. Returns one result per copy; rethrows
  // a stage's exception (after every copy finished and every stage terminated).
  // resume: every copy continues its last run (Engine::run_steps), which
  // must have completed; the stages get resume(), not initialize().
  std::vector<CopyResult> run_steps(std::int64_t steps, bool resume = false);

  // The same run in pieces (run_steps is start, advance, finish), for a
  // caller that acts between steps (blockbridge.gym): start(max_steps)
  // begins every copy and initializes the stages; advance(steps) steps the
  // active copies `steps` times (a copy that stops is masked at once);
  // restart(copy) finishes copy `copy` and begins it again at its step 0;
  // finish() ends the copies still running, terminates the stages and
  // returns the results. A stage's exception leaves advance() (call finish()).
  // A stage's k counts the batch's steps since start(); a restarted copy's
  // blocks see their own k from 0 again.
  void start(std::int64_t max_steps, bool resume = false);
  void advance(std::int64_t steps);
  void restart(std::size_t copy);
  // Runs the next step up to the first stage (its inputs gathered, the
  // stage not yet called) and holds there: the stage's input arrays then
  // hold every copy's signals at the next step's time (what a caller acting
  // between steps observes; the stage's outputs it writes then are what the
  // copies apply). The next advance() resumes from there; a copy restarted
  // meanwhile is brought to the same point. Needs a stage.
  void observe();
  std::vector<CopyResult> finish(std::exception_ptr stage_error = nullptr);
  // Whether the last advance() ended at an interrupt request (until start()).
  bool interrupted() const { return interrupted_; }
  // The results so far (complete after finish()).
  const std::vector<CopyResult>& results() const { return results_; }

 private:
  struct Stage {
    std::vector<BatchSlot*> slots;
    VectorizedStage* impl = nullptr;
    std::size_t position = 0;  // of the slot in the execution order
    SampleHits hits;
    std::vector<std::vector<double>> inputs;   // per port: N x width
    std::vector<std::vector<double>> outputs;  // per port: N x width
    std::vector<std::vector<Span<const double>>> feeds;  // per copy, per input port
  };
  class Team;

  // Runs fn(copy) for every active copy on the team; copies whose call
  // throws are finished as errors.
  template <class Fn>
  void for_active(const Fn& fn);
  void finish_copy(std::size_t i, std::exception_ptr failure);
  // Copy i's blocks from execution position `from` to `stage`'s, then its
  // inputs gathered into the stage's arrays.
  void segment(std::size_t i, Stage& stage, std::size_t from);

  std::vector<Engine*> copies_;
  std::size_t threads_;
  bool flush_denormals_;
  std::vector<Stage> stages_;
  std::vector<Stage*> in_order_;  // stages by execution-order position (set by start())
  std::size_t stages_initialized_ = 0;
  std::string stage_name_;       // the stage last called, for a failure's result
  std::int64_t max_steps_ = 0;
  std::int64_t batch_step_ = 0;  // steps since start()
  bool paused_ = false;          // the first segment of step batch_step_ ran (observe(), or advance()'s pass)
  bool interrupted_ = false;     // advance() stopped at an interrupt request
  std::vector<std::int64_t> step_;  // each copy's next step
  std::vector<std::uint8_t> active_;
  std::vector<CopyResult> results_;
  std::unique_ptr<Team> team_;
  std::unique_ptr<BatchShares> shares_;  // which copies each thread steps
};

}  // namespace bb
