#include "bind_errors.hpp"

#include <cstdio>

#include "python_block.hpp"
#include "run_claim.hpp"

namespace bbpy {

namespace {
PyObject* g_diagram_error = nullptr;
PyObject* g_parameter_error = nullptr;
PyObject* g_urdf_error = nullptr;
PyObject* g_block_error = nullptr;
PyObject* g_non_finite_error = nullptr;
PyObject* g_simulation_error = nullptr;
PyObject* g_busy_error = nullptr;
PyObject* g_context_expired_error = nullptr;

PyObject* new_exception(py::module_& m, const char* name, PyObject* base, const char* doc) {
  const std::string qualified = std::string("blockbridge.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base, nullptr);
  if (type == nullptr) throw py::error_already_set();
  m.add_object(name, py::handle(type));
  return type;
}

[[noreturn]] void raise_with_attributes(PyObject* type, const bb::BlockError& e) {
  py::object exc = py::reinterpret_borrow<py::object>(type)(py::str(e.what()));
  exc.attr("block") = e.block();
  exc.attr("callback") = e.callback();
  exc.attr("time") = e.time();
  PyErr_SetObject(type, exc.ptr());
  throw py::error_already_set();
}
}  // namespace

void add_note(const py::handle& exception, const std::string& note) {
  if (py::hasattr(exception, "add_note")) {
    exception.attr("add_note")(note);
    return;
  }
  if (!py::hasattr(exception, "__notes__")) exception.attr("__notes__") = py::list();
  exception.attr("__notes__").attr("append")(note);
}

void raise_block_error(const bb::BlockError& e) {
  char note[512];
  std::snprintf(note, sizeof note, "raised in block '%s', callback %s(), at t = %.6g s", e.block().c_str(),
                e.callback().c_str(), e.time());
  try {
    std::rethrow_if_nested(e);
  } catch (py::error_already_set& original) {
    add_note(original.value(), note);
    throw;
  } catch (const bb::NonFiniteSignalError&) {
    raise_with_attributes(g_non_finite_error, e);
  } catch (...) {
  }
  raise_with_attributes(g_block_error, e);
}

void bind_errors(py::module_& m) {
  g_diagram_error = new_exception(m, "DiagramError", PyExc_ValueError,
                                  "The diagram is wrong: a port name or width, an unconnected input, an "
                                  "algebraic loop, a sample time.");
  g_parameter_error = new_exception(m, "ParameterError", PyExc_ValueError,
                                    "A parameter is out of range; the message names it, its value and "
                                    "what was expected.");
  g_urdf_error = new_exception(m, "UrdfError", PyExc_ValueError,
                               "A mechanism description (URDF) that cannot be simulated; the message names "
                               "the file, the link or joint, and why.");
  g_block_error = new_exception(m, "BlockError", PyExc_RuntimeError,
                                "A C++ block failed during a run; .block, .callback and .time say where.");
  g_non_finite_error = new_exception(m, "NonFiniteSignalError", g_block_error,
                                     "A signal that must be finite (e.g. the plant's force) was NaN or inf.");
  g_simulation_error = new_exception(m, "SimulationError", PyExc_RuntimeError,
                                     "A simulation was used in a way its runs cannot allow; see "
                                     "SimulationBusyError and ContextExpiredError.");
  g_busy_error = new_exception(m, "SimulationBusyError", g_simulation_error,
                               "run() (or a change to the diagram) was refused because the simulation is "
                               "running: called from inside one of its callbacks or from another thread. "
                               "The running run is not disturbed.");
  g_context_expired_error = new_exception(m, "ContextExpiredError", g_simulation_error,
                                          "A block's ctx was used after its run ended; ctx is valid only "
                                          "inside the callbacks of the run that passed it.");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const bb::BlockError& e) {
      try {
        raise_block_error(e);
      } catch (py::error_already_set& err) {
        err.restore();
      }
    } catch (const bb::DiagramError& e) {
      PyErr_SetString(g_diagram_error, e.what());
    } catch (const bb::UrdfError& e) {
      PyErr_SetString(g_urdf_error, e.what());
    } catch (const bb::ParameterError& e) {
      PyErr_SetString(g_parameter_error, e.what());
    } catch (const SimulationBusy& e) {
      PyErr_SetString(g_busy_error, e.what());
    } catch (const ContextExpired& e) {
      PyErr_SetString(g_context_expired_error, e.what());
    }
  });
}

}  // namespace bbpy
