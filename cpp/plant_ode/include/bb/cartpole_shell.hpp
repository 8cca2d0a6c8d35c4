// What every cart-pole plant shares, whatever integrates its physics: the
// ports, the force check and limit, sensors, scheduled disturbances and stop
// conditions. The ODE plant and the model plants (linear, nonlinear) derive
// from it, so one controller diagram sees the same block on all three.
//
// Input "force" (N, on the cart; non-finite is an error, never applied;
// clamped to force_limit). Outputs "x", "x_dot", "phi", "phi_dot" (sensor
// values). Probe "force_applied": the force applied during the step that
// follows. Not direct feedthrough. Stop conditions, whatever the limits
// first: "diverged" (a true state beyond divergence_bound or not finite, or
// a force beyond max_force(); the physics is not stepped again), then the
// phi and track limits.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "bb/block.hpp"
#include "bb/cartpole_params.hpp"

namespace bb {

class CartPoleShell : public Block {
 public:
  CartPoleShell(CartPoleOptions opts, std::string name);

  void initialize(Context& ctx) override;
  void outputs(Context& ctx, const Inputs& u, const Outputs& y) override;
  void update(Context& ctx, const Inputs& u) override;

  // The true physics state, outside the sensor model.
  virtual CartPoleState state() const = 0;
  virtual void set_state(const CartPoleState& s) = 0;
  const CartPoleOptions& options() const { return options_; }
  // options().max_force(), computed once.
  double max_force() const { return max_force_; }

 protected:
  // One plant step of options().dt with a force on the cart and a
  // horizontal force at the pendulum tip (2 l from the pivot), both along +x.
  virtual void advance(double cart_force, double tip_force) = 0;

 private:
  struct Window {  // a disturbance in plant steps [start, end)
    DisturbanceKind kind;
    std::int64_t start;
    std::int64_t end;
    double force;
  };
  double disturbance(DisturbanceKind impulse, DisturbanceKind force) const;

  CartPoleOptions options_;
  double max_force_ = 0.0;  // options_.max_force(), once
  std::vector<Window> windows_;
  std::int64_t step_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::size_t in_force_ = 0;
  std::size_t force_probe_ = 0;
  bool diverged_ = false;
};

}  // namespace bb
