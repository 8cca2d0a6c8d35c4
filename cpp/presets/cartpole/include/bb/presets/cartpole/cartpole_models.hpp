// Model plants with the ODE plant's ports, sensors, disturbances and limits
// (CartPolePlant), so one controller diagram runs unchanged on each.
#pragma once

#include <array>
#include <string>

#include "bb/presets/cartpole/cartpole_plant.hpp"

namespace bb {

// The nonlinear equations of motion, RK4 at dt / substeps per plant step;
// loads anywhere on the cart or the pole (cartpole_equations.hpp).
class CartPoleNonlinearModel : public CartPolePlant {
 public:
  explicit CartPoleNonlinearModel(CartPoleOptions opts = {}, std::string name = "nonlinear_model");
  CartPoleState state() const override { return state_; }

 protected:
  void assign_state(const CartPoleState& s) override { state_ = s; }
  void advance(const double* u, const Load* loads, std::size_t load_count) override;

 private:
  CartPoleState state_;
};

// The linear model about upright, discretized exactly (zero-order hold) by
// the caller: x[k+1] = ad x[k] + bd [cart_force; tip_force]. Its inputs are
// those two columns: a disturbance elsewhere than on the cart or at the tip
// is a ParameterError at construction. (A vertical force at the tip has no
// first-order effect about upright; only x components enter.)
class CartPoleLinearModel : public CartPolePlant {
 public:
  using Matrix4 = std::array<std::array<double, 4>, 4>;
  using Input4x2 = std::array<std::array<double, 2>, 4>;
  CartPoleLinearModel(const Matrix4& ad, const Input4x2& bd, CartPoleOptions opts = {},
                      std::string name = "linear_model");
  CartPoleState state() const override;

 protected:
  void assign_state(const CartPoleState& s) override;
  void advance(const double* u, const Load* loads, std::size_t load_count) override;

 private:
  Matrix4 ad_;
  Input4x2 bd_;
  std::array<double, 4> x_{};
};

}  // namespace bb
