#include "bb/block_api/batch_slot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "bb/block_api/diagram_error.hpp"
#include "bb/block_api/non_finite_signal_error.hpp"

namespace bb {

BatchSlot::BatchSlot(std::string name, const std::vector<SlotPort>& inputs, const std::vector<SlotPort>& outputs,
                     SampleTime sample_time)
    : Block(std::move(name)) {
  for (const SlotPort& p : inputs) declare_input(p.name, p.width, p.direct_feedthrough);
  for (const SlotPort& p : outputs) declare_output(p.name, p.width);
  set_sample_time(sample_time);
}

void BatchSlot::bind(std::size_t copy, std::vector<const double*> output_rows) {
  if (output_rows.size() != output_ports().size()) {
    throw DiagramError("batch slot '" + name() + "': one row per output port expected");
  }
  copy_ = copy;
  rows_ = std::move(output_rows);
}

void BatchSlot::request_stop(std::string reason) {
  if (stop_pending_) return;  // the first reason is kept, as the engine keeps it
  pending_stop_ = std::move(reason);
  stop_pending_ = true;
}

void BatchSlot::initialize(Context& /*ctx*/) {
  stop_pending_ = false;
  pending_stop_.clear();
}

void BatchSlot::outputs(Context& ctx, const Inputs& /*u*/, const Outputs& y) {
  for (std::size_t p = 0; p < y.size(); ++p) {
    const double* row = rows_[p];
    const Span<double> out = y[p];
    for (std::size_t j = 0; j < out.size(); ++j) {
      if (!std::isfinite(row[j])) {
        char msg[320];
        std::snprintf(msg, sizeof msg,
                      "vectorized block '%s' wrote %g to output '%s' of copy %zu at t = %.6g s; outputs must be "
                      "finite",
                      name().c_str(), row[j], output_ports()[p].name.c_str(), copy_, ctx.time());
        throw NonFiniteSignalError(msg);
      }
    }
    std::copy(row, row + out.size(), out.begin());
  }
  // Asked in outputs(), before any block's update: no block of the copy
  // advances past the row the stop is asked in (the stage ran this step's
  // call before this slot's outputs).
  if (!stop_pending_) return;
  stop_pending_ = false;
  ctx.request_stop(pending_stop_);
}

}  // namespace bb
