// blockbridge._core.Ports: the `u` and `y` a Python block's callbacks receive.
//
// A dict (port name -> float64 numpy view, so `u["phi"]` and every dict
// read keep working) that is also read and written by attribute, in C:
// `u.phi` gives a width-1 port as a Python float and `y.force = value`
// stores a float into the engine's buffer, with no numpy scalar made on the
// way. A wide port by attribute gives a read-only view; assigning a
// sequence (or any float64 buffer) of its width to a wide output copies it
// in. Rebinding or removing a key is an error, as the views are the buffers.
#pragma once

#include <pybind11/pybind11.h>

namespace bbpy {

// Adds the type to the module as `Ports`.
void bind_port_access(pybind11::module_& m);

}  // namespace bbpy
