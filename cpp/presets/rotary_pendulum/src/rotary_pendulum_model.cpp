#include "bb/presets/rotary_pendulum/rotary_pendulum_model.hpp"

namespace bb {

RotaryPendulumLinearModel rotary_pendulum_linear_model(const RotaryPendulumParams& p) {
  p.validate();
  const double m11 = p.mp * p.Lr * p.Lr + p.Jr();
  const double m12 = -p.mp * p.Lp * p.Lr / 2.0;
  const double m22 = p.Jp() + p.mp * p.Lp * p.Lp / 4.0;
  const double det = m11 * m22 - m12 * m12;  // > 0: Jr, Jp > 0
  // M^-1 = [[m22, -m12], [-m12, m11]] / det, applied to the generalized
  // forces: gravity k_alpha * alpha on alpha; -(Dr + km^2/Rm) theta_dot and
  // km/Rm V on theta; -Dp alpha_dot on alpha.
  const double inv[2][2] = {{m22 / det, -m12 / det}, {-m12 / det, m11 / det}};
  const double k_alpha = p.mp * p.Lp * p.g / 2.0;
  const double d_theta = p.Dr + p.km * p.km / p.Rm;
  const double gain = p.km / p.Rm;
  RotaryPendulumLinearModel lm;
  lm.A[0][2] = 1.0;
  lm.A[1][3] = 1.0;
  for (int i = 0; i < 2; ++i) {
    lm.A[2 + i][1] = inv[i][1] * k_alpha;
    lm.A[2 + i][2] = -inv[i][0] * d_theta;
    lm.A[2 + i][3] = -inv[i][1] * p.Dp;
    lm.B[2 + i] = inv[i][0] * gain;
  }
  return lm;
}

}  // namespace bb
