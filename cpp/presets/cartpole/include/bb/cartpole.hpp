// The cart-pole plant as a block on ODE.
//
// Bodies: a cart on a slider joint along x, a pendulum on a hinge at the
// cart's centre; viscous friction -b x_dot on the cart. Ports, sensors,
// disturbances and limits: see CartPolePlant. Each plant owns its ODE world
// (cartpole_world.cpp). An ODE internal error during a step (ode_runtime)
// ends the run with a PhysicsEngineError instead of aborting the process;
// the world is then rebuilt by set_state() (which every run's initialize
// calls).
#pragma once

#include <memory>
#include <string>

#include "bb/cartpole_plant.hpp"

namespace bb {

struct CartPoleWorld;

class CartPole : public CartPolePlant {
 public:
  explicit CartPole(CartPoleOptions opts = {}, std::string name = "plant");
  ~CartPole() override;

  void initialize(Context& ctx) override;

  CartPoleState state() const override;
  // Kinetic + potential energy (potential zero at the pivot height).
  double energy() const;
  // Total x momentum of the cart and pendulum bodies, kg m/s.
  double momentum_x() const;

 protected:
  void assign_state(const CartPoleState& s) override;
  void advance(const double* u, const Load* loads, std::size_t load_count) override;

 private:
  // (Re)creates the ODE world, bodies and joints from options().
  void build_world();
  // The actuator's force and the disturbances' loads, for one ODE step.
  void apply_forces(double force, const Load* loads, std::size_t load_count);

  std::unique_ptr<CartPoleWorld> world_;
  bool world_failed_ = false;  // ODE raised an error mid-step: rebuild before stepping
  double phi_unwrapped_ = 0.0;  // continuous angle across +-pi
};

}  // namespace bb
