#include "python_block.hpp"

#include "bb/block_api/diagram_error.hpp"
#include "non_finite.hpp"
#include "numpy_views.hpp"

namespace bbpy {

PythonBlock::PythonBlock(py::object impl, std::string name, const std::vector<PortSpec>& inputs,
                         const std::vector<PortSpec>& outputs, bb::SampleTime sample_time,
                         std::vector<double> initial_state, py::object port_map_type)
    : bb::Block(std::move(name)), impl_(std::move(impl)), port_map_type_(std::move(port_map_type)) {
  for (const PortSpec& p : inputs) declare_input(p.name, p.width, p.direct_feedthrough);
  for (const PortSpec& p : outputs) declare_output(p.name, p.width);
  set_sample_time(sample_time);
  declare_discrete_state(std::move(initial_state));
  initialize_fn_ = callback("initialize");
  resume_fn_ = callback("resume");
  outputs_fn_ = callback("outputs");
  update_fn_ = callback("update");
  terminate_fn_ = callback("terminate");
}

bb::Context& PyContext::live() const {
  if (ctx == nullptr) {
    throw ContextExpired("the ctx of block '" + block +
                         "' was used after its run ended; ctx is valid only inside the callbacks of the run "
                         "that passed it (copy what you need, e.g. t = ctx.t, inside the callback)");
  }
  return *ctx;
}

PythonBlock::~PythonBlock() {
  // The diagram may be destroyed from any thread; Python references need the GIL.
  py::gil_scoped_acquire gil;
  expire_context();
  ctx_object_ = py::object();
  u_ = y_ = py::object();
  initialize_fn_ = resume_fn_ = outputs_fn_ = update_fn_ = terminate_fn_ = py::object();
  port_map_type_ = py::object();
  impl_ = py::object();
}

py::object PythonBlock::callback(const char* name) const {
  py::object fn = py::getattr(py::type::of(impl_), name, py::none());
  if (fn.is_none() || py::bool_(py::getattr(fn, "_bb_noop", py::bool_(false)))) return py::none();
  if (!PyCallable_Check(fn.ptr())) {
    throw bb::DiagramError("block '" + this->name() + "': '" + name + "' is not callable");
  }
  return fn;
}

void PythonBlock::call(const py::object& fn, PyObject* a, PyObject* b, PyObject* c, std::size_t nargs) {
  // The class's function with self first: one vectorcall, no argument tuple.
  PyObject* args[4] = {impl_.ptr(), a, b, c};
  PyObject* result = PyObject_Vectorcall(fn.ptr(), args, nargs, nullptr);
  if (result == nullptr) throw py::error_already_set();
  Py_DECREF(result);
}

void PythonBlock::expire_context() {
  if (py_ctx_ != nullptr) py_ctx_->ctx = nullptr;
}

void PythonBlock::resume(bb::Context& ctx) {
  // The last run's parameters as its callbacks left them, in a ctx of this run.
  const py::object params = py_ctx_ != nullptr ? py::object(py_ctx_->params) : py::object(py::dict());
  auto state = view_of(bb::Span<const double>(ctx.state().data(), ctx.state().size()), ctx.buffer_owner(), true);
  expire_context();
  ctx_object_ = py::cast(PyContext{&ctx, state, params, name()});
  py_ctx_ = ctx_object_.cast<PyContext*>();
  views_ready_ = false;
  if (resume_fn_.is_none()) return;
  try {
    call(resume_fn_, ctx_object_.ptr(), nullptr, nullptr, 2);
  } catch (...) {
    expire_context();
    throw;
  }
}

void PythonBlock::initialize(bb::Context& ctx) {
  expire_context();  // a ctx kept from an earlier run stays expired
  py::dict params;
  for (const auto& [key, value] : parameters()) params[py::str(key)] = py::array_t<double>(value.size(), value.data());
  auto state = view_of(bb::Span<const double>(ctx.state().data(), ctx.state().size()), ctx.buffer_owner(), true);
  ctx_object_ = py::cast(PyContext{&ctx, state, params, name()});
  py_ctx_ = ctx_object_.cast<PyContext*>();
  views_ready_ = false;
  if (initialize_fn_.is_none()) return;
  try {
    call(initialize_fn_, ctx_object_.ptr(), nullptr, nullptr, 2);
  } catch (...) {
    // A block whose initialize failed gets no terminate: its run ends here.
    expire_context();
    throw;
  }
}

void PythonBlock::build_views(bb::Context& ctx, const bb::Inputs& u, const bb::Outputs& y) {
  const std::shared_ptr<void> owner = ctx.buffer_owner();
  py::dict in, out;
  for (std::size_t i = 0; i < input_ports().size(); ++i) in[py::str(input_ports()[i].name)] = view_of(u[i], owner, false);
  for (std::size_t i = 0; i < output_ports().size(); ++i) {
    const bb::Span<double> s = y[i];
    out[py::str(output_ports()[i].name)] = view_of(bb::Span<const double>(s.data(), s.size()), owner, true);
  }
  u_ = port_map_type_(in);
  y_ = port_map_type_(out);
  views_ready_ = true;
}

void PythonBlock::outputs(bb::Context& ctx, const bb::Inputs& u, const bb::Outputs& y) {
  if (!views_ready_) build_views(ctx, u, y);
  if (outputs_fn_.is_none()) return;
  call(outputs_fn_, ctx_object_.ptr(), u_.ptr(), y_.ptr(), 4);
  check_outputs_finite(*this, ctx, y);
}

void PythonBlock::update(bb::Context& ctx, const bb::Inputs& /*u*/) {
  (void)ctx;
  if (!update_fn_.is_none()) call(update_fn_, ctx_object_.ptr(), u_.ptr(), nullptr, 3);
}

void PythonBlock::terminate(bb::Context& /*ctx*/) {
  // The run ends with this callback, whether or not it raises.
  struct ExpireOnExit {
    PythonBlock& block;
    ~ExpireOnExit() { block.expire_context(); }
  } expire{*this};
  if (!terminate_fn_.is_none()) call(terminate_fn_, ctx_object_.ptr(), nullptr, nullptr, 2);
}

}  // namespace bbpy
