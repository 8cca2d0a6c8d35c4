// The cart-pole's nonlinear equations of motion, integrated by RK4: an
// independent reference for the ODE plant.
//
// With phi from the upright, phi > 0 leaning towards -x (the plant's
// convention), c = cos phi, s = sin phi:
//   (M+m) x'' - m l c phi'' + m l s phi'^2 = F - b x'
//   -m l c x'' + (I + m l^2) phi''         = m g l s
#pragma once

#include <array>
#include <cmath>

#include "bb/presets/cartpole/cartpole_params.hpp"

namespace bbtest {

using State = std::array<double, 4>;  // x, x_dot, phi, phi_dot

inline State rhs(const bb::CartPoleParams& p, const State& q, double force) {
  const double s = std::sin(q[2]), c = std::cos(q[2]);
  const double a11 = p.M + p.m, a12 = -p.m * p.l * c;
  const double a22 = p.I + p.m * p.l * p.l;
  const double r1 = force - p.b * q[1] - p.m * p.l * s * q[3] * q[3];
  const double r2 = p.m * p.g * p.l * s;
  const double det = a11 * a22 - a12 * a12;
  return {q[1], (a22 * r1 - a12 * r2) / det, q[3], (a11 * r2 - a12 * r1) / det};
}

inline State rk4_step(const bb::CartPoleParams& p, const State& q, double force, double h) {
  auto add = [](const State& a, const State& b, double k) {
    return State{a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2], a[3] + k * b[3]};
  };
  const State k1 = rhs(p, q, force);
  const State k2 = rhs(p, add(q, k1, h / 2), force);
  const State k3 = rhs(p, add(q, k2, h / 2), force);
  const State k4 = rhs(p, add(q, k3, h), force);
  State out;
  for (int i = 0; i < 4; ++i) out[i] = q[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return out;
}

// Kinetic + potential energy, potential zero at the pivot height.
inline double energy(const bb::CartPoleParams& p, const State& q) {
  const double c = std::cos(q[2]);
  const double kinetic = 0.5 * (p.M + p.m) * q[1] * q[1] - p.m * p.l * c * q[1] * q[3] +
                         0.5 * (p.I + p.m * p.l * p.l) * q[3] * q[3];
  return kinetic + p.m * p.g * p.l * c;
}

// The analytic linearization about upright (ERRATA.md, item 2).
struct Analytic {
  double A[4][4];
  double B[4];
};
inline Analytic analytic_linearization(const bb::CartPoleParams& p) {
  const double den = p.I * (p.M + p.m) + p.M * p.m * p.l * p.l;
  const double j = p.I + p.m * p.l * p.l;
  Analytic a{};
  a.A[0][1] = 1.0;
  a.A[1][1] = -j * p.b / den;
  a.A[1][2] = p.m * p.m * p.g * p.l * p.l / den;
  a.A[2][3] = 1.0;
  a.A[3][1] = -p.m * p.l * p.b / den;
  a.A[3][2] = p.m * p.g * p.l * (p.M + p.m) / den;
  a.B[1] = j / den;
  a.B[3] = p.m * p.l / den;
  return a;
}

}  // namespace bbtest
