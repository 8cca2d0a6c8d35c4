// CompiledBlock: a bb::Block whose callbacks are C functions that numba
// compiled from a Python bb.CompiledBlock's bodies (python/blockbridge/compiled.py).
//
// Per hit it writes t and step into the context record, gathers the inputs
// into one contiguous record, calls the function through its pointer and
// scatters the output record: no interpreter, no GIL, no allocation. The
// record layouts are the Python side's numpy dtypes: every field float64,
// in port (or parameter) order, a width-1 port a scalar, a wider one an array.
#pragma once

#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bb/block_api/block.hpp"
#include "python_block.hpp"

namespace bbpy {

namespace py = pybind11;

// The C signature numba compiles each callback to. Returns 0, or nonzero
// when the body raised (numba does not carry the exception out of a cfunc).
using CompiledCallback = int (*)(double* ctx, double* u, double* y, double* state, double* params);

// The addresses of the compiled callbacks; 0 where the block has none.
struct CompiledCallbacks {
  std::uintptr_t initialize = 0, outputs = 0, update = 0, terminate = 0;
};

class CompiledBlock : public bb::Block {
 public:
  // `explain(callback, ctx, u, y, state, params)` is called (with the GIL)
  // when a body failed: it reruns it uncompiled-to-C on copies of the
  // records to raise numba's exception with its message. `stop_reason` is
  // the text of the run's stop reason when a body calls ctx.request_stop.
  CompiledBlock(py::object impl, std::string name, const std::vector<PortSpec>& inputs,
                const std::vector<PortSpec>& outputs, bb::SampleTime sample_time, std::vector<double> initial_state,
                std::vector<std::pair<std::string, std::size_t>> param_layout, CompiledCallbacks callbacks,
                py::object explain, std::string stop_reason);
  ~CompiledBlock() override;

  void initialize(bb::Context& ctx) override;
  void outputs(bb::Context& ctx, const bb::Inputs& u, const bb::Outputs& y) override;
  void update(bb::Context& ctx, const bb::Inputs& u) override;
  void terminate(bb::Context& ctx) override;

  const py::object& impl() const { return impl_; }

 private:
  // The context record (all float64): t, step, dt, sample_period, then what
  // ctx.request_stop(code) writes in the body: a flag and the code.
  enum { kT, kStep, kDt, kSamplePeriod, kStopRequested, kStopCode, kContextSize };
  void invoke(CompiledCallback fn, const char* name, bb::Context& ctx);
  // Turns a stop the body requested into the engine's, with the reason naming block, code and time.
  void forward_stop(bb::Context& ctx);
  void gather(const bb::Inputs& u);
  [[noreturn]] void fail(const char* callback, bb::Context& ctx);

  py::object impl_, explain_;
  std::vector<std::pair<std::string, std::size_t>> param_layout_;
  CompiledCallback initialize_fn_, outputs_fn_, update_fn_, terminate_fn_;
  std::string stop_reason_;
  double context_[kContextSize] = {};
  std::vector<double> u_, y_, params_;
};

// Adds the adapter to the module as `CompiledBlock`.
void bind_compiled_block(py::module_& m);

}  // namespace bbpy
