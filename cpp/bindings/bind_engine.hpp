#pragma once

#include <pybind11/pybind11.h>

namespace bbpy {
void bind_engine(pybind11::module_& m);
// bb::Batch: N copies in lockstep, vectorized Python blocks (bind_batch.cpp).
void bind_batch(pybind11::module_& m);
void bind_plant(pybind11::module_& m);
void bind_cartpole(pybind11::module_& m);
// bb.UrdfPlant: any mechanism from a URDF (bind_urdf_plant.cpp).
void bind_urdf_plant(pybind11::module_& m);
// bb.RotaryPendulum, the QUBE-Servo 2 preset (bind_rotary_pendulum.cpp).
void bind_rotary_pendulum(pybind11::module_& m);
// FMU export: modelDescription.xml of a plant description (bind_fmi.cpp).
void bind_fmi(pybind11::module_& m);
void bind_blocks(pybind11::module_& m);
// UdpController, ShmController and the codec helpers (bind_transport.cpp).
void bind_transport(pybind11::module_& m);
// bb._core.LiveLink: the engine side of the browser viewer (bind_live.cpp). declare_live
// registers the class before Engine is bound, so Engine.run's signature names it (and its
// stub has the type); bind_live adds its methods, which take an Engine, afterwards.
void declare_live(pybind11::module_& m);
void bind_live(pybind11::module_& m);
}  // namespace bbpy
