// The stand-in of a vectorized block inside one copy of a batch.
//
// A vectorized block is one object called once per step for all N copies
// (bb::Batch calls it through a VectorizedStage). Each copy's diagram holds
// a BatchSlot with the block's ports in its place, so the copy's wiring,
// execution order and logging are a single run's. The batch gathers the
// slot's inputs into row `copy` of the (N, width) input arrays before the
// stage runs; the slot's outputs() copies row `copy` of the output arrays
// into its output ports, checking them finite (a non-finite value fails
// this copy alone, naming it).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bb {

struct SlotPort {
  std::string name;
  std::size_t width = 1;
  bool direct_feedthrough = true;  // inputs only
};

class BatchSlot : public Block {
 public:
  BatchSlot(std::string name, const std::vector<SlotPort>& inputs, const std::vector<SlotPort>& outputs,
            SampleTime sample_time);

  // Row `copy` of each output port's (N, width) array (bb::Batch binds it).
  void bind(std::size_t copy, std::vector<const double*> output_rows);
  std::size_t copy() const { return copy_; }
  // A stop the stage asked for this copy: requested in the slot's next
  // outputs() (this step's, when the stage asks during its call), so the
  // copy's run ends at this step like any stop, its plant at the last row.
  void request_stop(std::string reason);

  void initialize(Context& ctx) override;
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;

 private:
  std::size_t copy_ = 0;
  std::vector<const double*> rows_;
  std::string pending_stop_;
  bool stop_pending_ = false;
};

}  // namespace bb
