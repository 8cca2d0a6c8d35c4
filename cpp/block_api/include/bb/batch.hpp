// A batch: N copies of one diagram stepped in lockstep.
//
// Each copy is an Engine over its own diagram (its own plant, parameters,
// seeds and log). Per step k, the copies run their blocks' outputs() up to
// the first vectorized block's BatchSlot, on `threads` threads (copies
// split in fixed contiguous chunks); the slot's inputs are gathered into
// row i of the stage's (N, width) input arrays; the stage (the vectorized
// block) runs once for every copy, on the calling thread; then the next
// segment, and so on; last the copies' updates() and log rows. A copy
// runs exactly the calls a single run of its diagram makes, in the same
// order, so its log has the same bytes as that run's, whatever `threads`.
//
// A copy that stops (a stop condition, an error in one of its blocks) is
// masked: never stepped again, terminated at once, its result and error
// kept; the others go on. An exception from a stage ends every copy still
// running (their results: Error, the stage's message) and run_steps()
// rethrows it after every copy and stage terminated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "bb/batch_slot.hpp"
#include "bb/engine.hpp"

namespace bb {

// A vectorized block, as the batch calls it: once per step for all copies.
// Its inputs and outputs are the batch's (N, width) arrays (input_array,
// output_array); `active` (N bytes) says which copies are still running.
class VectorizedStage {
 public:
  virtual ~VectorizedStage() = default;
  virtual void initialize() = 0;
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
  std::vector<CopyResult> run_steps(std::int64_t steps);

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

  std::vector<Engine*> copies_;
  std::size_t threads_;
  bool flush_denormals_;
  std::vector<Stage> stages_;
  std::vector<std::uint8_t> active_;
  std::vector<CopyResult> results_;
  std::unique_ptr<Team> team_;
};

}  // namespace bb
