// The cart-pole's nonlinear equations of motion (see blockbridge/models.py
// for the derivation and sign convention), with the actuator's force on the
// cart and the disturbances' loads on the cart and at points of the pole.
#pragma once

#include <cstddef>

#include "bb/plant_shell/disturbance.hpp"
#include "bb/presets/cartpole/cartpole_params.hpp"

namespace bb {

// d(state)/dt. `force` (N along +x) acts on the cart, with friction
// -b x_dot. Each load enters as its generalized forces: on the cart, its x
// component on x; at a point p of the pole (its frame: origin at the pivot,
// +z towards the tip, see kPoleLink), F . d(r)/dx on x and F . d(r)/dphi on
// phi, r the point's world position (a horizontal force F at the tip, 2 l
// up the pole: F on x, -2 l cos(phi) F on phi).
CartPoleState cartpole_derivative(const CartPoleParams& p, const CartPoleState& s, double force, const Load* loads,
                                  std::size_t load_count);

// One classical Runge-Kutta step of length h, forces and loads held.
CartPoleState cartpole_rk4_step(const CartPoleParams& p, const CartPoleState& s, double force, const Load* loads,
                                std::size_t load_count, double h);

}  // namespace bb
