// Numerical linearization of the ODE cart-pole by finite differences.
#pragma once

#include <array>

#include "bb/presets/cartpole/cartpole_params.hpp"

namespace bb {

struct LinearModel {
  std::array<std::array<double, 4>, 4> A{};  // d(state)/dt = A state + B force
  std::array<double, 4> B{};
};

// Central differences of the state derivative through one physics step of
// length `h` (small, so ODE's first-order step error stays below 1e-4
// relative), about the operating point (`op`, `force`). State order:
// x, x_dot, phi, phi_dot.
LinearModel linearize_numerically(const CartPoleParams& params, const CartPoleState& op, double force = 0.0,
                                  double eps = 1e-6, double h = 1e-6);

}  // namespace bb
