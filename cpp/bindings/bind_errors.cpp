#include "bind_errors.hpp"

#include <cstdio>

#include "bb/block_api/diagram_error.hpp"
#include "bb/transport/errors.hpp"
#include "python_block.hpp"
#include "run_claim.hpp"

namespace bbpy {

namespace {
// The one family: blockbridge.Error and every C++ error's Python type, made
// here and nowhere else (the Python-side ones derive from these in errors.py).
PyObject* g_error = nullptr;
PyObject* g_diagram_error = nullptr;
PyObject* g_parameter_error = nullptr;
PyObject* g_urdf_error = nullptr;
PyObject* g_block_error = nullptr;
PyObject* g_non_finite_error = nullptr;
PyObject* g_simulation_error = nullptr;
PyObject* g_busy_error = nullptr;
PyObject* g_context_expired_error = nullptr;
PyObject* g_transport_error = nullptr;

// A new exception type blockbridge.<name> with bases (bb.Error, `builtin`)
// (or just `base` when it is already in the family), added to the module.
PyObject* new_exception(py::module_& m, const char* name, PyObject* base, const char* doc,
                        PyObject* builtin = nullptr) {
  const std::string qualified = std::string("blockbridge.") + name;
  py::object bases = builtin != nullptr ? py::object(py::make_tuple(py::handle(base), py::handle(builtin)))
                                        : py::reinterpret_borrow<py::object>(base);
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (type == nullptr) throw py::error_already_set();
  m.add_object(name, py::handle(type));
  return type;
}

// The Python type of a blockbridge C++ error, or nullptr for any other exception.
PyObject* python_type_of(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const bb::NonFiniteSignalError&) {
    return g_non_finite_error;
  } catch (const bb::BlockError&) {
    return g_block_error;
  } catch (const bb::DiagramError&) {
    return g_diagram_error;
  } catch (const bb::UrdfError&) {
    return g_urdf_error;
  } catch (const bb::ParameterError&) {
    return g_parameter_error;
  } catch (const bb::transport::TransportError&) {
    return g_transport_error;
  } catch (const SimulationBusy&) {
    return g_busy_error;
  } catch (const ContextExpired&) {
    return g_context_expired_error;
  } catch (...) {
    return nullptr;
  }
}

// Raises `type`(message) with where it happened as attributes block, callback, time
// and, when `note` is given, as a PEP 678 note too.
[[noreturn]] void raise_located(PyObject* type, const std::string& message, const bb::BlockError& where,
                                const char* note) {
  py::object exc = py::reinterpret_borrow<py::object>(type)(py::str(message));
  exc.attr("block") = where.block();
  exc.attr("callback") = where.callback();
  exc.attr("time") = where.time();
  if (note != nullptr) add_note(exc, note);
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
    // Its message already says block, port and time (the engine's BlockError text).
    raise_located(g_non_finite_error, e.what(), e, nullptr);
  } catch (const std::exception& inner) {
    // A blockbridge error from a C++ block keeps its own type, as a Python block's does:
    // its own message, the note saying where, and block/callback/time as attributes.
    PyObject* type = python_type_of(std::current_exception());
    if (type != nullptr && type != g_block_error) raise_located(type, inner.what(), e, note);
  } catch (...) {
  }
  raise_located(g_block_error, e.what(), e, nullptr);
}

void bind_errors(py::module_& m) {
  g_error = new_exception(m, "Error", PyExc_Exception,
                          "The base of every blockbridge error: `except bb.Error` catches them all. Each "
                          "also derives from the builtin it refines (ValueError, RuntimeError, ...).");
  g_diagram_error = new_exception(m, "DiagramError", g_error,
                                  "The diagram is wrong: a port name or width, an unconnected input, an "
                                  "algebraic loop, a sample time.",
                                  PyExc_ValueError);
  g_parameter_error = new_exception(m, "ParameterError", g_error,
                                    "A parameter is out of range; the message names it, its value and "
                                    "what was expected.",
                                    PyExc_ValueError);
  g_urdf_error = new_exception(m, "UrdfError", g_error,
                               "A mechanism description (URDF) that cannot be simulated; the message names "
                               "the file, the link or joint, and why.",
                               PyExc_ValueError);
  g_block_error = new_exception(m, "BlockError", g_error,
                                "A C++ block failed during a run; .block, .callback and .time say where.",
                                PyExc_RuntimeError);
  g_non_finite_error = new_exception(m, "NonFiniteSignalError", g_block_error,
                                     "A signal that must be finite (e.g. the plant's force) was NaN or inf.");
  g_simulation_error = new_exception(m, "SimulationError", g_error,
                                     "A simulation was used in a way its runs cannot allow; see "
                                     "SimulationBusyError and ContextExpiredError.",
                                     PyExc_RuntimeError);
  g_busy_error = new_exception(m, "SimulationBusyError", g_simulation_error,
                               "run() (or a change to the diagram) was refused because the simulation is "
                               "running: called from inside one of its callbacks or from another thread. "
                               "The running run is not disturbed.");
  g_context_expired_error = new_exception(m, "ContextExpiredError", g_simulation_error,
                                          "A block's ctx was used after its run ended; ctx is valid only "
                                          "inside the callbacks of the run that passed it.");
  g_transport_error = new_exception(m, "TransportError", g_error,
                                    "A UDP or shared-memory link failed, or its peer is gone or silent; the "
                                    "message names the peer. Raised in a run, .block, .callback and .time "
                                    "say where.",
                                    PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const bb::BlockError& e) {
      try {
        raise_block_error(e);
      } catch (py::error_already_set& err) {
        err.restore();
      }
    } catch (const std::exception& e) {
      PyObject* type = python_type_of(std::current_exception());
      if (type == nullptr) throw;  // not ours: pybind11's own translation
      PyErr_SetString(type, e.what());
    }
  });
}

}  // namespace bbpy
