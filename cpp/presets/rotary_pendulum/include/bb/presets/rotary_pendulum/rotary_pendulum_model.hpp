// The rotary pendulum's linear model at the upright, the workbook's: state
// [theta, alpha, theta_dot, alpha_dot], input the motor voltage. In the
// generalized coordinates (theta, alpha), the mass matrix at alpha = 0
//   M = [[mp Lr^2 + Jr, -mp Lp Lr / 2], [-mp Lp Lr / 2, Jp + mp Lp^2 / 4]],
// gravity's torque mp Lp g / 2 alpha on alpha, the motor's torque
// km (V - km theta_dot) / Rm and the viscous damping Dr, Dp on the joints.
// At the defaults A[2][1] = 149.2751, A[3][1] = 261.6091,
// B = [0, 0, 49.7275, 49.1493] (the sign convention:
// rotary_pendulum_params.hpp).
#pragma once

#include <array>

#include "bb/presets/rotary_pendulum/rotary_pendulum_params.hpp"

namespace bb {

struct RotaryPendulumLinearModel {
  std::array<std::array<double, 4>, 4> A{};
  std::array<double, 4> B{};
};

// Validates `params` first (ParameterError).
RotaryPendulumLinearModel rotary_pendulum_linear_model(const RotaryPendulumParams& params);

}  // namespace bb
