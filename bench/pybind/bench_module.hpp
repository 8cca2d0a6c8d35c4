#pragma once

#include <pybind11/pybind11.h>

namespace bbbench {
// The bare ODE floors: plant.step() in a C++ loop, LQR inline (ode_floors.cpp).
void bind_ode_floors(pybind11::module_& m);
// The transport floors, a native controller peer and a step clock (transport_floors.cpp).
void bind_transport_floors(pybind11::module_& m);
}  // namespace bbbench
