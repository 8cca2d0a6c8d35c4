// The rotary pendulum as a URDF, generated from its parameters. The default
// one ships as python/blockbridge/plants/qube_servo2.urdf (a test checks it
// is this function's output for the defaults).
//
// Links and joints (frames at q = 0: the arm along +x, the pendulum upright
// along +z):
//   base     welded to the world; the motor axis is its +z
//   theta    continuous joint, axis +z at the base origin, damping Dr: to
//   arm      a uniform rod centred on the motor axis (COM on it, Jr about it)
//   alpha    continuous joint at the arm's tip, (Lr, 0, 0) in the arm frame,
//            axis +x (the arm's long axis, pointing out of the motor),
//            damping Dp: to
//   pendulum a uniform rod along +z from the pivot: COM Lp/2 up, Jp about it
//            in both directions across the rod
// The <transmission> names theta as the actuated joint; the DC motor itself
// (voltage in, torque = km (V - km theta_dot) / Rm) is the preset's, not the
// URDF's. See rotary_pendulum_params.hpp for the sign convention.
#pragma once

#include <string>

#include "bb/presets/rotary_pendulum/rotary_pendulum_params.hpp"

namespace bb {

// The robot's name in the URDF; the joints' names are the preset's state
// names: "theta", "alpha".
constexpr const char* kRotaryPendulumRobotName = "qube_servo2";

// URDF text for `params` (validated first: ParameterError).
std::string rotary_pendulum_urdf(const RotaryPendulumParams& params);

}  // namespace bb
