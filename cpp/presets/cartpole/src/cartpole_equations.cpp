#include "bb/presets/cartpole/cartpole_equations.hpp"

#include <cmath>

namespace bb {

CartPoleState cartpole_derivative(const CartPoleParams& p, const CartPoleState& s, double force, const Load* loads,
                                  std::size_t load_count) {
  const double sn = std::sin(s.phi), cs = std::cos(s.phi);
  // Generalized forces of the loads: the cart's first, then the pole's,
  // each summed in order.
  double cart = 0.0;
  for (std::size_t i = 0; i < load_count; ++i) {
    if (loads[i].link == kCartLink) cart += loads[i].force[0];
  }
  double q_x = force + cart;
  double q_phi = 0.0;
  for (std::size_t i = 0; i < load_count; ++i) {
    const Load& load = loads[i];
    if (load.link != kPoleLink) continue;
    // r = (x + cs px - sn pz, py, sn px + cs pz): dr/dx = (1, 0, 0),
    // dr/dphi = (-sn px - cs pz, 0, cs px - sn pz).
    const double px = load.point[0], pz = load.point[2];
    q_x += load.force[0];
    q_phi += load.force[0] * (-sn * px - cs * pz) + load.force[2] * (cs * px - sn * pz);
  }
  // Mass matrix [[a11, a12], [a12, a22]] and right-hand side (r1, r2).
  const double a11 = p.M + p.m, a12 = -p.m * p.l * cs, a22 = p.I + p.m * p.l * p.l;
  const double r1 = q_x - p.b * s.x_dot - p.m * p.l * sn * s.phi_dot * s.phi_dot;
  const double r2 = p.m * p.g * p.l * sn + q_phi;
  const double det = a11 * a22 - a12 * a12;
  return {s.x_dot, (a22 * r1 - a12 * r2) / det, s.phi_dot, (a11 * r2 - a12 * r1) / det};
}

CartPoleState cartpole_rk4_step(const CartPoleParams& p, const CartPoleState& s, double force, const Load* loads,
                                std::size_t load_count, double h) {
  auto along = [](const CartPoleState& a, const CartPoleState& d, double k) {
    return CartPoleState{a.x + k * d.x, a.x_dot + k * d.x_dot, a.phi + k * d.phi, a.phi_dot + k * d.phi_dot};
  };
  const CartPoleState k1 = cartpole_derivative(p, s, force, loads, load_count);
  const CartPoleState k2 = cartpole_derivative(p, along(s, k1, h / 2), force, loads, load_count);
  const CartPoleState k3 = cartpole_derivative(p, along(s, k2, h / 2), force, loads, load_count);
  const CartPoleState k4 = cartpole_derivative(p, along(s, k3, h), force, loads, load_count);
  auto combine = [h](double v, double d1, double d2, double d3, double d4) {
    return v + h / 6.0 * (d1 + 2.0 * d2 + 2.0 * d3 + d4);
  };
  return {combine(s.x, k1.x, k2.x, k3.x, k4.x), combine(s.x_dot, k1.x_dot, k2.x_dot, k3.x_dot, k4.x_dot),
          combine(s.phi, k1.phi, k2.phi, k3.phi, k4.phi),
          combine(s.phi_dot, k1.phi_dot, k2.phi_dot, k3.phi_dot, k4.phi_dot)};
}

}  // namespace bb
