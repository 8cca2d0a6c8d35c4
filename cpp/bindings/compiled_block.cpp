#include "compiled_block.hpp"

#include <pybind11/stl.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "bb/block_api/parameter_error.hpp"
#include "non_finite.hpp"

namespace bbpy {

namespace {
CompiledCallback to_function(std::uintptr_t address) {
  return address == 0 ? nullptr : reinterpret_cast<CompiledCallback>(address);
}

std::size_t total_width(const std::vector<PortSpec>& ports) {
  std::size_t n = 0;
  for (const PortSpec& p : ports) n += p.width;
  return n;
}

py::bytes bytes_of(const std::vector<double>& v) {
  return py::bytes(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
}
}  // namespace

CompiledBlock::CompiledBlock(py::object impl, std::string name, const std::vector<PortSpec>& inputs,
                             const std::vector<PortSpec>& outputs, bb::SampleTime sample_time,
                             std::vector<double> initial_state,
                             std::vector<std::pair<std::string, std::size_t>> param_layout,
                             CompiledCallbacks callbacks, py::object explain, std::string stop_reason)
    : bb::Block(std::move(name)),
      impl_(std::move(impl)),
      explain_(std::move(explain)),
      param_layout_(std::move(param_layout)),
      initialize_fn_(to_function(callbacks.initialize)),
      outputs_fn_(to_function(callbacks.outputs)),
      update_fn_(to_function(callbacks.update)),
      terminate_fn_(to_function(callbacks.terminate)),
      stop_reason_(std::move(stop_reason)),
      u_(total_width(inputs)),
      y_(total_width(outputs)) {
  for (const PortSpec& p : inputs) declare_input(p.name, p.width, p.direct_feedthrough);
  for (const PortSpec& p : outputs) declare_output(p.name, p.width);
  set_sample_time(sample_time);
  declare_discrete_state(std::move(initial_state));
  std::size_t n = 0;
  for (const auto& entry : param_layout_) n += entry.second;
  params_.resize(n);
}

CompiledBlock::~CompiledBlock() {
  // The diagram may be destroyed from any thread; Python references need the GIL.
  py::gil_scoped_acquire gil;
  explain_ = py::object();
  impl_ = py::object();
}

void CompiledBlock::initialize(bb::Context& ctx) {
  // Parameters may have been set after construction: pack them now, in the record's order.
  std::size_t at = 0;
  for (const auto& [key, width] : param_layout_) {
    const auto found = parameters().find(key);
    if (found == parameters().end() || found->second.size() != width) {
      throw bb::ParameterError("block '" + name() + "'", key,
                               "must have " + std::to_string(width) + " value(s), the width it was compiled for");
    }
    std::copy(found->second.begin(), found->second.end(), params_.begin() + static_cast<std::ptrdiff_t>(at));
    at += width;
  }
  std::fill(u_.begin(), u_.end(), 0.0);
  std::fill(y_.begin(), y_.end(), 0.0);
  context_[kDt] = ctx.base_dt();
  context_[kSamplePeriod] = ctx.sample_period();
  context_[kStopRequested] = context_[kStopCode] = 0.0;
  invoke(initialize_fn_, "initialize", ctx);
}

void CompiledBlock::gather(const bb::Inputs& u) {
  double* at = u_.data();
  for (std::size_t p = 0; p < u.size(); ++p) at = std::copy(u[p].begin(), u[p].end(), at);
}

void CompiledBlock::invoke(CompiledCallback fn, const char* name, bb::Context& ctx) {
  if (fn == nullptr) return;
  context_[kT] = ctx.time();
  context_[kStep] = static_cast<double>(ctx.step());
  if (fn(context_, u_.data(), y_.data(), ctx.state().data(), params_.data()) != 0) fail(name, ctx);
  if (context_[kStopRequested] != 0.0) forward_stop(ctx);
}

void CompiledBlock::forward_stop(bb::Context& ctx) {
  // The engine keeps the first reason given (the run ends after this step), as for a Python block.
  char where[96];
  std::snprintf(where, sizeof where, " (code %g at t = %.6g s)", context_[kStopCode], ctx.time());
  context_[kStopRequested] = context_[kStopCode] = 0.0;
  ctx.request_stop("block '" + name() + "': " + stop_reason_ + where);
}

void CompiledBlock::outputs(bb::Context& ctx, const bb::Inputs& u, const bb::Outputs& y) {
  if (outputs_fn_ == nullptr) return;
  gather(u);
  invoke(outputs_fn_, "outputs", ctx);
  const double* at = y_.data();
  for (std::size_t p = 0; p < y.size(); ++p) {
    std::copy(at, at + y[p].size(), y[p].begin());
    at += y[p].size();
  }
  check_outputs_finite(*this, ctx, y);
}

void CompiledBlock::update(bb::Context& ctx, const bb::Inputs& u) {
  if (update_fn_ == nullptr) return;
  gather(u);
  invoke(update_fn_, "update", ctx);
}

void CompiledBlock::terminate(bb::Context& ctx) { invoke(terminate_fn_, "terminate", ctx); }

void CompiledBlock::fail(const char* callback, bb::Context& ctx) {
  py::gil_scoped_acquire gil;
  const bb::Span<double> state = ctx.state();
  py::list state_values;
  for (double v : state) state_values.append(v);
  py::list context_values;
  for (double v : context_) context_values.append(v);
  // Raises the body's own exception if the rerun fails the same way.
  explain_(callback, context_values, bytes_of(u_), bytes_of(y_), state_values, bytes_of(params_));
  char msg[256];
  std::snprintf(msg, sizeof msg,
                "block '%s': the compiled %s() raised at t = %.6g s (its rerun to read the message did not)",
                name().c_str(), callback, ctx.time());
  throw std::runtime_error(msg);
}

void bind_compiled_block(py::module_& m) {
  py::class_<CompiledBlock, bb::Block, std::shared_ptr<CompiledBlock>>(
      m, "CompiledBlock", "The engine-side adapter of a bb.CompiledBlock: numba-compiled callbacks called by pointer.")
      .def(py::init([](py::object impl, std::string name, std::vector<PortSpec> inputs, std::vector<PortSpec> outputs,
                       double period, double offset, std::vector<double> state,
                       std::vector<std::pair<std::string, std::size_t>> param_layout, std::uintptr_t initialize,
                       std::uintptr_t outputs_fn, std::uintptr_t update, std::uintptr_t terminate,
                       py::object explain, std::string stop_reason) {
             return std::make_shared<CompiledBlock>(std::move(impl), std::move(name), inputs, outputs,
                                                    bb::SampleTime{period, offset}, std::move(state),
                                                    std::move(param_layout),
                                                    CompiledCallbacks{initialize, outputs_fn, update, terminate},
                                                    std::move(explain), std::move(stop_reason));
           }),
           py::arg("impl"), py::arg("name"), py::arg("inputs"), py::arg("outputs"), py::arg("period"),
           py::arg("offset"), py::arg("state"), py::arg("param_layout"), py::arg("initialize"), py::arg("outputs_fn"),
           py::arg("update"), py::arg("terminate"), py::arg("explain"),
           py::arg("stop_reason"))
      .def("set_parameter", &CompiledBlock::set_parameter, py::arg("key"), py::arg("value"))
      .def_property_readonly("impl", &CompiledBlock::impl);
}

}  // namespace bbpy
