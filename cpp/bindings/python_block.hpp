// PythonBlock: a bb::Block whose callbacks are a Python bb.Block's methods.
//
// At initialize it makes the numpy views (u, y, ctx.state) once and looks
// up the callbacks once; per hit it makes one vectorcall into Python, with
// no tuple, dict or array created. It holds a strong reference to the
// Python object, so a block the user dropped stays alive while the diagram
// holds it.
#pragma once

#include <pybind11/pybind11.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "bb/block_api/block.hpp"

namespace bbpy {

namespace py = pybind11;

struct PortSpec {
  std::string name;
  std::size_t width;
  bool direct_feedthrough;
};

// Raised as blockbridge.ContextExpiredError.
class ContextExpired : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What Python sees as `ctx`. It points into the engine of one run; when that
// run ends (terminate returned, or initialize failed) the block expires it,
// so a ctx kept past its run raises ContextExpired instead of reaching into
// an engine that is gone or belongs to another run.
struct PyContext {
  bb::Context* ctx = nullptr;  // null once expired
  py::object state;            // float64 view of the discrete state
  py::object params;           // dict name -> float64 array (copies)
  std::string block;           // for the message

  // The live context; throws ContextExpired naming the block once expired.
  bb::Context& live() const;
};

class PythonBlock : public bb::Block {
 public:
  PythonBlock(py::object impl, std::string name, const std::vector<PortSpec>& inputs,
              const std::vector<PortSpec>& outputs, bb::SampleTime sample_time, std::vector<double> initial_state,
              py::object port_map_type);
  ~PythonBlock() override;

  void initialize(bb::Context& ctx) override;
  // A new ctx over the same state and parameters, then the block's resume
  // (its initialize is not called).
  void resume(bb::Context& ctx) override;
  void outputs(bb::Context& ctx, const bb::Inputs& u, const bb::Outputs& y) override;
  void update(bb::Context& ctx, const bb::Inputs& u) override;
  void terminate(bb::Context& ctx) override;

  const py::object& impl() const { return impl_; }

 private:
  // The function on the class if the class overrides the base's no-op; else None.
  py::object callback(const char* name) const;
  void build_views(bb::Context& ctx, const bb::Inputs& u, const bb::Outputs& y);
  void call(const py::object& fn, PyObject* a, PyObject* b, PyObject* c, std::size_t nargs);
  // Ends the current ctx's validity (see PyContext).
  void expire_context();

  py::object impl_;
  py::object port_map_type_;
  py::object initialize_fn_, resume_fn_, outputs_fn_, update_fn_, terminate_fn_;
  py::object u_, y_;        // PortMap name -> array, made at the first hit
  py::object ctx_object_;   // PyContext
  PyContext* py_ctx_ = nullptr;
  bool views_ready_ = false;
};

}  // namespace bbpy
