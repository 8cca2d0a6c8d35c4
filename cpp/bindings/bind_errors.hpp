// Python exception types for blockbridge's C++ errors, and their translation.
#pragma once

#include <pybind11/pybind11.h>

#include "bb/block_api/block_error.hpp"
#include "bb/block_api/non_finite_signal_error.hpp"
#include "bb/block_api/parameter_error.hpp"
#include "bb/multibody/urdf_error.hpp"

namespace bbpy {

namespace py = pybind11;

// Makes blockbridge.Error and the Python type of every blockbridge C++ error
// (the one place they are registered), and translates them.
void bind_errors(py::module_& m);

// Re-raises a BlockError for Python: the original Python exception when a
// Python callback failed (with a note naming block, callback and time); a
// blockbridge C++ error (TransportError, ParameterError, UrdfError, ...) as
// its own Python class, with the note and attributes block, callback, time;
// else blockbridge.BlockError / NonFiniteSignalError with those attributes.
[[noreturn]] void raise_block_error(const bb::BlockError& error);

// Adds a PEP 678 note (exc.add_note on 3.11+, __notes__ on 3.10).
void add_note(const py::handle& exception, const std::string& note);

}  // namespace bbpy
